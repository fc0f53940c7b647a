trees:
  Main:
    root:
      WhileDoElse:
        children:
          - Scripted: {name: cond, statuses: [success, success, failure, success]}
          - Scripted: {name: do, statuses: [running]}
          - Scripted: {name: else, statuses: [running]}
expect:
  doc: >
    WhileDoElse re-ticks the condition every tick; switching branches halts the other branch
    before the new one is ticked (BT.CPP while_do_else_node.cpp).
  ticks:
    - root: running
      repeat: 2
    - root: running
      halts: [WhileDoElse/do]
      order: [halt WhileDoElse/do, enter WhileDoElse/else]
      nodes: {WhileDoElse/do: {ticks: 2, halts: 1}, WhileDoElse/else: {ticks: 1}}
    - root: running
      halts: [WhileDoElse/else]
      order: [halt WhileDoElse/else, enter WhileDoElse/do]
      nodes: {WhileDoElse/cond: {ticks: 4}, WhileDoElse/do: {ticks: 3}}
