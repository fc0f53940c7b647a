# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Compliant grasp of the pin (left arm, Table II 0-13 s): approach above the pin,
# move down until the fingertips touch the table, and close the gripper while the
# force controller holds the contact.
trees:
  CompliantGrasp:
    root:
      Sequence:
        name: grasp
        children:
          - Scripted:
              name: approach_pregrasp
              taxonomy: 2
              description: "left: approach to the pregrasp position"
              statuses: [running*900, success]
          - Scripted:
              name: contact_table
              taxonomy: 5
              description: "left: contact with the table"
              statuses: [running*100, success]
          # The contact is held while the gripper closes: both run at once.
          - Parallel:
              name: close_holding_contact
              success_count: 1
              children:
                - Scripted:
                    name: hold_contact
                    taxonomy: 5
                    description: "left: close gripper maintaining contact"
                    statuses: [running*1000, success]
                - Sequence:
                    name: close_then_grasp
                    children:
                      - Sleep: {name: let_contact_settle, msec: 1000}
                      - Scripted:
                          name: grasp_pin
                          taxonomy: 9
                          description: "left: grasp the pin"
                          statuses: [running*100, success]
          - Scripted:
              name: pick_up_pin
              taxonomy: 11
              description: "left: pick up the pin from the table"
              statuses: [running*100, success]
