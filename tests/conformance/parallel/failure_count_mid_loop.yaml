trees:
  Main:
    root:
      Parallel:
        success_count: 1
        failure_count: 2
        children:
          - Scripted: {name: a, statuses: [failure]}
          - Scripted: {name: b, statuses: [failure]}
          - Scripted: {name: c, statuses: [success]}
expect:
  doc: >
    failures == failure_count fails the node mid-loop: after the second failure the third child
    is not ticked.
  ticks:
    - root: failure
      nodes: {Parallel/a: {ticks: 1}, Parallel/b: {ticks: 1}, Parallel/c: {ticks: 0}}
