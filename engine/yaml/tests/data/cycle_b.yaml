include:
  - cycle_a.yaml
trees:
  B:
    root: AlwaysSuccess
