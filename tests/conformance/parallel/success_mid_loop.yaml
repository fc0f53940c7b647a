trees:
  Main:
    root:
      Parallel:
        success_count: 1
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [running]}
expect:
  doc: >
    The thresholds are checked after every child: the success threshold is reached at the first
    child, so the second is not ticked that tick (BT.CPP parallel_node.cpp).
  ticks:
    - root: success
      nodes: {Parallel/a: {ticks: 1}, Parallel/b: {ticks: 0}}
