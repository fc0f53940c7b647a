trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Scripted: {name: cond, statuses: [success, success, failure]}
          - Scripted: {name: action, statuses: [running]}
expect:
  doc: >
    ReactiveSequence re-ticks from the first child on every tick; when the condition fails the
    running action is halted and the node fails (BT.CPP reactive_sequence.cpp).
  ticks:
    - root: running
      repeat: 2
    - root: failure
      halts: [ReactiveSequence/action]
      nodes:
        ReactiveSequence/cond: {ticks: 3, status: idle}
        ReactiveSequence/action: {ticks: 2, halts: 1, status: idle}
