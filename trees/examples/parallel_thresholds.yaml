# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Parallel finishes as soon as a threshold is reached: here two successes out of three.
# The slow branch is halted when the fast two succeed.
trees:
  TwoOfThree:
    root:
      Parallel:
        name: two_of_three
        success_count: 2
        failure_count: 2
        children:
          - Scripted: {name: fast, statuses: [running*5, success]}
          - Scripted: {name: medium, statuses: [running*10, success]}
          - Scripted: {name: slow, statuses: [running*100, success]}
