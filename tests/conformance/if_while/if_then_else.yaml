trees:
  Main:
    root:
      IfThenElse:
        children:
          - Scripted: {name: cond, statuses: [running, failure]}
          - Scripted: {name: then, statuses: [success]}
          - Scripted: {name: else, statuses: [running, success]}
expect:
  doc: >
    A running condition makes IfThenElse running; with three children a failing condition runs
    the else branch (BT.CPP if_then_else_node.cpp).
  ticks:
    - root: running
      nodes: {IfThenElse/cond: {status: running}}
    - root: running
      nodes: {IfThenElse/else: {ticks: 1, status: running}}
    - root: success
      nodes:
        IfThenElse/cond: {ticks: 2}
        IfThenElse/then: {ticks: 0}
        IfThenElse/else: {ticks: 2}
