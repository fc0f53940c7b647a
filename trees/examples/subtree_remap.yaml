# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# A subtree with a declared port interface, used twice with different remappings.
# Each instance has its own blackboard scope; only `done` is shared with the parent.
main: Main
trees:
  Main:
    root:
      Sequence:
        name: main
        children:
          - SubTree: {name: left_wait, tree: TimedStep, duration: 300, finished: "{left_done}"}
          - SubTree: {name: right_wait, tree: TimedStep, duration: 200, finished: "{right_done}"}
          - Check: {name: both_done, expr: "{right_done} == true"}
  TimedStep:
    description: Waits, then reports that it finished.
    ports:
      duration: {type: int, doc: "how long to wait, in ms"}
      finished: {type: bool, direction: out, doc: "set to true when done"}
    root:
      Sequence:
        name: step
        children:
          - Sleep: {name: wait, msec: "{duration}"}
          - SetBlackboard: {name: report, output_key: "{finished}", value: true}
