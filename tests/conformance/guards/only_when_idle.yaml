trees:
  Main:
    root:
      Scripted: {name: a, statuses: [running, running, success], skip_if: "{stop} == true"}
expect:
  doc: >
    skip_if / success_if / failure_if are evaluated only when the node is idle: they do not
    interrupt a running node (BT.CPP #615).
  set: {stop: false}
  ticks:
    - root: running
    - root: running
      set: {stop: true}
      nodes: {a: {ticks: 2, halts: 0}}
    - root: success
    - root: skipped
      nodes: {a: {ticks: 3}}
