trees:
  Main:
    root:
      Sequence:
        children:
          - ParallelAll:
              name: one_of_two
              max_failures: 2
              children:
                - Scripted: {name: a, statuses: [failure]}
                - Scripted: {name: b, statuses: [success]}
          - ParallelAll:
              name: two_of_two
              max_failures: 2
              children:
                - Scripted: {name: a, statuses: [failure]}
                - Scripted: {name: b, statuses: [failure]}
expect:
  doc: >
    ParallelAll max_failures uses >= (the BT.CPP port doc says "exceeds", the code uses >=): one
    failure with max_failures 2 succeeds, two failures fail.
  ticks:
    - root: failure
      nodes:
        Sequence/one_of_two: {ticks: 1}
        Sequence/two_of_two: {ticks: 1}
