trees:
  Main:
    root:
      Fallback:
        children:
          - Scripted: {name: a, statuses: [failure]}
          - Scripted: {name: b, statuses: [failure]}
expect:
  doc: Fallback fails once every child has failed, and restarts from the first child.
  ticks:
    - root: failure
      nodes: {Fallback/a: {ticks: 1, status: idle}, Fallback/b: {ticks: 1, status: idle}}
    - root: failure
      nodes: {Fallback/a: {ticks: 2}, Fallback/b: {ticks: 2}}
