expect:
  doc: >-
    BT.CPP tutorial 4 ("Reactive and asynchronous behaviors", examples/t04_reactive_sequence.cpp),
    with a Sequence: the asynchronous MoveBase (Scripted: running twice, then success) is resumed,
    so BatteryOK is ticked only once.
  set: {battery_ok: true}
  ticks:
    - root: running
      repeat: 2
    - root: success
      nodes: {Sequence/BatteryOK: {ticks: 1}, Sequence/MoveBase: {ticks: 3}, Sequence/SaySomething: {ticks: 1}}
