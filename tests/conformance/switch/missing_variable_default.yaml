trees:
  Main:
    root:
      Switch:
        variable: "{mode}"
        cases: [a, b]
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [success]}
          - Scripted: {name: default, statuses: [failure]}
expect:
  doc: >
    A variable that was never set selects the default child, as in BT.CPP.
  ticks:
    - root: failure
      nodes: {Switch/default: {ticks: 1}, Switch/a: {ticks: 0}}
