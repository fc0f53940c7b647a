trees:
  Main:
    root:
      Sequence:
        children:
          - RunOnce:
              child: {Scripted: {name: once, statuses: [success]}}
          - Scripted: {name: b, statuses: [running]}
expect:
  doc: >
    A halt does not make RunOnce forget that it ran; inside a Sequence the skipped RunOnce is
    passed over on later runs.
  ticks:
    - root: running
      then_halt: true
    - root: running
      nodes: {Sequence/RunOnce/once: {ticks: 1}, Sequence/b: {ticks: 2}}
