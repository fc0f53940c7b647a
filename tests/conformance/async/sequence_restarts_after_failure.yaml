trees:
  Main:
    root:
      AsyncSequence:
        children:
          - AlwaysSuccess: {name: a}
          - Scripted: {name: b, statuses: [failure, success]}
          - AlwaysSuccess: {name: c}
expect:
  doc: >
    After a failure AsyncSequence resets its children and restarts at child 0 (where
    SequenceWithMemory would resume at the failed child). BT.CPP: src/controls/sequence_node.cpp
    (FAILURE: resetChildren, current_child_idx_ = 0).
  ticks:
    - root: running
      nodes: {AsyncSequence/a: {ticks: 1}}
    - root: failure
      nodes: {AsyncSequence/b: {ticks: 1}, AsyncSequence/c: {ticks: 0}}
    - root: running
      nodes: {AsyncSequence/a: {ticks: 2}, AsyncSequence/b: {ticks: 1}}
    - root: running
      nodes: {AsyncSequence/b: {ticks: 2}, AsyncSequence/c: {ticks: 0}}
    - root: success
      nodes: {AsyncSequence/c: {ticks: 1}}
