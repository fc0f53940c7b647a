<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <Script code="move_goal := '1;2;3'"/>
      <SubTree ID="MoveRobot" target="{move_goal}" result="{move_result}"/>
      <ScriptCondition name="reached" code="move_result == 'goal reached'"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="MoveRobot">
    <Fallback>
      <Sequence>
        <Sleep name="MoveBase" msec="20"/>
        <SetBlackboard output_key="result" value="goal reached"/>
      </Sequence>
      <ForceFailure>
        <SetBlackboard output_key="result" value="error"/>
      </ForceFailure>
    </Fallback>
  </BehaviorTree>
</root>
