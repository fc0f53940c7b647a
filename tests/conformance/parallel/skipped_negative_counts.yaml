trees:
  Main:
    root:
      Parallel:
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: b, statuses: [success]}
expect:
  doc: >
    With a negative success_count, skipped children count toward success
    (BT.CPP parallel_node.cpp).
  ticks:
    - root: success
