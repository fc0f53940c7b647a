trees:
  Main:
    root:
      ReactiveSequence:
        name: rs
        children:
          - Fallback:
              name: wait
              children:
                - Check: {name: ready, expr: "{ready}"}
                - Delay: {name: settle, delay_msec: 100, child: {AlwaysSuccess: {name: done}}}
          - Scripted: {name: action, statuses: [running]}
expect:
  doc: >
    An earlier child that returns Running halts the running later child even when no action leaf
    started (a Delay is waiting): only one child of a reactive node runs at a time.
  set: {ready: true}
  ticks:
    - root: running
    - root: running
      set: {ready: false}
      halts: [rs/action]
      order: [tick rs/wait running, halt rs/action]
      nodes: {rs/action: {ticks: 1, halts: 1, status: idle}, rs/wait: {status: running}}
