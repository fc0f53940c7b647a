# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The paper's simulated cell with a wall on the table between the pin and the stick: the
# straight lines of the pin insertion's long moves (the pin carried to the stick, the arm's way
# home) pass through it. Approach's `plan: auto` (the default) plans those moves around it;
# with `--set plan=never` the host refuses them and the task fails with the arms stopped short
# of the wall. The simulator's physics does not know the wall (it models the tool's contacts
# only); the host's collision model does, and a test checks every state the arms passed
# through against it.
#
#   bt-run trees/pin_insertion.yaml --cell trees/cells/cluttered.yaml
#   bt-run trees/pin_insertion.yaml --cell trees/cells/cluttered.yaml --set plan=never
name: cluttered paper cell (simulated)
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
limits:
  max_force: 30.0
  max_torque: 2.0
collision:
  resolution: 0.02
  obstacles:
    # World frame (the left arm's base is at y = +0.521 m, the right's at -0.521 m).
    - {name: wall, min: [0.20, 0.30, 0.0], max: [0.55, 0.36, 0.14]}
  # What the grippers carry once closed on it, as boxes about the tool point (0.183 m along
  # the flange's z): the pin (30 mm long, grasped 1 mm from its end, lying across the pads,
  # so along the tool's x either way) and the stick (270 x 50 x 20 mm, its width between the
  # pads), each a little larger than the part.
  held:
    left: {name: pin, size: [0.062, 0.010, 0.010], in_flange: {xyz: [0.0, 0.0, 0.183]}}
    right: {name: stick, size: [0.280, 0.060, 0.030], in_flange: {xyz: [0.0, 0.0, 0.183]}}
