main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - SetBlackboard: {output_key: "{secret}", value: 1}
          - SubTree: {name: inner, tree: Inner, autoremap: true}
          - Check: {name: after, expr: "{made} == 2"}
  Inner:
    root:
      Sequence:
        children:
          - Check: {name: peek, expr: "{secret} == 1"}
          - SetBlackboard: {output_key: "{made}", value: 2}
expect:
  doc: With autoremap every key of the subtree is shared with the parent under the same name.
  ticks:
    - root: success
      nodes: {Sequence/after: {ticks: 1}}
