expect:
  doc: >-
    BT.CPP's "Pre and Post conditions" guide (docs/pre_postconditions.md, tree_node.cpp
    checkPreConditions / checkPostConditions): `_skipIf` skips MoveBase while the robot is not
    ready (no post-condition runs); once ready, MoveBase2 runs and `_onSuccess` then `_post` write
    their entries.
  ticks:
    - root: success
      nodes: {Sequence/MoveBase: {ticks: 0}, Sequence/MoveBase2: {ticks: 1}, Sequence/moved: {ticks: 1}}
