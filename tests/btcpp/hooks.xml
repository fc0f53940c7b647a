<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <Script code="n := 0"/>
      <AlwaysFailure name="fails" _onFailure="n += 1" _post="n *= 10"/>
    </Sequence>
  </BehaviorTree>
</root>
