<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence name="root_sequence">
      <SetBlackboard name="say_hello" output_key="message" value="hello"/>
      <Script name="ThinkWhatToSay" code="the_answer := 'The answer is 42'"/>
      <SetBlackboard name="say_answer" output_key="message" value="{the_answer}"/>
      <ScriptCondition name="said" code="message == 'The answer is 42'"/>
    </Sequence>
  </BehaviorTree>
</root>
