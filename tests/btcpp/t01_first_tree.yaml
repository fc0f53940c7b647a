expect:
  doc: >-
    BT.CPP tutorial 1 (behaviortree.dev "Your first Behavior Tree", examples/t01_build_your_first_tree.cpp):
    a Sequence of CheckBattery, OpenGripper, ApproachObject and CloseGripper, each a synchronous
    action that succeeds (AlwaysSuccess under the tutorial's names): one tick runs them in order.
  ticks:
    - root: success
      nodes:
        root_sequence/CheckBattery: {ticks: 1}
        root_sequence/CloseGripper: {ticks: 1}
      order: [tick root_sequence/CheckBattery, tick root_sequence/OpenGripper, tick root_sequence/ApproachObject, tick root_sequence/CloseGripper]
