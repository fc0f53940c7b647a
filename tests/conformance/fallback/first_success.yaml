trees:
  Main:
    root:
      Fallback:
        children:
          - Scripted: {name: a, statuses: [failure]}
          - Scripted: {name: b, statuses: [running, success]}
          - Scripted: {name: c, statuses: [success]}
expect:
  doc: >
    Fallback resumes at the running child and stops at the first success, resetting its
    children; later children are not ticked (BT.CPP fallback_node.cpp).
  ticks:
    - root: running
      nodes: {Fallback/a: {ticks: 1, status: failure}, Fallback/b: {ticks: 1, status: running}}
    - root: success
      nodes:
        Fallback/a: {ticks: 1, status: idle}
        Fallback/b: {ticks: 2, status: idle}
        Fallback/c: {ticks: 0}
