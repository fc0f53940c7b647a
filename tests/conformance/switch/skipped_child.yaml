trees:
  Main:
    root:
      Switch:
        variable: "{mode}"
        cases: [a]
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: default, statuses: [failure]}
expect:
  doc: A skipped child makes Switch skipped.
  set: {mode: a}
  ticks:
    - root: skipped
