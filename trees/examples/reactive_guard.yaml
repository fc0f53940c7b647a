# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# A ReactiveSequence re-checks its condition on every tick while the action runs.
# The tree's declared ports are its inputs, with defaults:
#   bt-run trees/examples/reactive_guard.yaml                      # succeeds after 0.5 s
#   bt-run trees/examples/reactive_guard.yaml --set path_clear=false  # fails at once
trees:
  Guarded:
    ports:
      path_clear: {type: bool, default: true, doc: "whether the path is free of obstacles"}
    root:
      ReactiveSequence:
        name: guarded_move
        children:
          - Check: {name: path_clear, expr: "{path_clear}"}
          - Sleep: {name: move, msec: 500}
