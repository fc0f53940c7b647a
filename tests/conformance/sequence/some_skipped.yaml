trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: b, statuses: [running, success]}
          - Scripted: {name: c, statuses: [skipped]}
expect:
  doc: A Sequence with some skipped and some successful children succeeds.
  ticks:
    - root: running
    - root: success
      nodes:
        Sequence/a: {ticks: 1}
        Sequence/b: {ticks: 2}
        Sequence/c: {ticks: 1}
