# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Compliant insertion (left arm, Table II 31-83 s): contact the stick, find its two
# edges by sliding, compute the middle axis, scratch along it until the hole, insert,
# release. A missed hole is retried a bounded number of times.
trees:
  CompliantInsertion:
    root:
      Sequence:
        name: insert_pin
        children:
          - Scripted:
              name: move_above_stick
              taxonomy: 10
              description: "left: move the pin above the stick"
              statuses: [running*900, success]
          - Scripted:
              name: contact_stick
              taxonomy: 14
              description: "left: contact between the pin and stick"
              statuses: [running*300, success]
          - Scripted:
              name: detect_first_edge
              taxonomy: 16
              description: "left: detect first edge of the stick"
              statuses: [running*1300, success]
          - Scripted:
              name: move_above_and_contact
              taxonomy: 11
              description: "left: move above and contact the stick"
              statuses: [running*300, success]
          - Scripted:
              name: detect_second_edge
              taxonomy: 16
              description: "left: detect second edge of the stick"
              statuses: [running*1100, success]
          - Scripted:
              name: move_above_and_contact_again
              taxonomy: 11
              description: "left: move above and contact the stick"
              statuses: [running*300, success]
          # Stand-in for the middle-axis computation from the two edges.
          - SetBlackboard: {name: compute_middle_axis, output_key: "{axis_found}", value: true}
          - RetryUntilSuccessful:
              name: find_hole_and_insert
              num_attempts: 3
              child:
                Sequence:
                  name: attempt
                  children:
                    - Scripted:
                        name: find_hole
                        taxonomy: 16
                        description: "left: find the hole"
                        statuses: [running*700, success]
                    - Scripted:
                        name: insert
                        taxonomy: 14
                        description: "left: insert the pin"
                        statuses: [running*200, success]
          - Scripted:
              name: release_pin
              taxonomy: 3
              description: "left: release the pin"
              statuses: [running*100, success]
