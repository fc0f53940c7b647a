trees:
  Main:
    root:
      ReactiveSequence:
        name: rs
        children:
          - Scripted: {name: tare, statuses: [running], success_if: "{tared} == true"}
          - Scripted: {name: skipped, statuses: [running], skip_if: "{tared} == true"}
          - Scripted: {name: action, statuses: [running, running, success]}
expect:
  doc: >
    An earlier action whose guard decides it without ticking it (`success_if` true, `skip_if`
    true) does not start, so the running later child is left alone and finishes.
  set: {tared: true}
  ticks:
    - root: running
      repeat: 2
      halts: []
    - root: success
      nodes:
        rs/action: {ticks: 3, halts: 0}
        rs/tare: {ticks: 0}
        rs/skipped: {ticks: 0}
