expect:
  doc: >-
    Switch3 (BT.CPP controls/switch_node.h, read as our Switch with cases [a, b, c]): `mode` b
    ticks the second child; another value the default (the last).
  set: {mode: b}
  ticks:
    - root: success
      nodes: {Switch/is_b: {ticks: 1}, Switch/is_a: {ticks: 0}}
    - root: failure
      set: {mode: z}
      nodes: {Switch/default: {ticks: 1}}
