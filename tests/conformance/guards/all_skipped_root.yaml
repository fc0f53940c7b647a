trees:
  Main:
    root:
      Sequence:
        children:
          - AlwaysSuccess: {name: a, skip_if: "{x} == 0"}
          - AlwaysFailure: {name: b, while: "{x} != 0"}
expect:
  doc: A Sequence whose children are all skipped by guards is skipped, and so is the root.
  set: {x: 0}
  ticks:
    - root: skipped
      nodes: {Sequence/a: {ticks: 0}, Sequence/b: {ticks: 0}}
