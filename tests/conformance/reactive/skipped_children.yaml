trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Scripted: {name: a, statuses: [skipped]}
          - Scripted: {name: b, statuses: [skipped]}
expect:
  doc: A ReactiveSequence whose children are all skipped is skipped.
  ticks:
    - root: skipped
      nodes: {ReactiveSequence/a: {ticks: 1, status: idle}}
