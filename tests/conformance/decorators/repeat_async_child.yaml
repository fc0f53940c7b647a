trees:
  Main:
    root:
      Repeat:
        num_cycles: 2
        child: {Scripted: {name: c, statuses: [running, success]}}
expect:
  doc: >
    A child that succeeds after running was not idle before the tick, so Repeat does not yield:
    it loops and ticks the child again in the same tick (BT.CPP repeat_node.cpp).
  ticks:
    - root: running
    - root: success
      nodes: {Repeat/c: {ticks: 3}}
