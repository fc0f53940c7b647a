# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Pick & place of the stick (right arm, Table II 13-31 s).
trees:
  PickAndPlace:
    root:
      Sequence:
        name: place_stick
        children:
          - Scripted:
              name: approach_grasp
              taxonomy: 2
              description: "right: approach to the grasp position"
              statuses: [running*900, success]
          - Scripted:
              name: grasp_stick
              taxonomy: 9
              description: "right: grasp the stick"
              statuses: [running*200, success]
          - Scripted:
              name: move_to_insertion_area
              taxonomy: 11
              description: "right: move the stick to the insertion area"
              statuses: [running*700, success]
