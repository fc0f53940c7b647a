# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Compliant insertion (left arm, Table II 31-83 s).
#
# Frames: every pose here is in the left arm's base frame (world y - 0.521), whose axes are the
# world's. The stick is held by the right arm with its long axis along x (its yaw was kept by the
# pick & place), its top face up. The tool points along -y with the pin pointing straight down
# (rpy (pi/2, 0, 0): tool x = base x, tool y = up, tool z = -y).
#
# The tracker knows the stick to +-3 mm, which is six times what a plain insertion tolerates
# (0.5 mm). So the tree measures where the stick really is with the pin itself:
#   1. contact the top face 6 mm before the perceived centre hole (the true hole is then 3-9 mm
#      ahead along x: the edge slides never pass over it, and the edges are measured close to
#      it, so a stick yawed in the hand shifts the axis there little), 15 mm to one side of the
#      perceived middle (12-18 mm true: the pin's rim stays >= 3 mm inside the 25 mm
#      half-width);
#   2. slide across (+y) at 3 N and 6 mm/s until the whole pin tip is off the first long edge;
#   3. lift, move back 45 mm, contact, slide the other way (-y) to the second edge;
#   4. the middle axis is half-way between the two edge poses (EdgeMidline, which also checks
#      that they are 50 mm + 2 x 3.9 mm overshoot apart);
#   5. scratch along the axis (+x) at 3 N, compliant across it, in up to 5 lanes 0.5 mm apart,
#      until the pin drops into the hole (or dips in and is caught by its far wall: a pin
#      tilted against the hole), then insert it 12 mm at 5 N with zero lateral force (or until
#      it stops past 8 mm: bottomed out, or the fingers on the stick). A
#      missed hole or a jam is retried from the axis (3 tries).
# The figures above are for the paper's ±3 mm. The windows come from `perception_error` (e,
# the cell's declared error), in the Script at the top of ExploreAndInsert: the first contact
# e + 3 mm before the perceived hole (so the edge slides never pass over it) and at most
# 20 mm - e to the side (so the pin lands on the face), the pin 52 mm + e above the perceived
# face with 4e + 18 mm of travel to reach it (the face and where along the pin the pads hold
# are each known to e), and a hole search 2e + 8 mm long.
# `strategy: direct` replaces 1-5 by the baseline: go over the *perceived* hole and push.
trees:
  CompliantInsertion:
    description: Insert the pin into the stick's middle hole with the left arm, then release and go home.
    ports:
      plan: {type: string, default: auto, doc: "how every Approach moves when its straight line collides: auto (plan a path around), always (plan every move), never (refuse)"}
      strategy: {type: string, default: explore, doc: "explore (the paper's edge + hole search) or direct (baseline: push at the perceived hole)"}
      perception_error: {type: float, default: 0.003, doc: "m per axis, the tracker's declared error: sizes the search windows"}
    root:
      Sequence:
        name: insert_pin
        children:
          # Both hands must keep their objects while the pin explores and goes in. The two
          # conditions are re-checked every tick: if either object slips out, the running
          # primitive is halted (motion stopped, force control released) and the task fails
          # saying which gripper lost what, instead of exploring with an empty hand.
          - ReactiveSequence:
              name: while_holding
              children:
                - Holding: {name: left_holds_pin, arm: left, min_width: 0.006}
                - Holding: {name: right_holds_stick, arm: right, min_width: 0.045}
                - Switch:
                    name: strategy
                    variable: "{strategy}"
                    cases: [explore, direct]
                    children:
                      - SubTree: {name: explore, tree: ExploreAndInsert, plan: "{plan}", perception_error: "{perception_error}"}
                      - SubTree: {name: direct, tree: DirectInsert, plan: "{plan}"}
                      - AlwaysFailure: {name: unknown_strategy, description: "strategy must be explore or direct"}
          # Open to 30 mm (11 mm clear of the pin each side), then straight up along the pin
          # (tool y), clear of the stick.
          - Release:
              name: release_pin
              taxonomy: 3
              description: "left: release the pin"
              arm: left
              width: 0.03
              speed: 0.15
              distance: 0.05
              retract_speed: 0.2
              retract_direction: [0.0, 0.0, 1.0]
          - Approach:
              name: go_home
              plan: "{plan}"
              taxonomy: 2
              description: "left: go home"
              arm: left
              offset: [0.35, 0.0, 0.30, 3.14159265358979, 0.0, 0.0]
              speed: 0.2

  ExploreAndInsert:
    description: Find the stick's two edges, compute the middle axis, scratch along it to the hole and insert.
    ports:
      plan: {type: string, default: auto, doc: "how every Approach moves when its straight line collides: auto (plan a path around), always (plan every move), never (refuse)"}
      perception_error: {type: float, default: 0.003, doc: "m per axis, the tracker's declared error"}
    root:
      Sequence:
        name: explore
        children:
          # The windows, from the declared error (the header says why each).
          - Script:
              name: search_windows
              code: "above_stick := pose(-({perception_error} + 0.003), 0.011 - ({perception_error} > 0.005 ? {perception_error} - 0.005 : 0.0), 0.052 + {perception_error}, 1.5707963267949, 0.0, 0.0); contact_travel := 4 * {perception_error} + 0.018; search_length := 2 * {perception_error} + 0.008"
          # Turn the pin to point down on the way (90 degrees about tool x) and stop 10-22 mm
          # above the top face at +-3 mm (the pin tip is 29 +- 3 mm below the tool point, the top
          # +-3 mm). The pin's axis is 4.1 mm in +y from the tool point (it was pinched lying on
          # the table), so the pin lands 15 mm (12-18 mm true) to the +y side of the middle.
          - Approach:
              name: move_above_stick
              plan: "{plan}"
              taxonomy: 10
              description: "left: move the pin above the stick"
              arm: left
              object: stick
              object_orientation: false
              offset: "{above_stick}"
              speed: 0.2
          - ContactHold:
              name: contact_stick
              taxonomy: 14
              description: "left: contact between the pin and stick"
              arm: left
              force: 3.0
              approach_speed: 0.01
              max_travel: "{contact_travel}"
              hold_ms: 100
          - SlideExplore:
              name: detect_first_edge
              taxonomy: 16
              description: "left: detect first edge of the stick"
              arm: left
              direction: [0.0, 1.0, 0.0]
              normal_force: 3.0
              speed: 0.006
              event: edge
              # An edge only once the whole tip is off the face: a pin held tilted across the
              # slide loses its lowest rim point first and then rides down the edge on the rest,
              # so "force below half" would fire up to 4 mm early in one direction and bias
              # the middle axis (the default 0.5 and 0.5 mm did, 66 of 1,000 varied seeds).
              edge_fraction: 0.1
              edge_drop: 0.001
              max_distance: 0.04
              event_pose: "{edge_a}"
          - Sequence:
              name: move_above_and_contact
              children:
                # The pin hangs just past the edge: straight up before moving across.
                - Approach:
                    name: lift_off_edge
                    plan: "{plan}"
                    taxonomy: 11
                    description: "left: move above the stick"
                    arm: left
                    from_current: true
                    offset: [0.0, 0.0, 0.004, 0.0, 0.0, 0.0]
                    speed: 0.05
                # Back across: 45 mm = 3.9 mm overshoot + 25 mm to the middle + 16 mm.
                - Approach:
                    name: move_across
                    plan: "{plan}"
                    taxonomy: 11
                    description: "left: move above the stick"
                    arm: left
                    from_current: true
                    offset: [0.0, -0.045, 0.0, 0.0, 0.0, 0.0]
                    speed: 0.1
                - ContactHold:
                    name: contact_again
                    taxonomy: 14
                    description: "left: contact the stick"
                    arm: left
                    force: 3.0
                    approach_speed: 0.01
                    max_travel: 0.025
                    hold_ms: 100
          - SlideExplore:
              name: detect_second_edge
              taxonomy: 16
              description: "left: detect second edge of the stick"
              arm: left
              direction: [0.0, -1.0, 0.0]
              normal_force: 3.0
              speed: 0.006
              event: edge
              edge_fraction: 0.1
              edge_drop: 0.001
              max_distance: 0.04
              event_pose: "{edge_b}"
          # Half-way between the edges: the tool pose that centres the pin across the stick.
          - EdgeMidline:
              name: compute_middle_axis
              description: "left: compute the middle axis from the edges and the 50 mm width"
              edge_a: "{edge_a}"
              edge_b: "{edge_b}"
              axis: [1.0, 0.0, 0.0]
              width: 0.05
              overshoot: 0.0039
              tolerance: 0.003
              lift: 0.004
              above: "{axis_start}"
          - RetryUntilSuccessful:
              name: find_hole_and_insert
              num_attempts: 3
              child:
                Sequence:
                  name: attempt
                  children:
                    # Clear of the edge (first try) or out of a missed/jammed hole (retries).
                    - Approach:
                        name: lift_clear
                        plan: "{plan}"
                        taxonomy: 11
                        description: "left: move above and contact the stick"
                        arm: left
                        from_current: true
                        offset: [0.0, 0.0, 0.015, 0.0, 0.0, 0.0]
                        speed: 0.05
                    - Approach:
                        name: move_above_axis
                        plan: "{plan}"
                        taxonomy: 11
                        description: "left: move above and contact the stick"
                        arm: left
                        offset: "{axis_start}"
                        speed: 0.1
                    - ContactHold:
                        name: contact_on_axis
                        taxonomy: 14
                        description: "left: contact the stick on the middle axis"
                        arm: left
                        force: 3.0
                        approach_speed: 0.01
                        max_travel: 0.025
                        hold_ms: 100
                    # Scratch along the axis: the hole is 3-9 mm ahead. Compliant across the
                    # slide (0 N), so the rim draws the pin into a hole up to ~0.3 mm beside
                    # the line; and in 5 lanes 0.5 mm apart (0, +-0.5, +-1 mm), slid back and
                    # forth, for a hole up to ~1.2 mm off the measured axis (holes drilled off
                    # the midline, an axis estimate off by a fraction of a mm).
                    - SlideExplore:
                        name: find_hole
                        taxonomy: 16
                        description: "left: find the hole"
                        arm: left
                        direction: [1.0, 0.0, 0.0]
                        normal_force: 3.0
                        speed: 0.006
                        event: hole
                        hole_depth: 0.001
                        max_distance: "{search_length}"
                        lateral_compliance: true
                        lanes: 5
                        lane_spacing: 0.0005
                        # Five lanes of up to 32 mm (±12 mm) at 6 mm/s, the shifts and the
                        # pauses over the rim: the 30 s default timed out once at ±8 mm.
                        timeout_ms: 60000
                    # f = [0, 0, -5 N], zero force across and zero torque about the two axes
                    # across, turning about the pin's tip (26 mm below the tool point and 4 mm
                    # behind it along tool z): a pin held tilted, or a stick held pitched, wedges
                    # at a few mm, and the walls' couple then turns the pin into line. 12 mm more
                    # (13 of the 15 mm).
                    - Insert:
                        name: insert
                        taxonomy: 14
                        description: "left: insert the pin"
                        arm: left
                        force: 5.0
                        depth: 0.012
                        approach_speed: 0.01
                        lateral_compliance: true
                        angular_compliance: true
                        stall_ms: 3000
                        seated_depth: 0.008
                        # A pin wedged at the mouth by high friction: back off 0.5 mm and push
                        # again, twice, before the attempt is a jam (friction 0.6: 194 -> 196/200).
                        unjam_tries: 2
                        kp_rotation: 3.0
                        compliance_centre: [0.0, -0.026, -0.004]

  DirectInsert:
    description: "Baseline: move the pin over the perceived hole and push it in, with no exploration."
    ports:
      plan: {type: string, default: auto, doc: "how every Approach moves when its straight line collides: auto (plan a path around), always (plan every move), never (refuse)"}
      aim: {type: pose, default: [0.0, -0.0041, 0.055, 1.5707963267949, 0.0, 0.0], doc: "tool pose over the perceived middle hole, base-frame axes at the stick's tracked centre"}
    root:
      Sequence:
        name: direct
        children:
          # The pin's axis is 4.1 mm behind the closed tips along tool z (it was pinched lying on
          # the table), i.e. +4.1 mm in y from the tool point: aim that axis at the perceived hole.
          - Approach:
              name: move_above_hole
              plan: "{plan}"
              taxonomy: 10
              description: "left: move the pin above the perceived hole"
              arm: left
              object: stick
              object_orientation: false
              offset: "{aim}"
              speed: 0.2
          - ContactHold:
              name: contact_stick
              taxonomy: 14
              description: "left: contact between the pin and stick"
              arm: left
              force: 3.0
              approach_speed: 0.01
              max_travel: 0.025
              hold_ms: 100
          - Insert:
              name: insert
              taxonomy: 14
              description: "left: insert the pin"
              arm: left
              force: 5.0
              depth: 0.012
              approach_speed: 0.01
              lateral_compliance: true
