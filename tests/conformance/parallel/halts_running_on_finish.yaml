trees:
  Main:
    root:
      Parallel:
        success_count: 1
        children:
          - Scripted: {name: a, statuses: [running]}
          - Scripted: {name: b, statuses: [running, success]}
expect:
  doc: >
    When Parallel finishes, children still running are halted and finished ones reset.
  ticks:
    - root: running
    - root: success
      halts: [Parallel/a]
      nodes:
        Parallel/a: {ticks: 2, halts: 1, status: idle}
        Parallel/b: {ticks: 2, halts: 0, status: idle}
