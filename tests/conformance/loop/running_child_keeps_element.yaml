trees:
  Main:
    root:
      LoopDouble:
        name: loop
        queue: [0.5, 1.5]
        value: "{x}"
        if_empty: failure
        child:
          Scripted: {name: a, statuses: [running, success]}
expect:
  doc: >
    No element is popped while the child runs: the element stays until the child finishes.
    `if_empty` failure makes the exhausted loop fail. BT.CPP: include/behaviortree_cpp/decorators/loop_node.h
    (child_running_).
  ticks:
    - root: running
      nodes: {loop/a: {ticks: 1, status: running}}
    - root: running
      nodes: {loop/a: {ticks: 2, status: idle}}
    - root: running
      nodes: {loop/a: {ticks: 3}}
    - root: failure
      nodes: {loop/a: {ticks: 3}}
