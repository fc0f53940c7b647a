//! `bt-run` with BehaviorTree.CPP XML: `tree.xml` loads and runs like the YAML it came from,
//! `--export yaml|xml` converts both ways, and XML mistakes exit 2 with located diagnostics.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bt_run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bt-run"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("bt-run runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bt-run-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir.join(name)
}

fn ok(out: &Output) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn the_pin_insertion_exported_to_xml_runs_with_the_same_events() {
    let xml = tmp("pin.xml");
    ok(&bt_run(&[
        "--export",
        "xml",
        "trees/pin_insertion.yaml",
        "-o",
        s(&xml),
    ]));
    let text = std::fs::read_to_string(&xml).expect("exported");
    assert!(
        text.contains("<root BTCPP_format=\"4\" main_tree_to_execute=\"PinInsertion\">"),
        "{text}"
    );
    // The subtrees of the included files are in the one file.
    for t in ["CompliantGrasp", "PickAndPlace", "CompliantInsertion"] {
        assert!(text.contains(&format!("<BehaviorTree ID=\"{t}\">")), "{t}");
    }
    assert!(text.contains("<Action ID=\"Approach\">"), "{text}");
    let (from_xml, from_yaml) = (tmp("xml.jsonl"), tmp("yaml.jsonl"));
    ok(&bt_run(&[s(&xml), "-q", "--events", s(&from_xml)]));
    ok(&bt_run(&[
        "trees/pin_insertion.yaml",
        "-q",
        "--events",
        s(&from_yaml),
    ]));
    let (a, b) = (
        std::fs::read(&from_xml).expect("events"),
        std::fs::read(&from_yaml).expect("events"),
    );
    assert!(a.len() > 10_000, "a whole run's events");
    assert!(a == b, "the XML run's events differ from the YAML run's");
}

#[test]
fn export_converts_both_ways_and_to_stdout() {
    let xml = tmp("modes.xml");
    ok(&bt_run(&[
        "--export",
        "xml",
        "trees/examples/switch_modes.yaml",
        "-o",
        s(&xml),
    ]));
    let yaml = tmp("modes.yaml");
    ok(&bt_run(&["--export", "yaml", s(&xml), "-o", s(&yaml)]));
    let back = std::fs::read_to_string(&yaml).expect("exported");
    assert!(
        back.contains("cases:\n        - explore\n        - insert"),
        "{back}"
    );
    // The converted file runs, and takes --set like the original.
    let out = bt_run(&[s(&yaml), "--set", "mode=insert", "-q"]);
    ok(&out);
    let out = bt_run(&["--export", "xml", s(&yaml), "-o", "-"]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("<?xml version=\"1.0\""));
    let out = bt_run(&[s(&xml), "--validate"]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("valid: `Modes`"));
}

#[test]
fn export_needs_an_output_and_a_valid_tree() {
    let out = bt_run(&["--export", "xml", "trees/pin_insertion.yaml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--output"));
    let bad = tmp("bad.yaml");
    std::fs::write(&bad, "trees:\n  Main:\n    root: {Sleep: {msce: 5}}\n").expect("write");
    let out = bt_run(&["--export", "xml", s(&bad), "-o", s(&tmp("bad.xml"))]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("did you mean `msec`?"));
    assert!(!tmp("bad.xml").exists());
}

#[test]
fn xml_mistakes_exit_2_at_file_line_col() {
    let bad = tmp("mistakes.xml");
    std::fs::write(
        &bad,
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"Main\">\n    <Sequnce>\n      <Script code=\"x := 1\"/>\n    </Sequnce>\n  </BehaviorTree>\n</root>\n",
    )
    .expect("write");
    let out = bt_run(&[s(&bad)]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("mistakes.xml:4:8"), "{err}");
    assert!(err.contains("not supported yet: issue 11 §2"), "{err}");
    std::fs::write(
        &bad,
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"Main\">\n    <Sequnce>\n      <AlwaysSuccess/>\n    </Sequnce>\n  </BehaviorTree>\n</root>\n",
    )
    .expect("write");
    let out = bt_run(&[s(&bad), "--validate"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mistakes.xml:3:6") && err.contains("did you mean `Sequence`?"),
        "{err}"
    );
    std::fs::write(
        &bad,
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"Main\">\n",
    )
    .expect("write");
    let out = bt_run(&[s(&bad)]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("malformed XML: the root node was opened but never closed")
            && err.contains("mistakes.xml:1:1"),
        "{err}"
    );
}
