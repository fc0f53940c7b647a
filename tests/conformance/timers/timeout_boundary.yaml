trees:
  Main:
    root:
      Timeout:
        msec: 20
        child: {Scripted: {name: c, statuses: [running, running, success]}}
expect:
  doc: >
    The limit is inclusive: at exactly msec after the start (tick at 20 ms, started at 0 ms)
    the child is halted even though it would have succeeded on that tick.
  step_ms: 10
  ticks:
    - root: running
      repeat: 2
    - root: failure
      nodes: {Timeout/c: {ticks: 2, halts: 1}}
