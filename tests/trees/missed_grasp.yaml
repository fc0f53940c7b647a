# The real compliant-grasp subtree with its pregrasp shifted 25 mm along the pin's axis, past
# its far end: the fingers close on nothing (tests/pin_insertion.rs).
main: MissedGrasp
include:
  - ../../trees/pin_insertion/compliant_grasp.yaml
trees:
  MissedGrasp:
    root:
      SubTree:
        name: compliant_grasp
        tree: CompliantGrasp
        pregrasp: [0.056, 0.0, 0.006, 3.14159265358979, 0.0, 1.5707963267949]
