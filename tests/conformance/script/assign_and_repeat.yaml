trees:
  Main:
    root:
      Sequence:
        children:
          - Script: {name: init, code: "n := 0; label := 'try'"}
          - Repeat:
              num_cycles: 3
              child:
                Script: {name: step, code: "n += 1; label = label .. n"}
          - ScriptCondition: {name: done, code: "n == 3 && label == 'try123'"}
expect:
  doc: >
    Script runs its statements and succeeds: `:=` creates an entry, `=` assigns to an existing
    one, `+=` updates it, `..` concatenates a string and a number; a bare name is the entry the
    tree's Script created. ScriptCondition succeeds when its expression is true. Repeat yields
    after each synchronous success of its child, so the counter advances one per tick; a new
    root run starts with `n := 0` again. BT.CPP: include/behaviortree_cpp/actions/script_node.h,
    include/behaviortree_cpp/actions/script_condition.h, src/script_parser.cpp,
    include/behaviortree_cpp/scripting/operators.hpp (ExprAssignment, ExprBinaryArithmetic
    concat).
  ticks:
    - root: running
      nodes: {Sequence/init: {ticks: 1}, Sequence/Repeat/step: {ticks: 1}, Sequence/done: {ticks: 0}}
    - root: running
      nodes: {Sequence/init: {ticks: 1}, Sequence/Repeat/step: {ticks: 2}}
    - root: success
      nodes: {Sequence/Repeat/step: {ticks: 3}, Sequence/done: {ticks: 1}}
    - root: running
      nodes: {Sequence/init: {ticks: 2}, Sequence/Repeat/step: {ticks: 4}, Sequence/done: {ticks: 1}}
