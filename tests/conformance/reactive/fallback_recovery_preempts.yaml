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
                - Sleep: {name: charge, msec: 20}
          - Sleep: {name: navigate, msec: 50}
expect:
  doc: >
    When the condition fails, the recovery action starts from idle: the running `navigate` is
    halted *before* `charge` is entered, so two actions never run at once (#1031). As the
    Fallback is not reactive, `charge` runs to its end (20 ms); then `navigate` restarts from
    the beginning.
  ticks:
    - root: running
      repeat: 2
    - root: running
      set: {battery_ok: false}
      halts: [rs/navigate]
      order: [tick rs/battery/battery_ok failure, halt rs/navigate, enter rs/battery/charge]
      nodes: {rs/navigate: {halts: 1, status: idle}, rs/battery/charge: {status: running}}
    - root: running
      set: {battery_ok: true}
      halts: []
      nodes: {rs/battery/charge: {status: running}}
    - root: running
      halts: []
      order: [tick rs/battery/charge success, tick rs/battery success, enter rs/navigate]
      nodes: {rs/navigate: {ticks: 3, halts: 1, status: running}}
