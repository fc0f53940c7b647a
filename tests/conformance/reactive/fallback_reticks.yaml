trees:
  Main:
    root:
      ReactiveFallback:
        children:
          - Scripted: {name: done, statuses: [failure, failure, success]}
          - Scripted: {name: action, statuses: [running]}
expect:
  doc: >
    ReactiveFallback re-ticks from the first child every tick; once it succeeds the running
    child is halted and the node succeeds (BT.CPP reactive_fallback.cpp).
  ticks:
    - root: running
      repeat: 2
    - root: success
      halts: [ReactiveFallback/action]
      nodes:
        ReactiveFallback/done: {ticks: 3}
        ReactiveFallback/action: {ticks: 2, halts: 1}
