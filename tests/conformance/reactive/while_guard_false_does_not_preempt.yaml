trees:
  Main:
    root:
      ReactiveFallback:
        name: rf
        children:
          - Scripted: {name: recover, statuses: [running], while: "{fault} == true"}
          - Inverter:
              name: not_ok
              child: {Check: {name: ok, expr: "{ok}"}}
          - Scripted: {name: action, statuses: [running, running, failure]}
expect:
  doc: >
    ReactiveFallback: a `while` guard that is false skips its action without starting it, and a
    condition that fails starts nothing either, so the running `action` is never halted.
  set: {fault: false, ok: true}
  ticks:
    - root: running
      repeat: 2
      halts: []
    - root: failure
      nodes: {rf/action: {ticks: 3, halts: 0}, rf/recover: {ticks: 0}}
