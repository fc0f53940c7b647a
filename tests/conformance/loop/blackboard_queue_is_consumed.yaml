trees:
  Main:
    root:
      LoopString:
        name: loop
        queue: "{q}"
        value: "{s}"
        if_empty: skipped
        child:
          ScriptCondition: {name: not_b, code: "{s} != 'b'"}
expect:
  doc: >
    A queue read from a key is consumed: each element popped is gone from the entry, so after
    the child fails on `b` the next run continues with what is left, and an empty queue returns
    `if_empty`. A child failure fails the loop. BT.CPP: include/behaviortree_cpp/decorators/loop_node.h
    (getLockedPortContent("queue"), pop_front).
  set: {q: [a, b, c]}
  ticks:
    - root: running
      nodes: {loop/not_b: {ticks: 1}}
    - root: failure
      nodes: {loop/not_b: {ticks: 2}}
    - root: running
      nodes: {loop/not_b: {ticks: 3}}
    - root: skipped
      nodes: {loop/not_b: {ticks: 3}}
