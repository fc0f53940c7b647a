# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# A slow position move of the left arm: 50 mm up at 5 mm/s (10 s). For bench tests of the
# watchdogs on a cell with mock arms and real sensors or grippers: a device that goes silent
# mid-move must end it in a protective stop.
#   bt-run trees/examples/slow_move.yaml --cell trees/cells/dry_run_mock.yaml
trees:
  Main:
    root:
      Approach:
        name: lift
        arm: left
        from_current: true
        offset: {position: [0.0, 0.0, 0.05]}
        speed: 0.005
        timeout_ms: 20000
