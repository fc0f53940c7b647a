trees:
  Main:
    ports: {battery_ok: {type: bool, default: true}}
    root:
      ReactiveSequence:
        name: rs
        children:
          - Fallback:
              name: battery
              children:
                - Check: {name: battery_ok, expr: "{battery_ok}"}
                - Sleep: {name: charge, msec: 1000}
          - Sleep: {name: navigate, msec: 30}
expect:
  doc: >
    BT.CPP's commonest recovery pattern: a Fallback [condition, recovery action] in front of the
    main action. While the Fallback succeeds through its condition, no action starts in it, so the
    running `navigate` is left alone and finishes (30 ms at 10 ms per tick). The #1031 fix halts
    the running child only when an action actually starts elsewhere (difference 1a).
  ticks:
    - root: running
      repeat: 3
      halts: []
    - root: success
      nodes:
        rs/navigate: {ticks: 4, halts: 0}
        rs/battery/charge: {ticks: 0}
