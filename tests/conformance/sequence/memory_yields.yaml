trees:
  Main:
    root:
      SequenceWithMemory:
        children:
          - AlwaysSuccess: {name: a}
          - AlwaysSuccess: {name: b}
          - AlwaysSuccess: {name: c}
expect:
  doc: >
    SequenceWithMemory yields after every synchronous success except the last, so each child
    takes one root tick (BT.CPP 4.10 yields inside a Tree).
  ticks:
    - root: running
      nodes: {SequenceWithMemory/b: {ticks: 0}}
    - root: running
      nodes: {SequenceWithMemory/b: {ticks: 1}, SequenceWithMemory/c: {ticks: 0}}
    - root: success
      nodes:
        SequenceWithMemory/a: {ticks: 1}
        SequenceWithMemory/c: {ticks: 1}
