trees:
  Main:
    root:
      Sequence:
        children:
          - TryCatch:
              name: with
              catch_on_halt: true
              children:
                - Scripted: {name: try, statuses: [running]}
                - Scripted: {name: catch, statuses: [success]}
          - TryCatch:
              name: without
              children:
                - Scripted: {name: try, statuses: [running]}
                - Scripted: {name: catch, statuses: [success]}
expect:
  doc: >
    With catch_on_halt true, halting a running TryCatch halts the try children and then ticks
    the catch child synchronously; with the default false, catch is not run.
  ticks:
    - root: running
      then_halt: true
      order: [halt Sequence/with/try, tick Sequence/with/catch success, halt Sequence/with]
      nodes:
        Sequence/with/catch: {ticks: 1, status: idle}
        Sequence/with/try: {halts: 1}
