trees:
  Main:
    root:
      Sequence:
        children:
          - SkipUnlessUpdated:
              name: skip
              entry: "{goal}"
              child:
                Scripted: {name: a, statuses: [running, success]}
          - Script: {name: after, code: "n := 1"}
expect:
  doc: >
    SkipUnlessUpdated ticks its child only when the entry was written since it last looked,
    else returns skipped; a running child goes on whatever the entry does. BT.CPP 4.6+:
    src/decorators/updated_decorator.cpp (still_executing_child_, if_not_updated SKIPPED).
  ticks:
    - root: success
      nodes: {Sequence/skip/a: {ticks: 0}, Sequence/after: {ticks: 1}}
    - root: running
      set: {goal: 3}
      nodes: {Sequence/skip/a: {ticks: 1}}
    - root: success
      nodes: {Sequence/skip/a: {ticks: 2}}
    - root: success
      nodes: {Sequence/skip/a: {ticks: 2}, Sequence/after: {ticks: 3}}
