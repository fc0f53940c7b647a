trees:
  Main:
    root:
      Delay:
        delay_msec: 0
        child: {Scripted: {name: c, statuses: [success]}}
expect:
  doc: >
    DIFFERENCE: Delay reads the injected clock at tick time, so a zero delay ticks the child on
    the first tick. BT.CPP always returns RUNNING first and waits for its timer thread.
  ticks:
    - root: success
      nodes: {Delay/c: {ticks: 1}}
