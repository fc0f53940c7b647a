expect:
  doc: >-
    BT.CPP tutorial 4 (examples/t04_reactive_sequence.cpp) with a ReactiveSequence: BatteryOK is
    re-ticked on every tick while MoveBase runs; a low battery on the third tick halts MoveBase
    and fails the sequence.
  set: {battery_ok: true}
  ticks:
    - root: running
      repeat: 2
      nodes: {ReactiveSequence/MoveBase: {halts: 0}}
    - root: failure
      set: {battery_ok: false}
      nodes: {ReactiveSequence/BatteryOK: {ticks: 3}, ReactiveSequence/MoveBase: {ticks: 2, halts: 1}, ReactiveSequence/SaySomething: {ticks: 0}}
