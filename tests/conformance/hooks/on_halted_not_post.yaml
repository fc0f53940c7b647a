trees:
  Main:
    root:
      Sequence:
        children:
          - Script: {name: init, code: "h := 0; p := 0"}
          - Scripted: {name: a, statuses: [running], while: "{go} == true", on_halted: "h += 1", post: "p += 1", on_failure: "p += 1"}
          - ScriptCondition: {name: check, code: "h == 1 && p == 0"}
expect:
  doc: >
    `on_halted` runs when a running node is halted (here by its own `while` turning false);
    `post` does not run on a halt, as BT.CPP's code does (its docs/pre_postconditions.md says it
    does). BT.CPP: src/tree_node.cpp (haltNode = halt() then the ON_HALTED script).
  set: {go: true}
  ticks:
    - root: running
    - root: success
      set: {go: false}
      nodes: {Sequence/a: {ticks: 1, halts: 1}, Sequence/check: {ticks: 1}}
