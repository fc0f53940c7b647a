expect:
  doc: >-
    WasEntryUpdated (actions/updated_action.cpp), SkipUnlessUpdated (decorators/updated_decorator.cpp)
    and UnsetBlackboard (actions/unset_blackboard_node.h): SetBlackboard writes `x`, so both see
    it updated; UnsetBlackboard clears it, and reading it then is an error that fails the
    condition (inverted here).
  ticks:
    - root: success
      nodes: {Sequence/was: {ticks: 1}, Sequence/SkipUnlessUpdated/on_update: {ticks: 1}}
