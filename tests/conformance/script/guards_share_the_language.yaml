trees:
  Main:
    ports:
      n: {type: int, default: 0}
      done: {type: bool, default: false}
    root:
      Sequence:
        children:
          - Script: {name: count, code: "n += 1"}
          - AlwaysFailure: {name: early, skip_if: "n * 2 < 6 || done"}
          - AlwaysSuccess: {name: late, success_if: "!done && n >= 3"}
expect:
  doc: >
    Guards are written in the same script language as ScriptCondition: arithmetic, `||`, `!`
    and bare names of the tree's ports. skip_if true skips the node; once `n * 2 < 6` is false
    the unguarded failure fails the Sequence. BT.CPP: src/tree_node.cpp (checkPreConditions
    parses `_skipIf`, `_successIf` with the script parser), src/script_parser.cpp.
  ticks:
    - root: success
      nodes: {Sequence/early: {ticks: 0}, Sequence/late: {ticks: 1}}
    - root: success
      nodes: {Sequence/early: {ticks: 0}, Sequence/late: {ticks: 2}}
    - root: failure
      nodes: {Sequence/early: {ticks: 1}, Sequence/late: {ticks: 2}}
