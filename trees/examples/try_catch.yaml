# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# TryCatch: when a step of the try block fails, the catch child (the last) runs in the
# same tick - here a safe retreat - and the node then fails.
trees:
  SafeInsert:
    root:
      TryCatch:
        name: insert_or_retreat
        children:
          - Scripted: {name: approach, statuses: [running*3, success]}
          - Scripted: {name: insert, statuses: [running*5, failure]}
          - Scripted: {name: retreat, statuses: [running*2, success]}
