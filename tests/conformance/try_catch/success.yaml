trees:
  Main:
    root:
      TryCatch:
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [running, success]}
          - Scripted: {name: catch, statuses: [success]}
expect:
  doc: When every try child succeeds TryCatch succeeds and catch is never ticked.
  ticks:
    - root: running
    - root: success
      nodes: {TryCatch/a: {ticks: 1}, TryCatch/catch: {ticks: 0}}
