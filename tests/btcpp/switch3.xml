<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Switch3 variable="{mode}" case_1="a" case_2="b" case_3="c">
      <AlwaysFailure name="is_a"/>
      <AlwaysSuccess name="is_b"/>
      <AlwaysFailure name="is_c"/>
      <AlwaysFailure name="default"/>
    </Switch3>
  </BehaviorTree>
</root>
