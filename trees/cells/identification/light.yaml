# yaml-language-server: $schema=../../../schemas/cell.schema.json
#
# Identifying another end-effector on the simulated paper cell: 0.4 kg with its centre of mass off the axis
# (sensor frame; the inertia about the centre of mass, [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] kg·m²).
# As gripper.yaml, the workspace box is opened to the arm's reach for the excitation.
# docs/force-control.md, "Identification".
name: identification, light payload (simulated)
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
sim:
  workspace: {min: [-1.5, -1.5, -0.02], max: [1.5, 1.5, 1.5]}
  ft:
    end_effector_mass: 0.4
    end_effector_com: [0.005, -0.003, 0.045]
    end_effector_inertia: [6.0e-4, 5.5e-4, 3.0e-4, 2.0e-5, 0.0, -1.0e-5]
