# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# Scripted mock devices (driver-mock): the arms follow their commands exactly, with no physics.
# The `mock` section scripts a plausible world, so a tree can be dry-run through its structure
# and timing: the tracker sees the pin and the stick where the paper's cell has them, the
# grippers close onto an 8 mm pin and a 50 mm stick, and each wrist sensor feels the table top
# (z = 0 in its arm's base frame) as a 10 kN/m spring. Nothing else is touched: the pin insertion
# runs through its grasps and its pick and place, and stops at the first primitive that needs a
# contact the mocks do not have (the pin on the stick), with that primitive's reason.
#
#   bt-run trees/pin_insertion.yaml --cell trees/cells/dry_run_mock.yaml
name: dry-run mock cell
devices:
  # The floor of each arm's box 2 cm under the table top, as in the simulated cell: a compliant
  # hold on the table commands the tool point just below the surface.
  left: {arm: mock, gripper: mock, ft: mock, workspace: {min: [-0.3, -1.521, -0.02], max: [1.0, 0.479, 1.2]}}
  right: {arm: mock, gripper: mock, ft: mock, workspace: {min: [-0.3, -0.479, -0.02], max: [1.0, 1.521, 1.2]}}
  tracker: mock
mock:
  # World frame (the tracker's): z up, the table top at z = 0, the arm bases at y = +-0.521.
  # The pin lies along x in front of the left arm; the stick in front of the right one.
  bodies:
    pin: {xyz: [0.385, 0.521, 0.004], rpy: [0.0, 1.5707963267949, 0.0]}
    stick: {xyz: [0.40, -0.521, 0.010]}
  left: {object_width: 0.008, surface_z: 0.0}
  right: {object_width: 0.05, surface_z: 0.0}
