trees:
  Main:
    root:
      WhileDoElse:
        children:
          - Scripted: {name: cond, statuses: [success, failure]}
          - Scripted: {name: do, statuses: [running]}
expect:
  doc: >
    WhileDoElse with two children and a false condition fails, halting the running branch.
  ticks:
    - root: running
    - root: failure
      halts: [WhileDoElse/do]
