trees:
  Main:
    root:
      Parallel:
        success_count: -2
        failure_count: -1
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [failure]}
          - Scripted: {name: c, statuses: [running, success]}
expect:
  doc: >
    Negative thresholds count from N: with 3 children success_count -2 means 2 and
    failure_count -1 means 3 (BT.CPP successThreshold/failureThreshold).
  ticks:
    - root: running
    - root: success
      nodes: {Parallel/a: {ticks: 1}, Parallel/b: {ticks: 1}, Parallel/c: {ticks: 2}}
