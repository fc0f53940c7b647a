# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The varied paper cell (paper_varied.yaml) with each arm's force controller compensating the
# end-effector's payload as identified by `bt-cell identify run` on the simulated gripper stack
# (trees/cells/identification/gripper.yaml, `identify plan --seed 1 --max-tool-speed 1.0`, one
# period), instead of the simulator's own figures: issue 14's "the pin insertion still meets its
# figures with the identified dynamic compensation".
#
#   bt-run trees/pin_insertion.yaml --cell trees/cells/paper_varied_identified.yaml --trials 1000 --seed 1
name: paper bimanual cell (simulated, varied scene, identified payloads)
devices:
  left:
    arm: sim
    gripper: sim
    ft: sim
    payload:
      mass: 0.900320
      com: [0.000001, 0.000000, 0.070001]
      inertia: [2.083560e-3, 1.893937e-3, 1.030448e-3, 5.662566e-7, -1.139670e-6, 3.407389e-7]
  right:
    arm: sim
    gripper: sim
    ft: sim
    payload:
      mass: 0.900329
      com: [0.000001, 0.000000, 0.070000]
      inertia: [2.081786e-3, 1.893138e-3, 1.030248e-3, 1.231990e-6, -8.605925e-7, -1.495680e-7]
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
