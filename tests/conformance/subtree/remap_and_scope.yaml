main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - SetBlackboard: {name: init, output_key: "{x}", value: 5}
          - SubTree: {name: inner, tree: Inner, target: "{x}", out: "{result}"}
          - Check: {name: x_kept, expr: "{x} == 5"}
          - Check: {name: result, expr: "{result} == 3"}
  Inner:
    root:
      Sequence:
        children:
          - Check: {name: sees_target, expr: "{target} == 5"}
          - SetBlackboard: {name: local, output_key: "{x}", value: 7}
          - SetBlackboard: {name: write_out, output_key: "{out}", value: 3}
          - Scripted: {name: work, statuses: [running, success]}
expect:
  doc: >
    A SubTree has its own blackboard scope: only explicit remappings are visible through it.
    `target` reads the parent's `x`, `out` writes the parent's `result`, and the subtree's own
    `x` does not touch the parent's (BT.CPP Blackboard::create(parent), xml_parsing.cpp).
  ticks:
    - root: running
      nodes:
        Sequence/inner/Sequence/work: {ticks: 1, status: running}
        Sequence/inner: {status: running}
    - root: success
      nodes:
        Sequence/x_kept: {ticks: 1}
        Sequence/result: {ticks: 1}
