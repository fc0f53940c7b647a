main: Main
trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Check: {name: go, expr: "{go} == true"}
          - SubTree: {name: inner, tree: Inner}
  Inner:
    root:
      Sequence:
        children:
          - Scripted: {name: work, statuses: [running]}
expect:
  doc: >
    A reactive halt reaches through a SubTree: the leaf inside is halted first, then its parents.
  set: {go: true}
  ticks:
    - root: running
    - root: failure
      set: {go: false}
      halts: [ReactiveSequence/inner/Sequence/work, ReactiveSequence/inner/Sequence, ReactiveSequence/inner]
