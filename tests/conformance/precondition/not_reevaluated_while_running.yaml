trees:
  Main:
    root:
      Precondition:
        name: p
        if: "{go} == true"
        child:
          Scripted: {name: a, statuses: [running, running, success]}
expect:
  doc: >
    Precondition evaluates `if` only while its child is not running: once the child runs, a
    false condition does not stop it; when idle, false returns `else` (default failure) without
    ticking the child. BT.CPP: include/behaviortree_cpp/decorators/script_precondition.h
    (`_children_running`).
  set: {go: true}
  ticks:
    - root: running
      nodes: {p/a: {ticks: 1}}
    - root: running
      set: {go: false}
      nodes: {p/a: {ticks: 2}}
    - root: success
      nodes: {p/a: {ticks: 3}}
    - root: failure
      nodes: {p/a: {ticks: 3}}
    - root: success
      set: {go: true}
      nodes: {p/a: {ticks: 4}}
