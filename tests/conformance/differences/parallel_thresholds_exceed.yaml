trees:
  Main:
    root:
      Parallel:
        success_count: "{need}"
        children:
          - Scripted: {name: a, statuses: [success]}
          - Scripted: {name: b, statuses: [success]}
expect:
  doc: >
    DIFFERENCE: a literal threshold larger than the number of children is a load error; one read
    from a key is checked at tick time and makes Parallel fail with an error event, without
    ticking a child. BT.CPP throws a RuntimeError from tick() in both cases.
  set: {need: 3}
  ticks:
    - root: failure
      nodes: {Parallel/a: {ticks: 0}}
      order: ["log Parallel error:"]
