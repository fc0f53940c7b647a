expect:
  doc: >-
    AsyncFallback (BT.CPP controls/fallback_node.cpp with asynch_): it yields after a child that
    fails from idle, except the last.
  ticks:
    - root: running
      nodes: {AsyncFallback/b: {ticks: 0}}
    - root: success
      nodes: {AsyncFallback/a: {ticks: 1}, AsyncFallback/b: {ticks: 1}}
