# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Pick & place of the stick (right arm, Table II 13-31 s).
#
# The stick is grasped from above across its 50 mm width, 70 mm from its centre towards the
# robot (-x), clear of the three holes (x = -50, 0, +50 mm; the pads are 22 mm wide). Only the
# tracked position is used, so the grasp and the move are pure translations: the stick keeps its
# true yaw (0), and its long axis stays along base x for the left arm's slides. The grasp height
# comes from touching the table, not from the tracker.
#
# Insertion area: stick centre at world (0.30, -0.10), lifted so its bottom is 50 mm above the
# table. The right arm holds it there with its tool pointing down; the left arm reaches it
# with its tool pointing along -y (the pin pointing down), which keeps both wrists well inside
# their reach (docs/results.md).
trees:
  PickAndPlace:
    description: Pick the stick with the right arm and hold it in the insertion area.
    ports:
      plan: {type: string, default: auto, doc: "how every Approach moves when its straight line collides: auto (plan a path around), always (plan every move), never (refuse)"}
      perception_error: {type: float, default: 0.003, doc: "m per axis, the tracker's declared error"}
    root:
      Sequence:
        name: place_stick
        children:
          # The grasp height is not taken from the tracker: the open fingers go down beside the
          # stick until they touch the table. They start 2 mm above the tool point's nominal
          # grasp height (6 mm over the table) plus the error, so a stick tracked too low by
          # the whole error still leaves them clear, and travel the error twice more.
          - Script:
              name: grasp_window
              code: "above_grasp := pose(-0.07, 0.0, {perception_error} - 0.002, 3.14159265358979, 0.0, 1.5707963267949); table_travel := 2 * {perception_error} + 0.025"
          # Tool point 4 mm below the stick's tracked centre: the closed tips (2.3 mm behind the
          # tool point at a 50 mm width) are 5-11 mm above the table, the pads overlap >= 9 mm.
          - Approach:
              name: approach_grasp
              plan: "{plan}"
              taxonomy: 2
              description: "right: approach to the grasp position"
              arm: right
              object: stick
              object_orientation: false
              offset: "{above_grasp}"
              speed: 0.2
          - ContactHold:
              name: contact_table_beside_stick
              taxonomy: 5
              description: "right: contact the table beside the stick"
              arm: right
              force: 5.0
              approach_speed: 0.01
              max_travel: "{table_travel}"
              hold_ms: 100
          # The open tips touch the table with the tool point 13.9 mm below its top: up 19.9 mm
          # puts the tool point 6 mm over the table, 4 mm below the stick's middle height.
          - Approach:
              name: lift_to_grasp_height
              plan: "{plan}"
              taxonomy: 11
              description: "right: up to the grasp height"
              arm: right
              from_current: true
              offset: [0.0, 0.0, 0.0199, 0.0, 0.0, 0.0]
              speed: 0.05
          # 100 N: the stick is held 70 mm from its middle and pivots in the pads when the
          # torque about the closing axis passes their friction, 2 x 0.4 x F x 8 mm; pressing
          # 5 N on the middle hole plus its weight is 0.46 N m, which 40 N (0.25 N m) lets turn.
          - Grasp:
              name: grasp_stick
              taxonomy: 9
              description: "right: grasp the stick"
              arm: right
              speed: 0.1
              force: 100.0
              min_width: 0.045
          # Up first, then over (a straight line from the table would drag the stick on it).
          - Approach:
              name: lift_stick
              plan: "{plan}"
              taxonomy: 11
              description: "right: lift the stick"
              arm: right
              from_current: true
              offset: [0.0, 0.0, 0.06, 0.0, 0.0, 0.0]
              speed: 0.2
          # Right base frame: the base is at world y = -0.521.
          - Approach:
              name: move_to_insertion_area
              plan: "{plan}"
              taxonomy: 11
              description: "right: move the stick to the insertion area"
              arm: right
              offset: [0.23, 0.421, 0.055, 3.14159265358979, 0.0, 1.5707963267949]
              speed: 0.2
