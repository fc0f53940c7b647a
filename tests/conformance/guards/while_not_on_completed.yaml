trees:
  Main:
    root:
      WhileDoElse:
        name: w
        children:
          - Check: {name: cond, expr: "{go}", while: "{watch} == true"}
          - Scripted: {name: body, statuses: [running, running, success]}
expect:
  doc: >
    `while` is evaluated only on an idle or running node, as in BT.CPP's checkPreConditions. A
    WhileDoElse condition that still holds Success from the previous tick is re-ticked without its
    guard, so turning `watch` false does not skip it.
  set: {go: true, watch: true}
  ticks:
    - root: running
    - root: running
      set: {watch: false}
      nodes: {w/cond: {ticks: 2, status: success}, w/body: {halts: 0}}
    - root: success
      nodes: {w/body: {ticks: 3, halts: 0}}
