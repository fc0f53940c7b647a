//! Determinism (DESIGN.md invariant 1): run A == run B. The same tree, loaded twice and ticked
//! with the same clock readings, gives identical event streams, event for event.

use bt_core::{RecordedEvent, Recorder, Registry, Status};
use std::time::Duration;

/// A tree that touches most node kinds: reactive halts, Parallel, timers, Retry, Switch,
/// SubTree remapping, guards and blackboard writes.
pub const TREE: &str = r#"
main: Main
trees:
  Main:
    root:
      Sequence:
        children:
          - SetBlackboard: {name: init, output_key: "{mode}", value: 1}
          - ReactiveSequence:
              name: watch
              children:
                - Check: {name: ok, expr: "{mode} < 3"}
                - Parallel:
                    children:
                      - Timeout:
                          msec: 50
                          child: {Scripted: {name: slow, statuses: [running, running, running, success]}}
                      - RetryUntilSuccessful:
                          num_attempts: 4
                          child: {Scripted: {name: flaky, statuses: [failure, running, failure, success]}}
                      - Sequence:
                          name: bump
                          children:
                            - Sleep: {msec: 20}
                            - SetBlackboard: {output_key: "{mode}", value: 2}
          - Switch:
              variable: "{mode}"
              cases: [1, 2]
              children:
                - AlwaysFailure
                - SubTree: {name: place, tree: Place, target: "{mode}"}
                - AlwaysFailure
          - Repeat:
              num_cycles: 3
              child:
                TryCatch:
                  children:
                    - Scripted: {name: try, statuses: [success, failure, success]}
                    - Scripted: {name: recover, statuses: [running, success]}
          - ForceSuccess:
              child: {Scripted: {name: guarded, statuses: [running, failure], skip_if: "{mode} == 1"}}
  Place:
    root:
      SequenceWithMemory:
        children:
          - Check: {expr: "{target} == 2"}
          - Delay:
              delay_msec: 30
              child: AlwaysSuccess
          - RunOnce:
              child: {Scripted: {name: once, statuses: [running, success]}}
"#;

fn run() -> (Vec<RecordedEvent>, Vec<Status>) {
    let loaded = bt_yaml::load_str(TREE, "determinism.yaml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut tree = loaded.tree;
    let mut rec = Recorder {
        with_enter: true,
        ..Recorder::default()
    };
    let mut statuses = Vec::new();
    // An uneven but fixed clock, to exercise the timers' comparisons.
    for k in 0..60u64 {
        let now = Duration::from_micros(k * 7_300 + (k % 3) * 1_100);
        statuses.push(tree.tick(now, &mut rec));
        if k == 45 {
            tree.halt(now, &mut rec);
        }
    }
    (rec.events, statuses)
}

#[test]
fn run_a_equals_run_b() {
    let (a, sa) = run();
    let (b, sb) = run();
    assert!(
        a.len() > 500,
        "the run should be nontrivial, got {} events",
        a.len()
    );
    assert!(
        sa.contains(&Status::Success),
        "the tree should finish at least once: {sa:?}"
    );
    assert_eq!(sa, sb);
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "event {i} differs");
    }
}

/// A stop's halts are a pass of their own: they carry the tick number after the last tick, so
/// a log tells them from what that tick did (issue 11 §6).
#[test]
fn a_stop_halt_carries_its_own_tick_number() {
    use bt_core::{RecordedKind, Recorder};
    let mut tree = workspace_tests::build(workspace_tests::scripted("work", &["running"]));
    let mut rec = Recorder::default();
    for t in 0..2 {
        tree.tick(std::time::Duration::from_millis(t), &mut rec);
    }
    tree.halt(std::time::Duration::from_millis(2), &mut rec);
    let halts: Vec<u64> = rec
        .events
        .iter()
        .filter(|e| e.kind == RecordedKind::Halt)
        .map(|e| e.tick)
        .collect();
    assert_eq!(halts, vec![3], "{:?}", rec.events);
}
