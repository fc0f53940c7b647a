trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: a, statuses: [success]}
          - Sequence:
              name: inner
              children:
                - Scripted: {name: b, statuses: [running]}
expect:
  doc: >
    A halt goes depth first: the running leaf is halted before its parents; finished children
    are only reset to Idle, without a halt (BT.CPP haltChild/resetChildren).
  ticks:
    - root: running
    - root: running
      then_halt: true
      halts: [Sequence/inner/b, Sequence/inner, Sequence]
      nodes:
        Sequence/a: {halts: 0, status: idle}
        Sequence/inner/b: {ticks: 2, halts: 1, status: idle}
        Sequence: {halts: 1, status: idle}
    - root: running
      nodes:
        Sequence/a: {ticks: 2}
