trees:
  Main:
    root:
      Repeat:
        num_cycles: -1
        child: {Scripted: {name: c, statuses: [success, success, failure, skipped]}}
expect:
  doc: >
    Repeat -1 repeats forever; a child failure fails it and resets the count; a skipped child
    makes it skipped.
  ticks:
    - root: running
      repeat: 2
    - root: failure
    - root: skipped
      nodes: {Repeat/c: {ticks: 4}}
