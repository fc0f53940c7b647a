trees:
  Main:
    root:
      ParallelAll:
        children:
          - Scripted: {name: a, statuses: [failure]}
          - Scripted: {name: b, statuses: [running, success]}
expect:
  doc: >
    ParallelAll waits until every child has finished (a failure does not stop it), then fails
    iff failures >= max_failures (default 1) (BT.CPP parallel_all_node.cpp).
  ticks:
    - root: running
      nodes: {ParallelAll/a: {ticks: 1, status: failure}}
    - root: failure
      nodes: {ParallelAll/a: {ticks: 1, status: idle}, ParallelAll/b: {ticks: 2}}
