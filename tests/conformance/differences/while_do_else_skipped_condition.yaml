trees:
  Main:
    root:
      WhileDoElse:
        children:
          - Scripted: {name: cond, statuses: [success, skipped]}
          - Scripted: {name: do, statuses: [running]}
expect:
  doc: >
    DIFFERENCE: a skipped condition makes WhileDoElse skipped and halts the running branch.
    BT.CPP 4.10 returns IDLE, which makes its parent throw LogicError.
  ticks:
    - root: running
    - root: skipped
      halts: [WhileDoElse/do]
