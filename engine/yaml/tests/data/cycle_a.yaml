include: [cycle_b.yaml]
trees:
  A:
    root: AlwaysSuccess
