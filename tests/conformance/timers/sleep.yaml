trees:
  Main:
    root:
      Sleep: {msec: 30}
expect:
  doc: Sleep runs for msec of the injected clock, then succeeds.
  step_ms: 10
  ticks:
    - root: running
      repeat: 3
    - root: success
    - root: running
