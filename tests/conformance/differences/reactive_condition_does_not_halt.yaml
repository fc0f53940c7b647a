trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Check: {name: cond, expr: "{go} == true"}
          - Scripted: {name: action, statuses: [running, running, success]}
expect:
  doc: >
    The #1031 fix halts the running child early only before a child that can run (decided at
    load: conditions and synchronous-only subtrees cannot). A condition in front of the action
    is re-ticked without disturbing it, exactly as in BT.CPP.
  set: {go: true}
  ticks:
    - root: running
    - root: running
      halts: []
    - root: success
      nodes: {ReactiveSequence/action: {ticks: 3, halts: 0}}
