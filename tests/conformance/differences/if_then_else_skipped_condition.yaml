trees:
  Main:
    root:
      IfThenElse:
        children:
          - Scripted: {name: cond, statuses: [skipped]}
          - Scripted: {name: then, statuses: [success]}
          - Scripted: {name: else, statuses: [success]}
expect:
  doc: >
    DIFFERENCE: a skipped condition makes IfThenElse skipped, and neither branch runs. BT.CPP
    4.10 leaves child_idx_ at 0 and throws LogicError ("Something unexpected happened").
  ticks:
    - root: skipped
      nodes: {IfThenElse/then: {ticks: 0}, IfThenElse/else: {ticks: 0}}
