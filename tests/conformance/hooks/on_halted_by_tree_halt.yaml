trees:
  Main:
    root:
      Sequence:
        children:
          - Script: {name: init, code: "h := 0"}
          - Scripted: {name: a, statuses: [running], on_halted: "h += 1", post: "h += 100"}
expect:
  doc: >
    `Tree::halt` halts the running node and runs its `on_halted` script, once, after the halt
    (the second run's `init` resets the counter; the halt count is cumulative). BT.CPP:
    src/tree_node.cpp haltNode, src/control_node.cpp haltChild.
  ticks:
    - root: running
      then_halt: true
      halts: [Sequence/a, Sequence]
      nodes: {Sequence/a: {halts: 1, status: idle}}
