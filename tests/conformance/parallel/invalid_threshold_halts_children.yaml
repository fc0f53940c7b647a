trees:
  Main:
    root:
      Parallel:
        success_count: "{need}"
        children:
          - Scripted: {name: a, statuses: [running]}
          - Sequence:
              name: raise
              children:
                - Scripted: {name: wait, statuses: [running, success]}
                - SetBlackboard: {output_key: "{need}", value: 5}
                - Scripted: {name: hang, statuses: [running]}
expect:
  doc: >
    A threshold read from a key that no longer fits the children fails the Parallel with an
    error event, and halts its running children first, so that nothing keeps running unpolled
    (a difference from BT.CPP, which throws).
  set: {need: 2}
  ticks:
    - root: running
    - root: running
    - root: failure
      halts: [Parallel/a, Parallel/raise/hang, Parallel/raise]
      nodes:
        Parallel/a: {halts: 1, status: idle}
        Parallel/raise/hang: {halts: 1, status: idle}
