# yaml-language-server: $schema=../schemas/tree.schema.json
#
# The paper's bimanual pin insertion (Table II), as three sub-tasks.
# Until the primitives exist, each leaf is a Scripted stand-in that runs for the
# time Table II gives it (at the default 100 Hz tick rate, `running*900` is 9 s).
main: PinInsertion
include:
  - pin_insertion/compliant_grasp.yaml
  - pin_insertion/pick_and_place.yaml
  - pin_insertion/compliant_insertion.yaml
trees:
  PinInsertion:
    description: Bimanual pin insertion - grasp the pin (left), place the stick (right), insert (left).
    root:
      Sequence:
        name: pin_insertion
        children:
          - SubTree: {name: compliant_grasp, tree: CompliantGrasp}
          - SubTree: {name: pick_and_place, tree: PickAndPlace}
          - SubTree: {name: compliant_insertion, tree: CompliantInsertion}
