//! `bt-run` end to end: exit codes, diagnostics, and the files it writes.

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
    let dir = std::env::temp_dir().join(format!("bt-run-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir.join(name)
}

fn write_tree(name: &str, text: &str) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, text).expect("write tree");
    p
}

#[test]
fn pin_insertion_succeeds_on_the_simulated_cell_with_a_summary() {
    let out = bt_run(&["trees/pin_insertion.yaml"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    for want in [
        "outcome    success",
        "cell       paper bimanual cell (simulated) (seed 1)",
        "primitives (the paper's Table II):",
        "longest-running leaves",
        "x real time",
    ] {
        assert!(stdout.contains(want), "missing `{want}` in:\n{stdout}");
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("start    pin_insertion/"), "{stderr}");
    // The two `Holding` guards re-checked every tick by their ReactiveSequence are said once,
    // with a count, not 1,924 times each (the log was 3,934 lines; issue 12).
    let lines = stderr.lines().count();
    assert!(lines < 200, "{lines} lines on stderr");
    assert!(
        stderr.contains("left_holds_pin (the same on the next "),
        "{stderr}"
    );
}

#[test]
fn exit_codes() {
    let fail = write_tree("fail.yaml", "trees: {M: {root: AlwaysFailure}}\n");
    assert_eq!(bt_run(&[fail.to_str().unwrap()]).status.code(), Some(1));
    let forever = write_tree(
        "forever.yaml",
        "trees: {M: {root: {Scripted: {statuses: [running]}}}}\n",
    );
    let out = bt_run(&[forever.to_str().unwrap(), "--max-ticks", "50"]);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stdout).contains("stopped by --max-ticks"));
    assert_eq!(bt_run(&["does/not/exist.yaml"]).status.code(), Some(2));
    let skipped = write_tree(
        "skipped.yaml",
        "trees: {M: {root: {AlwaysFailure: {skip_if: \"true == true\"}}}}\n",
    );
    let out = bt_run(&[skipped.to_str().unwrap(), "--max-ticks", "50"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("outcome    skipped"));
    assert_eq!(
        bt_run(&["trees/pin_insertion.yaml", "--validate"])
            .status
            .code(),
        Some(0)
    );
    assert_eq!(
        bt_run(&["trees/pin_insertion.yaml", "--rate", "0"])
            .status
            .code(),
        Some(2)
    );
}

#[test]
fn misspelt_kind_wrong_type_and_include_cycle_exit_2_with_located_help() {
    let t = write_tree(
        "typo.yaml",
        "trees:\n  M:\n    root:\n      Sequnce:\n        children: [AlwaysSuccess]\n",
    );
    let out = bt_run(&[t.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown node kind `Sequnce`")
            && err.contains("typo.yaml:4:7")
            && err.contains("did you mean `Sequence`?"),
        "{err}"
    );

    let t = write_tree(
        "type.yaml",
        "trees:\n  M:\n    root:\n      Timeout: {msec: 1.5s, child: AlwaysSuccess}\n",
    );
    let out = bt_run(&[t.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("port `msec` (int): expected an int") && err.contains("type.yaml:4:23"),
        "{err}"
    );

    let a = write_tree(
        "cyc_a.yaml",
        "include: [cyc_b.yaml]\ntrees: {A: {root: AlwaysSuccess}}\n",
    );
    write_tree(
        "cyc_b.yaml",
        "include: [cyc_a.yaml]\ntrees: {B: {root: AlwaysSuccess}}\n",
    );
    let out = bt_run(&[a.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("include cycle:") && err.contains(".yaml:1:11"),
        "{err}"
    );
}

#[test]
fn events_file_is_one_json_object_per_event() {
    let ev = tmp("events.jsonl");
    let out = bt_run(&[
        "trees/examples/try_catch.yaml",
        "--events",
        ev.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let text = std::fs::read_to_string(&ev).expect("events written");
    let mut kinds = std::collections::BTreeSet::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("each line is JSON");
        for field in ["tick", "time", "node", "event"] {
            assert!(v.get(field).is_some(), "missing {field}: {line}");
        }
        let kind = v["event"].as_str().unwrap().to_string();
        match kind.as_str() {
            "log" | "enter" => {}
            "tree" => assert!(v["nodes"].is_array(), "{line}"),
            "sample" => {
                assert!(v["arm"].is_string() && v["force"][2].is_number(), "{line}");
                assert!(v["position"][2].is_number(), "{line}");
            }
            "blackboard" => assert!(v["entries"].is_array(), "{line}"),
            _ => assert!(v["status"].is_string(), "{line}"),
        }
        kinds.insert(kind);
    }
    for want in [
        "tick",
        "status",
        "enter",
        "tree",
        "sample",
        "blackboard",
        "truth",
    ] {
        assert!(kinds.contains(want), "no {want}: {kinds:?}");
    }
    // The recording starts with the tree, so a replay can draw it.
    assert!(
        text.starts_with(
            r#"{"tick":0,"time":0.0,"node":"","event":"tree","nodes":[{"path":"insert_or_retreat""#
        ),
        "{text}"
    );
    // Each `tick` line of a node follows its `enter` in the same tick.
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    for (i, v) in lines.iter().enumerate() {
        if v["event"] == "tick" {
            assert!(
                lines[..i].iter().rev().any(|u| u["event"] == "enter"
                    && u["node"] == v["node"]
                    && u["tick"] == v["tick"]),
                "a tick without its enter: {v}"
            );
        }
    }
    // The catch child runs in the tick where `insert` failed.
    assert!(
        text.contains(r#""node":"insert_or_retreat/retreat","event":"tick","status":"running""#),
        "{text}"
    );
}

#[test]
fn trace_file_is_chrome_trace_json() {
    let tree = write_tree(
        "traced.yaml",
        "trees: {M: {root: {Sequence: {name: seq, children: [{Sleep: {name: wait, msec: 500}}, {Sleep: {name: more, msec: 200}}]}}}}\n",
    );
    let tr = tmp("trace.json");
    let out = bt_run(&[
        tree.to_str().unwrap(),
        "--trace",
        tr.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&tr).unwrap()).expect("trace is JSON");
    let events = v["traceEvents"].as_array().expect("traceEvents");
    let spans: Vec<&serde_json::Value> = events.iter().filter(|e| e["ph"] == "X").collect();
    let span = |name: &str| {
        spans
            .iter()
            .find(|e| e["name"] == name)
            .unwrap_or_else(|| panic!("no span {name}"))
    };
    assert_eq!(span("wait")["ts"].as_f64(), Some(0.0));
    assert_eq!(span("wait")["dur"].as_f64(), Some(5.0e5));
    assert_eq!(span("more")["ts"].as_f64(), Some(5.0e5));
    assert_eq!(span("seq")["dur"].as_f64(), Some(7.0e5));
    for s in spans {
        assert!(
            s["ts"].is_number()
                && s["dur"].as_f64().unwrap() >= 0.0
                && s["pid"].is_number()
                && s["tid"].is_number()
        );
    }
    // The arms' signals ride along as counters, one sample per tick.
    let counters: Vec<&serde_json::Value> = events.iter().filter(|e| e["ph"] == "C").collect();
    let force: Vec<_> = counters
        .iter()
        .filter(|e| e["name"] == "left force (N, base frame)")
        .collect();
    assert!(force.len() >= 70, "{} force samples", force.len());
    assert!(force[0]["args"]["fz"].is_number());
    assert!(counters.iter().any(|e| e["name"] == "right contact"));
}

#[test]
fn set_overrides_tree_inputs_and_rejects_wrong_types() {
    let out = bt_run(&[
        "trees/examples/reactive_guard.yaml",
        "--set",
        "path_clear=false",
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let out = bt_run(&[
        "trees/examples/reactive_guard.yaml",
        "--set",
        "path_clear=maybe",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected a bool"));
}

#[test]
fn dot_output_is_a_digraph() {
    let out = bt_run(&["trees/pin_insertion.yaml", "--dot", "-"]);
    assert_eq!(out.status.code(), Some(0));
    let dot = String::from_utf8_lossy(&out.stdout);
    assert!(
        dot.starts_with("digraph tree {")
            && dot.contains("approach_pregrasp")
            && dot.contains("->"),
        "{dot}"
    );
}

#[test]
fn numeric_flags_out_of_range_exit_2_with_the_valid_range() {
    for rate in [
        "1e-20", "0.0009", "NaN", "inf", "-inf", "0", "-0", "-1", "1e300", "3", "1001",
    ] {
        let flag = format!("--rate={rate}");
        let out = bt_run(&["trees/pin_insertion.yaml", &flag, "--max-ticks", "1"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag}: {err}");
        assert!(err.contains("0.001 to 1000 Hz"), "{flag}: {err}");
        assert!(!err.contains("panicked"), "{flag}: {err}");
    }
    // The slowest rate runs (one tick, then the tick limit).
    let out = bt_run(&[
        "trees/pin_insertion.yaml",
        "--rate",
        "0.001",
        "--max-ticks",
        "1",
        "-q",
    ]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Integers: clap refuses what does not parse (negative, fractional, too large) with exit 2.
    for args in [
        ["--max-ticks", "-1"],
        ["--max-ticks", "1e3"],
        ["--max-ticks", "18446744073709551616"],
        ["--trials", "-1"],
        ["--trials", "NaN"],
        ["--seed", "-1"],
    ] {
        let out = bt_run(&["trees/pin_insertion.yaml", args[0], args[1]]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // Seeds S..S+N-1 must exist: the largest seed alone is fine, one more is not.
    let max = u64::MAX.to_string();
    let out = bt_run(&["trees/pin_insertion.yaml", "--trials", "2", "--seed", &max]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("runs past the largest seed"));
    let out = bt_run(&[
        "trees/pin_insertion.yaml",
        "--trials",
        "1",
        "--seed",
        &max,
        "--max-ticks",
        "1",
        "-q",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = bt_run(&["trees/pin_insertion.yaml", "--trials", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn max_ticks_0_ticks_nothing() {
    let ev = tmp("no_ticks.jsonl");
    let out = bt_run(&[
        "trees/pin_insertion.yaml",
        "--max-ticks",
        "0",
        "--events",
        ev.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(3), "{stdout}");
    assert!(
        stdout.contains("stopped by --max-ticks") && stdout.contains("ticks      0 "),
        "{stdout}"
    );
    // Not one node event: no node ticked, so no gripper or arm command was sent. The lines are
    // the tree, the cell's state as it stands (samples, the blackboard) and the simulator's
    // ground truth, which ends every simulated run's file.
    let events = std::fs::read_to_string(&ev).expect("events written");
    let lines: Vec<&str> = events.lines().collect();
    assert!(
        lines
            .iter()
            .all(|l| ["tree", "sample", "blackboard", "truth"]
                .iter()
                .any(|k| l.contains(&format!(r#""node":"","event":"{k}""#)))),
        "{events}"
    );
    assert!(
        lines[lines.len() - 1].starts_with(
            r#"{"tick":0,"time":0.0,"node":"","event":"truth","status":"failure","inserted":null,"#
        ),
        "{events}"
    );
    let out = bt_run(&[
        "trees/pin_insertion.yaml",
        "--max-ticks",
        "0",
        "--trials",
        "2",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("did not finish within 0 ticks"), "{stdout}");
}

#[test]
fn set_of_a_key_that_is_not_an_input_exits_2_with_did_you_mean() {
    let out = bt_run(&["trees/pin_insertion.yaml", "--set", "stratgy=direct"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--set stratgy: not an input of the main tree")
            && err.contains("did you mean `strategy`?")
            && err.contains("are: strategy, perception_error, coordinated, plan"), // as the file declares them
        "{err}"
    );
    assert!(out.stdout.is_empty(), "it ran");
    for bad in ["=3", " =3", "spede=0.05", "nokey"] {
        for extra in [&[][..], &["--trials", "2"][..]] {
            let mut args = vec!["trees/pin_insertion.yaml", "--set", bad];
            args.extend_from_slice(extra);
            let out = bt_run(&args);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "--set {bad} {extra:?}: {err}");
            assert!(
                err.contains("the inputs of the main tree `PinInsertion` are: "),
                "{err}"
            );
            assert!(out.stdout.is_empty(), "--set {bad} {extra:?} ran");
        }
    }
}

#[test]
fn no_colour_codes_when_stderr_is_not_a_terminal() {
    // BT_LOG=debug: tracing writes log lines, which it colours by default.
    let out = Command::new(env!("CARGO_BIN_EXE_bt-run"))
        .current_dir(root())
        .args(["trees/pin_insertion.yaml", "--max-ticks", "5"])
        .env("BT_LOG", "debug")
        .env_remove("NO_COLOR")
        .output()
        .expect("bt-run runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("DEBUG"), "no log lines to check:\n{err}");
    assert!(
        !err.contains('\x1b'),
        "escape codes in piped stderr:\n{err}"
    );
    assert!(!String::from_utf8_lossy(&out.stdout).contains('\x1b'));
}

#[test]
fn help_documents_the_exit_codes_and_that_skipped_is_0() {
    let out = bt_run(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(
        help.contains("0  the root succeeded, or was skipped")
            && help.contains("SIGTERM or\n     SIGHUP"),
        "{help}"
    );
}

#[test]
fn trials_report_the_simulators_ground_truth_beside_the_trees_verdict() {
    let out = bt_run(&["trees/pin_insertion.yaml", "--trials", "2", "--seed", "1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("success    2/2 = 100.0% (95% CI 34.2-100.0%, Wilson): the tree and the ground truth both say success")
            && stdout.contains("verdict    2/2 = 100.0% by the tree's own verdict")
            && stdout.contains("truth      2/2 = 100.0% with the pin inserted and released")
            && stdout.contains("misverdicts 0: "),
        "{stdout}"
    );
    let out = bt_run(&["trees/pin_insertion.yaml", "--seed", "1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("truth      the pin is inserted in hole 1 and released (simulator): tip "),
        "{stdout}"
    );
}

/// The timeline names every primitive beside its number, and no two labels overlap (at the
/// 7 px a character the figure assumes for its 12 px font).
#[test]
fn timeline_labels_name_the_primitives_and_never_overlap() {
    let svg_path = tmp("timeline_labels.svg");
    let out = bt_run(&[
        "trees/pin_insertion.yaml",
        "-q",
        "--timeline",
        svg_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let mut labels: Vec<(f64, f64, String)> = Vec::new();
    for part in svg.split(r#"<text class="label" "#).skip(1) {
        let attr = |name: &str| -> f64 {
            let start = part.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            let end = start + part[start..].find('"').unwrap();
            part[start..end].parse().unwrap()
        };
        let text = &part[part.find('>').unwrap() + 1..part.find("</text>").unwrap()];
        labels.push((attr("x"), attr("y"), text.to_string()));
    }
    assert!(labels.len() >= 20, "{} labels", labels.len());
    for want in [
        "2 approach",
        "5 contact",
        "9 grasp",
        "14 contact-push",
        "16 slide",
        "3 release",
    ] {
        assert!(labels.iter().any(|l| l.2 == want), "no `{want}` label");
    }
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[i + 1..] {
            if (a.1 - b.1).abs() >= 12.0 {
                continue;
            }
            let (wa, wb) = (7.0 * a.2.len() as f64 / 2.0, 7.0 * b.2.len() as f64 / 2.0);
            assert!(
                a.0 + wa <= b.0 - wb || b.0 + wb <= a.0 - wa,
                "labels overlap: {a:?} and {b:?}"
            );
        }
    }
}

/// The shipped dry-run mock cell scripts a world (bodies, objects, the table), so the paper's
/// tree runs through its grasps and its pick and place, and stops where the mocks have no
/// contact, saying so (issue 12 §5).
#[test]
fn the_dry_run_mock_cell_runs_the_pin_insertion_to_a_clear_end() {
    let out = bt_run(&[
        "trees/pin_insertion.yaml",
        "--cell",
        "trees/cells/dry_run_mock.yaml",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    for want in [
        "9 grasp            position   left",
        "9 grasp            position   right",
        "11 move            position   right  right: move the stick to the insertion area",
    ] {
        assert!(stdout.contains(want), "missing `{want}` in:\n{stdout}");
    }
    assert!(
        stderr.contains("contact_stick: contact-hold: no contact within 30.0 mm of travel"),
        "{stderr}"
    );
    assert!(!stderr.contains("unknown rigid body"), "{stderr}");
}

// BehaviorTree.CPP XML: `tree.xml` loads and runs like the YAML it came from, `--export
// yaml|xml` converts both ways, and XML mistakes exit 2 with located diagnostics.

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
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"Main\">\n    <Sequnce>\n      <SequenceStar><AlwaysSuccess/></SequenceStar>\n    </Sequnce>\n  </BehaviorTree>\n</root>\n",
    )
    .expect("write");
    let out = bt_run(&[s(&bad)]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("mistakes.xml:4:8"), "{err}");
    assert!(err.contains("a BT.CPP v3 name"), "{err}");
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

/// A main-tree input `perception_error` takes the cell's declared perception error: the
/// simulated tracker's bound, a `perception:` section, or `--set` over both.
#[test]
fn the_cells_perception_error_reaches_the_tree() {
    let tree = write_tree(
        "perception.yaml",
        "main: T\ntrees:\n  T:\n    ports:\n      perception_error: {type: float, default: 0.5}\n    root:\n      AlwaysSuccess: {name: ok}\n",
    );
    let cell = tmp("declared.yaml");
    std::fs::write(
        &cell,
        "name: declared\nperception: {position_error: 0.002, orientation_error: 0.01}\n",
    )
    .expect("write cell");
    let tree = tree.to_str().expect("utf-8");
    for (extra, want) in [
        (vec![], "perception_error (float) = 0.003"),
        (
            vec!["--cell", "trees/cells/variation/perception_08mm.yaml"],
            "perception_error (float) = 0.008",
        ),
        (
            vec!["--cell", cell.to_str().expect("utf-8")],
            "perception_error (float) = 0.002",
        ),
        (
            vec![
                "--cell",
                "trees/cells/variation/perception_08mm.yaml",
                "--set",
                "perception_error=0.1",
            ],
            "perception_error (float) = 0.1",
        ),
    ] {
        let mut args = vec![tree, "--blackboard"];
        args.extend(extra.iter().copied());
        let out = bt_run(&args);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains(want),
            "{args:?}: wanted `{want}` in {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let bad = tmp("bad_perception.yaml");
    std::fs::write(
        &bad,
        "name: bad\nperception: {position_error: -1, orientation_error: 0}\n",
    )
    .expect("write cell");
    let out = bt_run(&[tree, "--cell", bad.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("perception: position_error must be in"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `-q` on one run: nothing on stdout but what was asked for (the exit code is the outcome).
#[test]
fn quiet_prints_no_banner_and_no_summary() {
    let tree = write_tree(
        "quiet.yaml",
        "main: T\ntrees:\n  T:\n    root:\n      AlwaysSuccess: {name: ok}\n",
    );
    let tree = tree.to_str().expect("utf-8");
    let out = bt_run(&[tree, "-q"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("cell:"),
        "no banner"
    );
    let out = bt_run(&[tree, "-q", "--blackboard"]);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("blackboard:"));
    let out = bt_run(&[tree]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("outcome    success"));
}
