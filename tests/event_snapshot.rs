//! An event-stream snapshot of one representative tree, so that any change in event order
//! shows up in review (`cargo insta review`).

use bt_core::{Recorder, Registry};
use std::time::Duration;
use workspace_tests::event_line;

const TREE: &str = r#"
trees:
  Main:
    root:
      ReactiveSequence:
        children:
          - Check: {name: safe, expr: "{force} < 5.0"}
          - Fallback:
              name: approach
              children:
                - Timeout:
                    msec: 20
                    child: {Scripted: {name: fast, statuses: [running]}}
                - Sequence:
                    name: slow
                    children:
                      - Scripted: {name: probe, statuses: [running, success]}
                      - Scripted: {name: insert, statuses: [running]}
"#;

#[test]
fn reactive_fallback_timeout_event_stream() {
    let mut tree = bt_yaml::load_str(TREE, "snapshot.yaml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)))
        .tree;
    let slot = tree
        .blackboard_mut()
        .set_root("force", bt_core::Value::Float(1.0))
        .expect("set force");
    let mut out = String::new();
    for k in 0..6u64 {
        if k == 5 {
            // The force limit trips: the reactive condition fails and halts the insert.
            tree.blackboard_mut()
                .write(slot, bt_core::Value::Float(7.5))
                .expect("write force");
        }
        let mut rec = Recorder::default();
        let st = tree.tick(Duration::from_millis(10 * k), &mut rec);
        out.push_str(&format!(
            "--- tick {} at {} ms -> {}\n",
            k + 1,
            10 * k,
            st.as_str()
        ));
        for e in &rec.events {
            out.push_str(&event_line(e));
            out.push('\n');
        }
    }
    insta::assert_snapshot!(out);
}
