include:
  - not_there.yaml
trees:
  A:
    root: AlwaysSuccess
