trees:
  Main:
    root:
      TryCatch:
        children:
          - Scripted: {name: try, statuses: [running, failure]}
          - Scripted: {name: catch, statuses: [running, running, success]}
expect:
  doc: >
    A running catch child keeps TryCatch running; the try children are not re-ticked while it
    runs, and TryCatch fails once catch finishes, even with success.
  ticks:
    - root: running
    - root: running
      nodes: {TryCatch/try: {ticks: 2, status: idle}, TryCatch/catch: {ticks: 1}}
    - root: running
    - root: failure
      nodes: {TryCatch/try: {ticks: 2}, TryCatch/catch: {ticks: 3, status: idle}}
