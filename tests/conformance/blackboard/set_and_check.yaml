trees:
  Main:
    root:
      Sequence:
        children:
          - SetBlackboard: {output_key: "{n}", value: 3}
          - Check: {name: ge, expr: "{n} >= 3"}
          - SetBlackboard: {output_key: "{m}", value: "{n}"}
          - Check: {name: copied, expr: "{m} == 3"}
          - Check: {name: lt, expr: "{n} < 3"}
expect:
  doc: >
    SetBlackboard writes a literal or another key's value and succeeds; Check succeeds when its
    comparison holds and fails otherwise.
  ticks:
    - root: failure
      nodes: {Sequence/ge: {ticks: 1}, Sequence/copied: {ticks: 1}, Sequence/lt: {ticks: 1}}
