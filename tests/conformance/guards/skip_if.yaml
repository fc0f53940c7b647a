trees:
  Main:
    root:
      Sequence:
        children:
          - Scripted: {name: a, statuses: [failure], skip_if: "{skip} == true"}
          - Scripted: {name: b, statuses: [success]}
expect:
  doc: >
    skip_if true skips an idle node without ticking it (BT.CPP _skipIf); the Sequence goes on.
  set: {skip: true}
  ticks:
    - root: success
      nodes: {Sequence/a: {ticks: 0, status: idle}, Sequence/b: {ticks: 1}}
    - root: failure
      set: {skip: false}
      nodes: {Sequence/a: {ticks: 1}}
