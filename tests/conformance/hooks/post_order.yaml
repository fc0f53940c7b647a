trees:
  Main:
    root:
      Sequence:
        children:
          - Script: {name: init, code: "s := 0; f := 0; p := 0"}
          - Scripted: {name: a, statuses: [running, success], on_success: "s += 1", on_failure: "f += 1", post: "p += 1"}
          - ScriptCondition: {name: once, code: "s == 1 && f == 0 && p == 1"}
          - ForceSuccess:
              child:
                Scripted: {name: b, statuses: [failure], on_success: "s += 10", on_failure: "p = p * 10", post: "p += 1"}
          - ScriptCondition: {name: after_b, code: "s == 1 && p == 11"}
expect:
  doc: >
    Post-conditions run when the node completes, not while it runs: `on_success` on Success,
    `on_failure` on Failure, then `post` on both (p = 1 * 10 + 1 shows the order). They assign
    to the blackboard. BT.CPP: src/tree_node.cpp (executeTick calls checkPostConditions only
    when isStatusCompleted; checkPostConditions runs ON_SUCCESS or ON_FAILURE, then ALWAYS).
  ticks:
    - root: running
      nodes: {Sequence/a: {ticks: 1, status: running}, Sequence/once: {ticks: 0}}
    - root: success
      nodes: {Sequence/once: {ticks: 1}, Sequence/ForceSuccess/b: {ticks: 1}, Sequence/after_b: {ticks: 1}}
