# yaml-language-server: $schema=../../../schemas/cell.schema.json
#
# Robustness table (docs/results.md), row "friction 0.3": the varied paper cell
# (trees/cells/paper_varied.yaml) with one thing changed, Coulomb friction 0.3 between held objects and wood or the table (paper cell: 0.3) (the line marked ROW).
# The same tree and gains run in every row:
#
#   bt-run trees/pin_insertion.yaml --trials 200 --seed 1 -q --cell trees/cells/variation/friction_0_30.yaml
#   bt-run trees/pin_insertion.yaml --trials 200 --seed 1 -q --baseline direct-insert --cell trees/cells/variation/friction_0_30.yaml
name: "varied paper cell, friction 0.3"
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
limits:
  max_force: 30.0
  max_torque: 2.0
sim:
  contact:
    friction: 0.3     # ROW
  tolerances:
    holes:
      along: 0.0005              # m, each hole along the stick, independently
      across: 0.0005             # m, each hole across it (off the middle axis)
      diameter: 0.00005          # m, all holes (one drill)
    pin:
      radius: 0.000025           # m: ±0.05 mm on the 8 mm diameter
      length: 0.00005            # m
      placement_position: 0.003  # m in world x and y, where it lies on the table
      placement_yaw: 0.02        # rad on the table
      grasp_yaw: 0.05            # rad in the hand about the approach axis
      grasp_tilt: 0.05           # rad in the hand about the closing axis
    stick:
      size: 0.00005              # m on each of its three sizes
      placement_position: 0.003  # m
      placement_yaw: 0.02        # rad
      grasp_yaw: 0.05            # rad in the hand about the approach axis
      grasp_pitch: 0.05          # rad in the hand about the closing axis
