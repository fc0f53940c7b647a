expect:
  doc: >-
    BT.CPP tutorial 6 ("Port remapping in SubTrees", examples/t06_subtree_port_remapping.cpp):
    MainTree remaps its `move_goal` and `move_result` to MoveRobot's `target` and `result`;
    MoveRobot's MoveBase (a Sleep of 20 ms) succeeds, it writes `result`, and the parent reads it
    as `move_result`.
  ticks:
    - root: running
      repeat: 2
    - root: success
