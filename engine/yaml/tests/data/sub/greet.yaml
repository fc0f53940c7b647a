trees:
  Greet:
    ports:
      who: {type: string, doc: "whom to greet"}
    root:
      Check: {name: say, expr: "{who} == world"}
