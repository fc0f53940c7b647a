trees:
  Main:
    root:
      Sequence:
        children:
          - Fallback:
              children:
                - WasEntryUpdated: {name: changed, entry: "{x}"}
                - ForceSuccess: {child: {AlwaysFailure: {name: unchanged}}}
          - Scripted: {name: s, statuses: [success]}
expect:
  doc: >
    WasEntryUpdated succeeds if the entry was written since the node last looked (every write
    counts, even of the same value), fails otherwise and when the entry is unset. BT.CPP 4.6+:
    include/behaviortree_cpp/actions/updated_action.h, src/actions/updated_action.cpp (entry
    sequence_id).
  ticks:
    - root: success
      nodes: {Sequence/Fallback/changed: {ticks: 1}, Sequence/Fallback/ForceSuccess/unchanged: {ticks: 1}}
    - root: success
      set: {x: 1}
      nodes: {Sequence/Fallback/ForceSuccess/unchanged: {ticks: 1}}
    - root: success
      nodes: {Sequence/Fallback/ForceSuccess/unchanged: {ticks: 2}}
    - root: success
      set: {x: 1}
      nodes: {Sequence/Fallback/ForceSuccess/unchanged: {ticks: 2}}
