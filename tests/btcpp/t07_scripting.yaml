expect:
  doc: >-
    BT.CPP's scripting tutorial (behaviortree.dev "Introduction to Scripting",
    examples/t09_scripting.cpp): Scripts create msg, A (the enum THE_ANSWER), B and color (RED);
    a Precondition `A>B && color != BLUE` guards the SaySomething steps, here ScriptConditions on
    the same values. The enums, registered in C++ in the tutorial, come from our writer's enum
    comment.
  ticks:
    - root: success
      nodes: {Sequence/Precondition/Sequence/say_color: {ticks: 1}}
