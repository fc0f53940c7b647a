trees:
  Main:
    root:
      Sequence:
        children:
          - Precondition:
              name: p
              if: "{n} > 0"
              else: skipped
              child:
                AlwaysFailure: {name: a}
          - Precondition:
              name: q
              if: "{n} > 0"
              else: success
              child:
                AlwaysFailure: {name: b}
expect:
  doc: >
    A false `if` returns the `else` status (any case: BT.CPP XML writes `SUCCESS`): skipped lets
    the Sequence go on, success too; when true the child's result is returned. BT.CPP:
    include/behaviortree_cpp/decorators/script_precondition.h (port `else`, default FAILURE).
  set: {n: 0}
  ticks:
    - root: success
      nodes: {Sequence/p/a: {ticks: 0}, Sequence/q/b: {ticks: 0}}
    - root: failure
      set: {n: 1}
      nodes: {Sequence/p/a: {ticks: 1}, Sequence/q/b: {ticks: 0}}
