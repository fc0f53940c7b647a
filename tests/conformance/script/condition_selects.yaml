trees:
  Main:
    ports:
      force: {type: float, default: 0.0}
      mode: {type: int, default: 0}
    root:
      Fallback:
        children:
          - ScriptCondition: {name: strong, code: "force >= 5.0 && (mode & 1) == 1"}
          - Sequence:
              name: weak
              children:
                - ScriptCondition: {name: in_range, code: "-1.0 < force < 5.0"}
                - Script: {name: note, code: "@retries := mode > 0 ? mode * 2 : -1"}
expect:
  doc: >
    ScriptCondition fails when its expression is false, and Fallback goes on to the next child;
    `&&`, `&`, parenthesised comparisons, a chained comparison (`a < b < c`, as BT.CPP's
    ExprComparison list) and the ternary `?:` evaluate as in BT.CPP; `@retries` is a root
    entry. BT.CPP: include/behaviortree_cpp/actions/script_condition.h,
    include/behaviortree_cpp/scripting/operators.hpp (ExprComparison, ExprIf).
  set: {force: 3.0, mode: 1}
  ticks:
    - root: success
      nodes: {Fallback/strong: {ticks: 1}, Fallback/weak/in_range: {ticks: 1}, Fallback/weak/note: {ticks: 1}}
    - root: success
      set: {force: 6.0}
      nodes: {Fallback/strong: {ticks: 2}, Fallback/weak/in_range: {ticks: 1}}
    - root: failure
      set: {force: 6.0, mode: 2}
      nodes: {Fallback/strong: {ticks: 3}, Fallback/weak/in_range: {ticks: 2}, Fallback/weak/note: {ticks: 1}}
