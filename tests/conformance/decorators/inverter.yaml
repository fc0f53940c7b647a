trees:
  Main:
    root:
      Inverter:
        child: {Scripted: {name: c, statuses: [running, success, failure, skipped]}}
expect:
  doc: Inverter swaps success and failure; running and skipped pass through.
  ticks:
    - root: running
    - root: failure
      nodes: {Inverter/c: {status: idle}}
    - root: success
    - root: skipped
      nodes: {Inverter: {status: idle}}
