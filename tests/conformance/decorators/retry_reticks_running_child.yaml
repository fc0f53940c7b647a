trees:
  Main:
    root:
      RetryUntilSuccessful:
        num_attempts: 3
        child: {Scripted: {name: c, statuses: [running, failure, success]}}
expect:
  doc: >
    A child that fails after being RUNNING is re-ticked in the same tick, without a yield
    (BT.CPP 4.10 retry_node.cpp, verified trace).
  ticks:
    - root: running
    - root: success
      events:
        - tick RetryUntilSuccessful/c failure
        - status RetryUntilSuccessful/c running->failure
        - status RetryUntilSuccessful/c failure->idle
        - tick RetryUntilSuccessful/c success
        - status RetryUntilSuccessful/c idle->success
        - status RetryUntilSuccessful/c success->idle
        - tick RetryUntilSuccessful success
        - status RetryUntilSuccessful running->success
        - status RetryUntilSuccessful success->idle
      nodes: {RetryUntilSuccessful/c: {ticks: 3}}
