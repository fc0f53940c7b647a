main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - SetBlackboard: {output_key: "{secret}", value: 1}
          - SubTree: {name: inner, tree: Inner}
  Inner:
    root:
      Fallback:
        children:
          - Check: {name: peek, expr: "{secret} == 1"}
          - Scripted: {name: fallback, statuses: [success]}
expect:
  doc: >
    Without a remapping, a parent key is not visible inside a SubTree: the subtree's `secret`
    is its own, never-set entry, so the Check fails (with an error event) and the Fallback's
    second child runs.
  ticks:
    - root: success
      nodes:
        Sequence/inner/Fallback/peek: {ticks: 1}
        Sequence/inner/Fallback/fallback: {ticks: 1}
