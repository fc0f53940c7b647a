expect:
  doc: >-
    WaitValueUpdate (BT.CPP decorators/updated_decorator.cpp): Running while the entry has not
    been written since it last looked (an unset entry counts as not updated), then ticks the child.
  ticks:
    - root: running
      repeat: 2
      nodes: {WaitValueUpdate/on_update: {ticks: 0}}
    - root: success
      set: {x: 5}
      nodes: {WaitValueUpdate/on_update: {ticks: 1}}
