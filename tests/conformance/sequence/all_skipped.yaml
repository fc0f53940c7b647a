trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: b, statuses: [skipped]}
expect:
  doc: >
    A Sequence whose children are all skipped is itself skipped, and the root can return
    skipped; a skipped node is left Idle, never Skipped (BT.CPP TreeNode::executeTick).
  ticks:
    - root: skipped
      nodes:
        Sequence: {ticks: 1, status: idle}
        Sequence/a: {ticks: 1, status: idle}
        Sequence/b: {ticks: 1, status: idle}
