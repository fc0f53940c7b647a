trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [running, success]}
          - Scripted: {name: c, statuses: [success]}
expect:
  doc: >
    Sequence resumes at the running child; earlier children are not re-ticked
    (BT.CPP controls/sequence_node.cpp).
  ticks:
    - root: running
      nodes:
        Sequence/a: {ticks: 1, status: success}
        Sequence/b: {ticks: 1, status: running}
        Sequence/c: {ticks: 0}
    - root: success
      nodes:
        Sequence/a: {ticks: 1}
        Sequence/b: {ticks: 2, status: idle}
        Sequence/c: {ticks: 1, status: idle}
