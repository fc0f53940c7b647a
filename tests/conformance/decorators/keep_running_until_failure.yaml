trees:
  Main:
    root:
      KeepRunningUntilFailure:
        child: {Scripted: {name: c, statuses: [success, running, success, failure]}}
expect:
  doc: >
    KeepRunningUntilFailure resets the child after a success and returns running; it fails when
    the child fails.
  ticks:
    - root: running
      nodes: {KeepRunningUntilFailure/c: {status: idle}}
    - root: running
      nodes: {KeepRunningUntilFailure/c: {status: running}}
    - root: running
    - root: failure
      nodes: {KeepRunningUntilFailure/c: {ticks: 4}}
