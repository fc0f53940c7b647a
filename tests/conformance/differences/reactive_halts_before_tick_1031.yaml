trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Scripted: {name: first, statuses: [success, running]}
          - Scripted: {name: second, statuses: [running]}
expect:
  doc: >
    DIFFERENCE (BT.CPP #1031): when an earlier action leaf starts from idle, the previously
    running child is halted *before* the earlier one is entered, so two actions never run at
    once. BT.CPP 4.10 ticks `first` (starting it) and only then halts `second`.
  ticks:
    - root: running
      nodes: {ReactiveSequence/second: {status: running}}
    - root: running
      halts: [ReactiveSequence/second]
      order:
        - halt ReactiveSequence/second
        - enter ReactiveSequence/first
        - tick ReactiveSequence/first running
      nodes:
        ReactiveSequence/first: {ticks: 2, status: running}
        ReactiveSequence/second: {ticks: 1, halts: 1, status: idle}
