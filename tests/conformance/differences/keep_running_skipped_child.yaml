trees:
  Main:
    root:
      KeepRunningUntilFailure:
        child: {Scripted: {name: c, statuses: [skipped]}}
expect:
  doc: >
    DIFFERENCE: KeepRunningUntilFailure passes a skipped child's result up. BT.CPP 4.10 falls
    through to `return status()`, which is RUNNING.
  ticks:
    - root: skipped
