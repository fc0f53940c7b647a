# yaml-language-server: $schema=../../../schemas/cell.schema.json
#
# Identifying the paper's gripper stack (the simulator's own end-effector: 0.9 kg, com 70 mm
# along the sensor's z, inertia [2.08e-3, 1.89e-3, 1.03e-3] kg·m²) on the simulated paper cell.
# The one change: the workspace box is opened to the arm's reach, because an excitation
# trajectory swings the whole arm (bt-cell identify plan does not bound the tool to a box) and
# the paper's box (x >= -0.3 m, |y| <= 1 m) refuses it. docs/force-control.md, "Identification".
name: identification, paper gripper stack (simulated)
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
sim:
  workspace: {min: [-1.5, -1.5, -0.02], max: [1.5, 1.5, 1.5]}
