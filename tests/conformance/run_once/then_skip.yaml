trees:
  Main:
    root:
      RunOnce:
        child: {Scripted: {name: c, statuses: [running, failure]}}
expect:
  doc: >
    RunOnce runs its child to completion once, then returns skipped forever (then_skip true,
    the default) without ticking it (BT.CPP run_once_node.h).
  ticks:
    - root: running
    - root: failure
    - root: skipped
      repeat: 2
      nodes: {RunOnce/c: {ticks: 2}}
