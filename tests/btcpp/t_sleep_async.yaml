expect:
  doc: >-
    An asynchronous action as BT.CPP's Sleep (actions/sleep_node.cpp; tutorial 4's "async"
    actions): Running until 30 ms of the injected clock have passed since its first tick (ticks
    every 10 ms), then Success, and the sequence goes on in the same tick.
  ticks:
    - root: running
      repeat: 3
      nodes: {Sequence/after: {ticks: 0}}
    - root: success
      nodes: {Sequence/after: {ticks: 1}}
