trees:
  Main:
    root:
      Timeout:
        msec: 100
        child: {Scripted: {name: c, statuses: [running, running, success]}}
expect:
  doc: A child that finishes before msec passes its result through.
  ticks:
    - root: running
      repeat: 2
    - root: success
      halts: []
