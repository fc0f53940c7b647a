trees:
  Main:
    root:
      RetryUntilSuccessful:
        num_attempts: 3
        child: {Scripted: {name: c, statuses: [failure]}}
expect:
  doc: >
    RetryUntilSuccessful yields after a synchronous failure (child idle before the tick), so
    each attempt takes one root tick; it fails after num_attempts (BT.CPP retry_node.cpp).
  ticks:
    - root: running
      nodes: {RetryUntilSuccessful/c: {ticks: 1}}
    - root: running
      nodes: {RetryUntilSuccessful/c: {ticks: 2}}
    - root: failure
      nodes: {RetryUntilSuccessful/c: {ticks: 3}}
