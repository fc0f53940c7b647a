trees:
  Main:
    root:
      ReactiveSequence:
        name: outer
        children:
          - ReactiveFallback:
              name: inner
              children:
                - Check: {name: ok, expr: "{ok}"}
                - Scripted: {name: fix, statuses: [running]}
          - Scripted: {name: work, statuses: [running]}
expect:
  doc: >
    Preemption crosses nested reactive nodes: an action that starts deep inside an earlier child
    halts the outer node's running child first.
  set: {ok: true}
  ticks:
    - root: running
      repeat: 2
      halts: []
    - root: running
      set: {ok: false}
      halts: [outer/work]
      order: [tick outer/inner/ok failure, halt outer/work, enter outer/inner/fix]
      nodes: {outer/work: {ticks: 2, halts: 1}, outer/inner/fix: {status: running}}
