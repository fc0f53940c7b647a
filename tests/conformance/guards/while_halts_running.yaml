trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: a, statuses: [running], while: "{go} == true"}
          - Scripted: {name: b, statuses: [success]}
expect:
  doc: >
    `while` is also checked while the node runs: when it turns false the running node is halted
    and returns skipped, so the Sequence goes on to the next child (BT.CPP _while).
  set: {go: true}
  ticks:
    - root: running
      repeat: 2
    - root: success
      set: {go: false}
      halts: [Sequence/a]
      order: [halt Sequence/a, tick Sequence/a skipped, tick Sequence/b success]
      nodes: {Sequence/a: {ticks: 2, halts: 1, status: idle}, Sequence/b: {ticks: 1}}
