trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Check: {name: cond, expr: "{go} == true"}
          - Scripted: {name: action, statuses: [running, running, success]}
expect:
  doc: >
    A condition in front of the action is re-ticked without disturbing it, exactly as in BT.CPP:
    the #1031 fix halts the running child only when an action leaf starts from idle elsewhere, or
    when another child returns Running.
  set: {go: true}
  ticks:
    - root: running
    - root: running
      halts: []
    - root: success
      nodes: {ReactiveSequence/action: {ticks: 3, halts: 0}}
