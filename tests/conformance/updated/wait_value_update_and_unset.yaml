trees:
  Main:
    root:
      Sequence:
        children:
          - WaitValueUpdate:
              name: wait
              entry: "{goal}"
              child:
                AlwaysSuccess: {name: go}
          - UnsetBlackboard: {name: clear, key: "{goal}"}
expect:
  doc: >
    WaitValueUpdate returns running until the entry is written, then ticks the child.
    UnsetBlackboard clears the entry and succeeds; an unset entry is not an update, so the next
    run waits again (and a write of any value releases it). BT.CPP 4.6+:
    src/decorators/updated_decorator.cpp (if_not_updated RUNNING),
    include/behaviortree_cpp/actions/unset_blackboard_node.h.
  ticks:
    - root: running
      repeat: 2
      nodes: {Sequence/wait/go: {ticks: 0}}
    - root: success
      set: {goal: 1}
      nodes: {Sequence/wait/go: {ticks: 1}, Sequence/clear: {ticks: 1}}
    - root: running
      nodes: {Sequence/wait/go: {ticks: 1}}
    - root: success
      set: {goal: 1}
      nodes: {Sequence/wait/go: {ticks: 2}}
