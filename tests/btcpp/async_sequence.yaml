expect:
  doc: >-
    AsyncSequence (BT.CPP controls/sequence_node.cpp with asynch_): it yields (Running) after a
    child that succeeds from idle, except the last, so two synchronous children take two ticks.
  ticks:
    - root: running
      nodes: {AsyncSequence/a: {ticks: 1}, AsyncSequence/b: {ticks: 0}}
    - root: success
      nodes: {AsyncSequence/a: {ticks: 1}, AsyncSequence/b: {ticks: 1}}
