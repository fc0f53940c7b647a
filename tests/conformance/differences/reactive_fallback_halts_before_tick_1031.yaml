trees:
  Main:
    root:
      ReactiveFallback:
        children:
          - Scripted: {name: first, statuses: [failure, running]}
          - Scripted: {name: second, statuses: [running]}
expect:
  doc: >
    DIFFERENCE (BT.CPP #1031), ReactiveFallback: the running second child is halted before the
    first child, an action starting from idle, is entered.
  ticks:
    - root: running
    - root: running
      events:
        - halt ReactiveFallback/second
        - status ReactiveFallback/second running->idle
        - tick ReactiveFallback/first running
        - status ReactiveFallback/first idle->running
        - tick ReactiveFallback running
