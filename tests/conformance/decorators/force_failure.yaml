trees:
  Main:
    root:
      ForceFailure:
        child: {Scripted: {name: c, statuses: [running, success, failure, skipped]}}
expect:
  doc: ForceFailure turns a finished child's result into failure; running and skipped pass through.
  ticks:
    - root: running
    - root: failure
    - root: failure
    - root: skipped
