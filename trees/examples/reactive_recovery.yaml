# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# BT.CPP's recovery pattern: a Fallback [condition, recovery] in front of the main action.
# While the battery is fine, the Fallback succeeds through its condition and `navigate` is left
# running; when it is not, `charge` starts, and `navigate` is halted just before it does.
#   bt-run trees/examples/reactive_recovery.yaml                       # navigates, 0.3 s
#   bt-run trees/examples/reactive_recovery.yaml --set battery_ok=false --max-ticks 50  # charges; exit 3
trees:
  Main:
    ports:
      battery_ok: {type: bool, default: true, doc: "whether the battery needs no charge"}
    root:
      ReactiveSequence:
        name: rs
        children:
          - Fallback:
              name: battery
              children:
                - Check: {name: battery_ok, expr: "{battery_ok}"}
                - Sleep: {name: charge, msec: 1000000}
          - Sleep: {name: navigate, msec: 300}
