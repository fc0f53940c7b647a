trees:
  Main:
    root:
      SequenceWithMemory:
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [failure, success]}
          - Scripted: {name: c, statuses: [success]}
expect:
  doc: >
    SequenceWithMemory keeps its index on a failure and halts only the children from the failed
    one on: the next run resumes at the failed child, and earlier children stay Success. It
    yields (returns running) after each synchronous success but the last
    (BT.CPP sequence_with_memory_node.cpp).
  ticks:
    - root: running
      nodes:
        SequenceWithMemory/a: {ticks: 1, status: success}
        SequenceWithMemory/b: {ticks: 0}
    - root: failure
      nodes:
        SequenceWithMemory/a: {ticks: 1, status: success}
        SequenceWithMemory/b: {ticks: 1, status: idle}
    - root: running
      nodes:
        SequenceWithMemory/a: {ticks: 1}
        SequenceWithMemory/b: {ticks: 2, status: success}
    - root: success
      nodes:
        SequenceWithMemory/a: {ticks: 1, status: idle}
        SequenceWithMemory/c: {ticks: 1, status: idle}
