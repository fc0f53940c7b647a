<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <!-- script enums (register them with registerScriptingEnum): RED = 0, BLUE = 1, GREEN = 2, THE_ANSWER = 42 -->
  <BehaviorTree ID="MainTree">
    <Sequence>
      <Script code=" msg:='hello world' "/>
      <Script code=" A:=THE_ANSWER; B:=3.14; color:=RED "/>
      <Precondition if="A&gt;B &amp;&amp; color != BLUE" else="FAILURE">
        <Sequence>
          <ScriptCondition name="say_A" code="A == 42"/>
          <ScriptCondition name="say_B" code="B == 3.14"/>
          <ScriptCondition name="say_msg" code="msg == 'hello world'"/>
          <ScriptCondition name="say_color" code="color == RED"/>
        </Sequence>
      </Precondition>
    </Sequence>
  </BehaviorTree>
</root>
