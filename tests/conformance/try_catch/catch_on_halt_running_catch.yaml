trees:
  Main:
    root:
      TryCatch:
        catch_on_halt: true
        children:
          - Scripted: {name: try, statuses: [running]}
          - Scripted: {name: catch, statuses: [running]}
expect:
  doc: >
    A catch child that returns running when run on halt is halted too: a halt is synchronous
    and single-shot (BT.CPP #1117).
  ticks:
    - root: running
      then_halt: true
      halts: [TryCatch/try, TryCatch/catch, TryCatch]
      nodes: {TryCatch/catch: {ticks: 1, halts: 1, status: idle}}
