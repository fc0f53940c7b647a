# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Grasp a part with the left gripper, then let it go: close on it (40-100 N is the lab's
# range), check that the fingers stopped on something at least 10 mm wide, open fully and back
# off 10 mm. Only the gripper and a short retract: a bench check of a real gripper on a cell
# whose arm is a mock (tests/real_drivers.rs runs it against the Robotiq emulator on loopback).
trees:
  GraspRelease:
    description: Close the left gripper on a part, then open it and back off.
    root:
      Sequence:
        name: grasp_and_release
        children:
          - Grasp:
              name: grasp_part
              taxonomy: 9
              description: "left: grasp the part"
              arm: left
              speed: 0.1
              force: 60.0
              min_width: 0.01
              timeout_ms: 3000
              measured_width: "{grasped_width}"
          - Release:
              name: release_part
              taxonomy: 3
              description: "left: release the part"
              arm: left
              width: 0.085
              speed: 0.15
              distance: 0.01
              retract_speed: 0.05
              timeout_ms: 3000
