# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The paper's simulated cell with its manufacturing, placement and grasp tolerances
# (driver-sim's SimConfig::paper_varied; a test checks that this file equals it): every seed
# draws its own true scene within these ± bounds, once, when the cell is built. Everything
# else is the paper's cell (trees/cells/paper_sim_full.yaml lists it). The paper states no
# tolerances; where each figure comes from: docs/simulation.md, "The randomised scene".
#
#   bt-run trees/pin_insertion.yaml --cell trees/cells/paper_varied.yaml --trials 200 --seed 1
name: paper bimanual cell (simulated, varied scene)
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
limits:
  max_force: 30.0
  max_torque: 2.0
sim:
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
