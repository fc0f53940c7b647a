trees:
  Main:
    root:
      Sequence:
        children:
          - Repeat:
              num_cycles: 2
              child: {AlwaysSuccess: {name: r}}
          - RetryUntilSuccessful:
              num_attempts: 2
              child: {Scripted: {name: t, statuses: [failure, success]}}
          - SequenceWithMemory:
              name: steps
              children:
                - AlwaysSuccess: {name: s1}
                - AlwaysSuccess: {name: s2}
expect:
  doc: >
    DIFFERENCE (BT.CPP #954, #557): one Tree::tick is exactly one root tick. The yields of
    Repeat, RetryUntilSuccessful and SequenceWithMemory are returned to the caller as running;
    nothing re-ticks the tree behind its back (BT.CPP tickOnce() re-ticks at once while a
    wake-up is pending, so this tree would finish in one tickOnce call there).
  ticks:
    - root: running
      nodes: {Sequence: {ticks: 1}, Sequence/Repeat/r: {ticks: 1}}
    - root: running
      nodes: {Sequence: {ticks: 2}, Sequence/Repeat/r: {ticks: 2}, Sequence/RetryUntilSuccessful/t: {ticks: 1}}
    - root: running
      nodes: {Sequence: {ticks: 3}, Sequence/RetryUntilSuccessful/t: {ticks: 2}, Sequence/steps/s1: {ticks: 1}}
    - root: success
      nodes: {Sequence: {ticks: 4}, Sequence/steps/s2: {ticks: 1}}
