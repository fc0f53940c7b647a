# yaml-language-server: $schema=../../../schemas/cell.schema.json
#
# Identifying another end-effector on the simulated paper cell: 1.5 kg with its centre of mass 25 mm off the axis
# (sensor frame; the inertia about the centre of mass, [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] kg·m²).
# As gripper.yaml, the workspace box is opened to the arm's reach for the excitation.
# docs/force-control.md, "Identification".
name: identification, heavy payload (simulated)
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
sim:
  workspace: {min: [-1.5, -1.5, -0.02], max: [1.5, 1.5, 1.5]}
  ft:
    end_effector_mass: 1.5
    end_effector_com: [0.02, -0.015, 0.09]
    end_effector_inertia: [5.0e-3, 4.2e-3, 2.5e-3, 3.0e-4, -2.0e-4, 1.0e-4]
