trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Scripted: {name: first, statuses: [success, success, running]}
          - Scripted: {name: second, statuses: [running]}
expect:
  doc: >
    DIFFERENCE (consequence of the #1031 fix): an earlier child that *can* run is treated as a
    possible action start, so the running later child is halted before it is ticked, even when it
    then succeeds synchronously; the later child restarts. BT.CPP would let `second` continue.
    The loader warns about such a ReactiveSequence ("each restarts the others").
  ticks:
    - root: running
    - root: running
      order: [halt ReactiveSequence/second, enter ReactiveSequence/first, enter ReactiveSequence/second]
      nodes: {ReactiveSequence/second: {ticks: 2, halts: 1}}
