trees:
  Main:
    root:
      Sequence:
        children:
          - Script: {name: init, code: "sum := 0; v := 0"}
          - LoopInt:
              name: loop
              queue: [1, 2, 3]
              value: "{v}"
              child:
                Script: {name: add, code: "sum += v"}
          - ScriptCondition: {name: check, code: "sum == 6 && v == 3"}
expect:
  doc: >
    LoopInt pops one element per iteration into `value` and ticks the child with it, returning
    running after each; with no element left it returns `if_empty` (default success). A literal
    queue (`1;2;3` in XML) is copied at each start, so the next run loops over it again.
    BT.CPP: include/behaviortree_cpp/decorators/loop_node.h (static_queue_, if_empty).
  ticks:
    - root: running
      nodes: {Sequence/loop/add: {ticks: 1}}
      repeat: 1
    - root: running
      repeat: 2
    - root: success
      nodes: {Sequence/loop/add: {ticks: 3}, Sequence/check: {ticks: 1}}
    - root: running
      nodes: {Sequence/init: {ticks: 2}, Sequence/loop/add: {ticks: 4}}
