trees:
  Main:
    root:
      IfThenElse:
        children:
          - Scripted: {name: cond, statuses: [success, failure]}
          - Scripted: {name: then, statuses: [running, running, success]}
expect:
  doc: >
    IfThenElse ticks the condition only until it decides; it is not re-evaluated while the
    chosen branch runs (BT.CPP if_then_else_node.cpp).
  ticks:
    - root: running
      repeat: 2
      nodes: {IfThenElse/cond: {ticks: 1}}
    - root: success
      nodes: {IfThenElse/cond: {ticks: 1, status: idle}, IfThenElse/then: {ticks: 3, status: idle}}
    - root: failure
      nodes: {IfThenElse/cond: {ticks: 2}, IfThenElse/then: {ticks: 3}}
