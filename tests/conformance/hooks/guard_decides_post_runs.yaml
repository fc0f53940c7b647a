trees:
  Main:
    root:
      Sequence:
        children:
          - Script: {name: init, code: "s := 0; p := 0"}
          - AlwaysFailure: {name: a, success_if: "s == 0", on_success: "s += 1", post: "p += 1"}
          - AlwaysFailure: {name: b, skip_if: "true", on_failure: "s += 100", post: "p += 100"}
          - ScriptCondition: {name: check, code: "s == 1 && p == 1"}
expect:
  doc: >
    A status a guard decides is a completion too: `success_if` true succeeds the node without
    ticking it and runs `on_success` and `post`; a skipped node runs no post-condition. BT.CPP:
    src/tree_node.cpp (executeTick: checkPreConditions, then checkPostConditions when the
    status is SUCCESS or FAILURE, whoever decided it).
  ticks:
    - root: success
      nodes: {Sequence/a: {ticks: 0}, Sequence/b: {ticks: 0}, Sequence/check: {ticks: 1}}
