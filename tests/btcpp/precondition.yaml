expect:
  doc: >-
    Precondition (BT.CPP decorators/script_precondition.h): `if` false returns `else` (here
    SKIPPED, written in capitals as BT.CPP parses statuses) without ticking the child; true ticks it.
  set: {go: false}
  ticks:
    - root: skipped
      nodes: {Precondition/act: {ticks: 0}}
    - root: success
      set: {go: true}
      nodes: {Precondition/act: {ticks: 1}}
