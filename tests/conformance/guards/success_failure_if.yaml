trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: s, statuses: [failure], success_if: "{n} > 0"}
          - Scripted: {name: f, statuses: [success], failure_if: "{n} > 1", success_if: "{n} > 1"}
expect:
  doc: >
    success_if / failure_if return their status without ticking the node; failure_if is checked
    first, then success_if, then skip_if (BT.CPP tree_node.cpp checkPreConditions).
  set: {n: 1}
  ticks:
    - root: success
      nodes: {Sequence/s: {ticks: 0}, Sequence/f: {ticks: 1}}
    - root: failure
      set: {n: 2}
      nodes: {Sequence/s: {ticks: 0}, Sequence/f: {ticks: 1}}
