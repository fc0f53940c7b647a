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
