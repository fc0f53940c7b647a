trees:
  Main:
    root:
      ForceSuccess:
        child: {Scripted: {name: c, statuses: [running, failure, success, skipped]}}
expect:
  doc: ForceSuccess turns a finished child's result into success; running and skipped pass through.
  ticks:
    - root: running
    - root: success
    - root: success
    - root: skipped
