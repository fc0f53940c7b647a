trees:
  Main:
    root:
      Parallel:
        success_count: 2
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: b, statuses: [skipped]}
expect:
  doc: >
    A Parallel (positive success_count) whose children are all skipped is skipped
    (BT.CPP parallel_node.cpp, after the loop).
  ticks:
    - root: skipped
