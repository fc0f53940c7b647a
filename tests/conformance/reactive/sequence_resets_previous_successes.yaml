trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Scripted: {name: cond, statuses: [success]}
          - Scripted: {name: action, statuses: [running, running, success]}
expect:
  doc: >
    When a child of ReactiveSequence returns running, every other child is reset, so earlier
    successes go back to Idle (BT.CPP reactive_sequence.cpp).
  ticks:
    - root: running
      nodes:
        ReactiveSequence/cond: {status: idle}
        ReactiveSequence/action: {status: running}
    - root: running
    - root: success
      nodes:
        ReactiveSequence/cond: {ticks: 3}
        ReactiveSequence/action: {ticks: 3, halts: 0, status: idle}
