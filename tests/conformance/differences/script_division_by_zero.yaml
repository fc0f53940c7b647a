trees:
  Main:
    ports:
      d: {type: int, default: 0}
      e: {type: int, default: 1}
    root:
      Fallback:
        children:
          - Script: {name: ratio, code: "r := 10 / d"}
          - Script: {name: overflow, code: "big := 9223372036854775807 + e"}
          - ScriptCondition: {name: never, code: "false"}
expect:
  doc: >
    A script's runtime error fails the Script node (with an error event) and the tree goes on:
    division by zero and integer overflow are errors, as are non-finite results. BT.CPP
    computes in double, so `10 / 0` is inf and an overflowing sum loses precision silently
    (include/behaviortree_cpp/scripting/operators.hpp, ExprBinaryArithmetic); a script that
    throws aborts its tree.
  ticks:
    - root: failure
      nodes: {Fallback/ratio: {ticks: 1, status: idle}, Fallback/overflow: {ticks: 1}, Fallback/never: {ticks: 1}}
    - root: success
      set: {d: 2}
      nodes: {Fallback/ratio: {ticks: 2}, Fallback/overflow: {ticks: 1}}
