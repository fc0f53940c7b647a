trees:
  Main:
    root:
      Switch:
        variable: "{mode}"
        cases: [1, 2]
        children:
          - Scripted: {name: one, statuses: [running]}
          - Scripted: {name: two, statuses: [running]}
          - Scripted: {name: other, statuses: [running]}
expect:
  doc: >
    The variable is re-read every tick; a change halts the running branch before the new one
    is ticked (BT.CPP controls/switch_node.h).
  set: {mode: 1}
  ticks:
    - root: running
    - root: running
      set: {mode: 2}
      halts: [Switch/one]
      order: [halt Switch/one, enter Switch/two]
    - root: running
      set: {mode: 7}
      halts: [Switch/two]
      nodes: {Switch/other: {ticks: 1, status: running}, Switch/one: {ticks: 1, halts: 1}}
