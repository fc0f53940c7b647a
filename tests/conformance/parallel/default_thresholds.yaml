trees:
  Main:
    root:
      Parallel:
        children:
          - Scripted: {name: a, statuses: [running, success]}
          - Scripted: {name: b, statuses: [success]}
expect:
  doc: >
    Parallel with defaults (success_count -1 = all, failure_count 1) ticks only unfinished
    children and succeeds when all have succeeded (BT.CPP parallel_node.cpp).
  ticks:
    - root: running
      nodes: {Parallel/b: {status: success}}
    - root: success
      nodes:
        Parallel/a: {ticks: 2, status: idle}
        Parallel/b: {ticks: 1, status: idle}
