trees:
  Main:
    root:
      Switch:
        variable: "{n}"
        cases: [1, 2]
        children:
          - Scripted: {name: one, statuses: [success]}
          - Scripted: {name: two, statuses: [success]}
          - Scripted: {name: default, statuses: [failure]}
expect:
  doc: >
    Cases are converted to the variable's type at load and compared by value: numbers compare
    across int and float (1.0 matches case 1, as does 1). BT.CPP matches string, then enum, then strict
    number (#1178).
  set: {n: 1.0}
  ticks:
    - root: success
      nodes: {Switch/one: {ticks: 1}}
    - root: success
      set: {n: 2}
      nodes: {Switch/two: {ticks: 1}}
