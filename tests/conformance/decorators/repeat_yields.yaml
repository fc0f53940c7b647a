trees:
  Main:
    root:
      Repeat:
        num_cycles: 3
        child: {Scripted: {name: c, statuses: [success]}}
expect:
  doc: >
    Repeat yields (returns running) after each synchronous success, so each cycle takes one
    root tick (BT.CPP repeat_node.cpp).
  ticks:
    - root: running
      nodes: {Repeat/c: {ticks: 1, status: idle}}
    - root: running
      nodes: {Repeat/c: {ticks: 2}}
    - root: success
      nodes: {Repeat/c: {ticks: 3}}
    - root: running
      nodes: {Repeat/c: {ticks: 4}}
