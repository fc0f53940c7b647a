trees:
  Main:
    root:
      Sequence:
        children:
          - Sleep: {name: nap, msec: 60000}
          - Delay:
              delay_msec: 3600000
              child: AlwaysSuccess
expect:
  doc: >
    DIFFERENCE (BT.CPP #781): every timer reads the injected clock, never the wall clock, so a
    one-minute Sleep and a one-hour Delay finish as soon as the clock readings say so; this case
    runs in microseconds.
  ticks:
    - root: running
      at_ms: 0
    - root: running
      at_ms: 59999
    - root: running
      at_ms: 60000
      nodes: {Sequence/nap: {status: success}}
    - root: running
      at_ms: 3659999
    - root: success
      at_ms: 3660000
