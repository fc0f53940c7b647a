# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Switch on a blackboard value, with a default branch:
#   bt-run trees/examples/switch_modes.yaml --set mode=insert
trees:
  Modes:
    ports:
      mode: {type: string, default: explore, doc: "explore or insert"}
    root:
      Switch:
        name: by_mode
        variable: "{mode}"
        cases: [explore, insert]
        children:
          - Sleep: {name: explore, msec: 200}
          - Sleep: {name: insert, msec: 100}
          - AlwaysFailure: {name: unknown_mode}
