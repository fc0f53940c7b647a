trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [running, failure, success]}
          - Scripted: {name: c, statuses: [success]}
expect:
  doc: >
    On a failure Sequence resets its children and its index goes back to 0, so the next run
    starts at the first child again (BT.CPP controls/sequence_node.cpp).
  ticks:
    - root: running
    - root: failure
      nodes:
        Sequence/a: {ticks: 1, status: idle}
        Sequence/b: {ticks: 2, status: idle}
        Sequence/c: {ticks: 0}
    - root: success
      nodes:
        Sequence/a: {ticks: 2}
        Sequence/b: {ticks: 3}
        Sequence/c: {ticks: 1}
