include: [sub/greet.yaml]
main: Main
trees:
  Main:
    root:
      Sequence:
        name: main
        children:
          - SubTree: {tree: Greet, who: world}
