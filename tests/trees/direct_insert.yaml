# The paper's task with the direct-insertion baseline, its aim settable (tests/pin_insertion.rs
# runs it on a cell with no tracker error and moves `aim` by an exact error).
main: DirectWithAim
include:
  - ../../trees/pin_insertion/compliant_grasp.yaml
  - ../../trees/pin_insertion/pick_and_place.yaml
  - ../../trees/pin_insertion/compliant_insertion.yaml
trees:
  DirectWithAim:
    ports:
      aim: {type: pose, default: [0.0, -0.0041, 0.055, 1.5707963267949, 0.0, 0.0]}
    root:
      Sequence:
        children:
          - SubTree: {name: compliant_grasp, tree: CompliantGrasp}
          - SubTree: {name: pick_and_place, tree: PickAndPlace}
          - SubTree: {name: direct, tree: DirectInsert, aim: "{aim}"}
