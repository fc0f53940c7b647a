<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <Script code="sum := 0"/>
      <LoopInt queue="1;2;3" value="{v}">
        <Script name="add" code="sum += v"/>
      </LoopInt>
      <ScriptCondition name="total" code="sum == 6"/>
    </Sequence>
  </BehaviorTree>
</root>
