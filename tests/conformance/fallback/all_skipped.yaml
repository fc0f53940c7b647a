trees:
  Main:
    root:
      Fallback:
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: b, statuses: [skipped]}
expect:
  doc: A Fallback whose children are all skipped is skipped.
  ticks:
    - root: skipped
      nodes: {Fallback/a: {ticks: 1}, Fallback/b: {ticks: 1}}
