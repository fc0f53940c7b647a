# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The paper's bimanual cell, simulated: every device is served by the simulator, with the
# paper's geometry, noise and limits (driver-sim's SimConfig::paper). This is what bt-run uses
# when no --cell is given; copy it and add a `sim:` section to change the scene.
name: paper bimanual cell (simulated)
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
limits:
  max_force: 30.0
  max_torque: 2.0
