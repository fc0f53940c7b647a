expect:
  doc: >-
    BT.CPP tutorial 2 ("Blackboard and ports", examples/t02_basic_ports.cpp): SaySomething
    message="hello", ThinkWhatToSay text="{the_answer}", then SaySomething message="{the_answer}";
    here the output port is a Script's `:=`, the inputs SetBlackboard, and the last check reads
    the entry bare, as BT.CPP's scripts do.
  ticks:
    - root: success
      nodes: {root_sequence/said: {ticks: 1}}
