trees:
  Main:
    root:
      AsyncFallback:
        children:
          - AlwaysFailure: {name: a}
          - AlwaysFailure: {name: b}
          - AlwaysSuccess: {name: c}
expect:
  doc: >
    AsyncFallback returns running for one tick after each child that fails without having been
    running (not after the last); success ends it. BT.CPP: src/controls/fallback_node.cpp
    (`asynch_`).
  ticks:
    - root: running
      nodes: {AsyncFallback/a: {ticks: 1}, AsyncFallback/b: {ticks: 0}}
    - root: running
      nodes: {AsyncFallback/b: {ticks: 1}, AsyncFallback/c: {ticks: 0}}
    - root: success
      nodes: {AsyncFallback/c: {ticks: 1}}
