trees:
  Main:
    root:
      Parallel:
        success_count: 2
        children:
          - Scripted: {name: a, statuses: [skipped, skipped, success]}
          - Scripted: {name: b, statuses: [success]}
expect:
  doc: >
    With a positive success_count, skipped children do not count toward success; the skipped
    child is ticked again on the next tick (it is left Idle).
  ticks:
    - root: running
    - root: running
    - root: success
      nodes: {Parallel/a: {ticks: 3}, Parallel/b: {ticks: 1}}
