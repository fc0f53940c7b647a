trees:
  Main:
    root:
      Timeout:
        msec: 25
        child: {Scripted: {name: c, statuses: [running]}}
expect:
  doc: >
    Timeout reads the injected clock at tick time: the first tick that sees msec elapsed since
    the child started halts the child and fails, without ticking it. BT.CPP halts the child from
    a TimerQueue thread and fails on the next tick (the race of #57).
  step_ms: 10
  ticks:
    - root: running
      repeat: 3
    - root: failure
      halts: [Timeout/c]
      nodes: {Timeout/c: {ticks: 3, halts: 1, status: idle}}
    - root: running
      nodes: {Timeout/c: {ticks: 4}}
