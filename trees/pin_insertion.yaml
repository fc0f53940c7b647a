# yaml-language-server: $schema=../schemas/tree.schema.json
#
# The paper's bimanual pin insertion (Section IV, Table II) on the default cell (the simulated
# paper cell; `--cell FILE` for another). Three sub-tasks, one after the other, as in the paper:
#   1. compliant grasp of the lying pin (left arm)       pin_insertion/compliant_grasp.yaml
#   2. pick & place of the stick (right arm)              pin_insertion/pick_and_place.yaml
#   3. compliant insertion: edges, middle axis, hole (left) pin_insertion/compliant_insertion.yaml
# Every primitive leaf carries its taxonomy number and a description, so `bt-run` prints a
# Table II-style timeline. Limits used (docs/results.md): free-space moves <= 0.2 m/s (the
# VS060's declared limit is 0.25 m/s), guarded contact moves 10 mm/s, slides 6 mm/s at 3 N,
# contact holds 3-5 N, insertion 5 N, grip 40 N; every force task stops at 15-20 N.
#
# `--set strategy=direct` (bt-run --baseline direct-insert) replaces the exploration by a direct
# insertion at the perceived hole position, to show why the exploration is needed.
main: PinInsertion
include:
  - pin_insertion/compliant_grasp.yaml
  - pin_insertion/pick_and_place.yaml
  - pin_insertion/compliant_insertion.yaml
trees:
  PinInsertion:
    description: Bimanual pin insertion - grasp the pin (left), place the stick (right), insert (left).
    ports:
      strategy: {type: string, default: explore, doc: "explore (edges, middle axis, hole search) or direct (baseline: insert at the perceived hole)"}
      perception_error: {type: float, default: 0.003, doc: "m per axis: how far a tracked pose may be from the truth; bt-run sets it from the cell's declared perception error (docs/cells.md), and the search windows and approach heights are sized from it"}
      coordinated: {type: bool, default: false, doc: "grasp the pin and place the stick at the same time (the paper's future work), instead of one after the other as in Table II"}
      plan: {type: string, default: auto, doc: "how every Approach moves when its straight line collides: auto (plan a path around), always (plan every move), never (refuse)"}
    root:
      Sequence:
        name: pin_insertion
        children:
          # The paper moves the arms one after the other; its future work names that as lost
          # time. The two sub-tasks use different arms and parts far apart, so they can run at
          # once: `--set coordinated=true`.
          - IfThenElse:
              name: grasp_and_place
              children:
                - Check: {name: coordinated, expr: "{coordinated}"}
                - Parallel:
                    name: both_arms
                    children:
                      - SubTree: {name: compliant_grasp, tree: CompliantGrasp, plan: "{plan}"}
                      - SubTree: {name: pick_and_place, tree: PickAndPlace, plan: "{plan}", perception_error: "{perception_error}"}
                - Sequence:
                    name: one_after_the_other
                    children:
                      - SubTree: {name: compliant_grasp, tree: CompliantGrasp, plan: "{plan}"}
                      - SubTree: {name: pick_and_place, tree: PickAndPlace, plan: "{plan}", perception_error: "{perception_error}"}
          - SubTree: {name: compliant_insertion, tree: CompliantInsertion, plan: "{plan}", strategy: "{strategy}", perception_error: "{perception_error}"}
