trees:
  Main:
    root:
      RunOnce:
        then_skip: false
        child: {Scripted: {name: c, statuses: [success, failure]}}
expect:
  doc: With then_skip false RunOnce returns the cached first result forever.
  ticks:
    - root: success
      repeat: 3
      nodes: {RunOnce/c: {ticks: 1}}
