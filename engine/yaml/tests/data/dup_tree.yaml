include: [sub/greet.yaml]
main: Main
trees:
  Main:
    root: {SubTree: {tree: Greet, who: x}}
  Greet:
    root: AlwaysSuccess
