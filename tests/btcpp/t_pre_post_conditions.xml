<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <Script code="robot_ready := false; result := ''"/>
      <AlwaysSuccess name="MoveBase" _skipIf="!robot_ready" _onSuccess="result := 'done'"/>
      <ScriptCondition name="skipped" code="result == ''"/>
      <Script code="robot_ready := true"/>
      <AlwaysSuccess name="MoveBase2" _skipIf="!robot_ready" _onSuccess="result := 'done'" _post="n := 1"/>
      <ScriptCondition name="moved" code="result == 'done' &amp;&amp; n == 1"/>
    </Sequence>
  </BehaviorTree>
</root>
