trees:
  Main:
    root:
      AsyncSequence:
        children:
          - AlwaysSuccess: {name: a}
          - Scripted: {name: b, statuses: [running, success]}
          - AlwaysSuccess: {name: c}
expect:
  doc: >
    AsyncSequence returns running for one tick after each child that succeeds without having
    been running (not after the last); a child that succeeds after running does not yield.
    BT.CPP: src/controls/sequence_node.cpp (`asynch_`: yields when prev_status was IDLE and
    children are left; the wake-up signal is our next tick).
  ticks:
    - root: running
      nodes: {AsyncSequence/a: {ticks: 1}, AsyncSequence/b: {ticks: 0}}
    - root: running
      nodes: {AsyncSequence/b: {ticks: 1}, AsyncSequence/c: {ticks: 0}}
    - root: success
      nodes: {AsyncSequence/b: {ticks: 2}, AsyncSequence/c: {ticks: 1}}
