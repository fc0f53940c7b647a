trees:
  Main:
    root:
      Parallel:
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: b, statuses: [skipped]}
expect:
  doc: >
    With the default success_count -1, skipped children count toward success and the threshold
    is checked inside the loop, so two skipped children give success, not skipped (as BT.CPP).
  ticks:
    - root: success
