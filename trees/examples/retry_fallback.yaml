# yaml-language-server: $schema=../../schemas/tree.schema.json
#
# Retry an attempt that fails twice before it succeeds, inside a Fallback whose second
# branch only runs if every attempt fails. A Timeout bounds the whole thing on the clock.
trees:
  RetryThenRecover:
    root:
      Timeout:
        name: bounded
        msec: 5000
        child:
          Fallback:
            name: try_or_recover
            children:
              - RetryUntilSuccessful:
                  name: retry
                  num_attempts: 3
                  child:
                    Scripted: {name: attempt, statuses: [running*3, failure, running*3, failure, running*3, success]}
              - Scripted: {name: recover, statuses: [success]}
