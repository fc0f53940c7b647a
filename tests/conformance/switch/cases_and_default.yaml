trees:
  Main:
    root:
      Switch:
        variable: "{mode}"
        cases: [pick, place]
        children:
          - Scripted: {name: pick, statuses: [success]}
          - Scripted: {name: place, statuses: [success]}
          - Scripted: {name: other, statuses: [failure]}
expect:
  doc: >
    Switch ticks the child whose case matches the variable, the last child when none matches
    (BT.CPP controls/switch_node.h).
  set: {mode: place}
  ticks:
    - root: success
      nodes: {Switch/place: {ticks: 1}, Switch/pick: {ticks: 0}}
    - root: success
      set: {mode: pick}
      nodes: {Switch/pick: {ticks: 1}}
    - root: failure
      set: {mode: nothing}
      nodes: {Switch/other: {ticks: 1}}
