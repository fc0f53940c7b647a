trees:
  Main:
    root:
      TryCatch:
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [failure]}
          - Scripted: {name: catch, statuses: [success]}
expect:
  doc: >
    TryCatch runs all but the last child as a Sequence; on a failure it resets them and ticks
    the catch child in the same tick, then returns FAILURE whatever catch returned
    (BT.CPP try_catch_node.cpp).
  ticks:
    - root: failure
      order: [tick TryCatch/b failure, status TryCatch/b failure->idle, tick TryCatch/catch success]
      nodes: {TryCatch/a: {ticks: 1}, TryCatch/b: {ticks: 1}, TryCatch/catch: {ticks: 1}}
