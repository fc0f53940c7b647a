trees:
  Main:
    root:
      SequenceWithMemory:
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [running]}
expect:
  doc: >
    DIFFERENCE: an explicit halt resets SequenceWithMemory, so the next run starts at the first
    child. BT.CPP 4.10 keeps the index in halt() and resumes mid-sequence after haltTree()
    (verified). A failure still keeps the index (see sequence/memory_failure_keeps_index).
  ticks:
    - root: running
    - root: running
      then_halt: true
      halts: [SequenceWithMemory/b, SequenceWithMemory]
      nodes: {SequenceWithMemory/a: {ticks: 1, status: idle}}
    - root: running
      nodes:
        SequenceWithMemory/a: {ticks: 2, status: success}
        SequenceWithMemory/b: {ticks: 1, status: idle}
