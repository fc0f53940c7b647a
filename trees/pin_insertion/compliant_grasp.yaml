# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Compliant grasp of the pin (left arm, Table II 0-13 s).
#
# The pin lies on the table along world x. The tracker knows it to +-3 mm and +-0.05 rad, so
# the approach uses only its tracked *position* (object_orientation: false): the tool points
# straight down with the closing axis (tool x) across the pin and the pin along tool y.
# The fingertips advance 13.9 mm between open and closed, so the height is not taken from the
# tracker: the open fingers go down until they touch the table, and the gripper closes while the
# force controller holds that contact (it backs the arm off as the tips advance).
#
# The pin is grasped off-centre, the 22 mm pads centred 1 mm inside its far end face: they
# cover its last ~12 mm, so ~18 mm protrude once it is turned to point down. Where along the pin
# the pads close is known only to the perception error: the grasp holds from ~4 mm of cover,
# and with more than ~20 mm too little protrudes to go 7.5 mm into the hole before the fingers
# meet the stick. 12 mm is the middle of that window, so it works for any error up to ±8 mm
# (a wider error needs the pin's end measured first); Insert then stops where the fingers meet
# the stick when that comes before 12 mm (`seated_depth`).
trees:
  CompliantGrasp:
    description: Grasp the lying pin with the left arm, holding contact with the table while closing.
    ports:
      plan: {type: string, default: auto, doc: "how every Approach moves when its straight line collides: auto (plan a path around), always (plan every move), never (refuse)"}
      pregrasp: {type: pose, default: [0.029, 0.0, 0.006, 3.14159265358979, 0.0, 1.5707963267949], doc: "tool pose at the pregrasp, base-frame axes at the pin's tracked origin (its near end face)"}
    root:
      Sequence:
        name: grasp
        children:
          # Pre-shape the hand to 30 mm (pin 8 mm + 2 x 11 mm for the +-3 mm tracker error).
          # From 85 mm the tips would advance 14 mm while closing, up to 24 mm/s: faster than
          # the force controller may follow in contact (10 mm/s). From 30 mm they move < 0.2 mm.
          # A helper step Table II does not list: `taxonomy: []` keeps it out of the table.
          - Release:
              name: preshape_hand
              taxonomy: []
              description: "left: open the gripper to 30 mm"
              arm: left
              width: 0.03
              speed: 0.15
              distance: 0.0
          # Tool point 1 mm inside the pin's far end (pin frame origin = near end face, +x world),
          # 10 mm above the pin's tracked axis: the tips (level with the tool point at a 30 mm
          # opening) are 7-13 mm above the table.
          - Approach:
              name: approach_pregrasp
              plan: "{plan}"
              taxonomy: 2
              description: "left: approach to the pregrasp position"
              arm: left
              object: pin
              object_orientation: false
              offset: "{pregrasp}"
              speed: 0.2
          # Guarded move down onto the table at 10 mm/s; hold 5 N.
          - ContactHold:
              name: contact_table
              taxonomy: 5
              description: "left: contact with the table"
              arm: left
              force: 5.0
              approach_speed: 0.01
              max_travel: 0.03
              hold_ms: 100
          # Both at once: the hold runs until the grasp succeeds, then the Parallel halts it,
          # which releases the force control.
          - Parallel:
              name: close_holding_contact
              success_count: 1
              children:
                - ContactHold:
                    name: hold_contact
                    taxonomy: 5
                    description: "left: close gripper maintaining contact"
                    arm: left
                    force: 5.0
                    hold_ms: -1
                    contact_threshold: 1.5
                    tare: false
                - Grasp:
                    name: grasp_pin
                    taxonomy: 9
                    description: "left: grasp the pin"
                    arm: left
                    speed: 0.05
                    force: 40.0
                    min_width: 0.007
          # Straight up, tool still pointing down (base frame, absolute height).
          - Approach:
              name: pick_up_pin
              plan: "{plan}"
              taxonomy: 11
              description: "left: pick up the pin from the table"
              arm: left
              from_current: true
              offset: [0.0, 0.0, 0.06, 0.0, 0.0, 0.0]
              speed: 0.1
