trees:
  Main:
    root:
      Delay:
        delay_msec: 20
        child: {Scripted: {name: c, statuses: [success]}}
expect:
  doc: >
    Delay returns running until delay_msec of injected clock has passed since its first tick,
    then ticks the child; a new run waits again (BT.CPP delay_node.cpp, with the clock
    injected instead of a timer thread).
  step_ms: 10
  ticks:
    - root: running
      repeat: 2
      nodes: {Delay/c: {ticks: 0}}
    - root: success
      nodes: {Delay/c: {ticks: 1}}
    - root: running
      nodes: {Delay/c: {ticks: 1}}
