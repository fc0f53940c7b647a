<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <SetBlackboard output_key="x" value="1"/>
      <WasEntryUpdated name="was" entry="x"/>
      <SkipUnlessUpdated entry="x">
        <AlwaysSuccess name="on_update"/>
      </SkipUnlessUpdated>
      <UnsetBlackboard key="x"/>
      <Inverter>
        <ScriptCondition name="unset" code="x == 1"/>
      </Inverter>
    </Sequence>
  </BehaviorTree>
</root>
