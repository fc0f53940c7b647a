trees:
  Main:
    root:
      Sequence:
        children:
          - Script: {name: init, code: "d := 0; x := 0.0"}
          - AlwaysSuccess: {name: a, on_success: "x = 1 / d", post: "x = 5.0"}
          - AlwaysSuccess: {name: b}
expect:
  doc: >
    A post-condition script's runtime error fails the node with an error event and stops its
    scripts there (`post` does not run), so the Sequence fails. BT.CPP throws the script's
    RuntimeError out of executeTick (src/tree_node.cpp checkPostConditions), aborting the tree.
  ticks:
    - root: failure
      order: [tick Sequence/a failure]
      nodes: {Sequence/a: {ticks: 1}, Sequence/b: {ticks: 0}}
