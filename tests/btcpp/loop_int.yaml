expect:
  doc: >-
    LoopInt (BT.CPP decorators/loop_node.h): pops one element of the literal queue `1;2;3` into
    `v` per run of the child, Running after each; the empty queue returns if_empty (SUCCESS).
  ticks:
    - root: running
      repeat: 3
    - root: success
      nodes: {Sequence/LoopInt/add: {ticks: 3}, Sequence/total: {ticks: 1}}
