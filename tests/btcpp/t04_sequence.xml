<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <ScriptCondition name="BatteryOK" code="battery_ok"/>
      <Scripted name="MoveBase" statuses="[running, running, success]"/>
      <AlwaysSuccess name="SaySomething"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <!-- our test leaf: one scripted status per tick; to BT.CPP an Action of that name -->
    <Action ID="Scripted">
      <input_port name="statuses" type="std::string"/>
    </Action>
  </TreeNodesModel>
</root>
