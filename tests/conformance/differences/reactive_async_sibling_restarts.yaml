trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Scripted: {name: first, statuses: [success, success, running]}
          - Scripted: {name: second, statuses: [running]}
expect:
  doc: >
    DIFFERENCE (the #1031 fix): `first` is an action leaf; on tick 2 it starts again from idle,
    so the running `second` is halted before `first` is entered, even though `first` then
    succeeds synchronously, and `second` restarts. BT.CPP would let `second` continue (and two
    actions would overlap). The loader warns when an earlier child starts an action on every
    tick.
  ticks:
    - root: running
    - root: running
      order: [halt ReactiveSequence/second, enter ReactiveSequence/first, enter ReactiveSequence/second]
      nodes: {ReactiveSequence/second: {ticks: 2, halts: 1}}
