expect:
  doc: >-
    Post-condition hooks (BT.CPP tree_node.cpp checkPostConditions): on a failure `_onFailure`
    runs, then `_post`; the Sequence fails.
  ticks:
    - root: failure
      nodes: {Sequence/fails: {ticks: 1}}
