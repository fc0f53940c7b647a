trees:
  Main:
    root:
      Parallel:
        success_count: 3
        failure_count: 3
        children:
          - Scripted: {name: a, statuses: [failure]}
          - Scripted: {name: b, statuses: [running]}
          - Scripted: {name: c, statuses: [running]}
expect:
  doc: >
    N - failures < success_count fails the node as soon as success is impossible, before the
    failure threshold is reached and before later children are ticked.
  ticks:
    - root: failure
      nodes: {Parallel/b: {ticks: 0}, Parallel/c: {ticks: 0}}
