//! Trials judged by the simulator's ground truth, end to end.

use serde_json::Value;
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
    let dir = std::env::temp_dir().join(format!("bt-run-sweeps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir.join(name)
}

fn text(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A tree that claims success without doing anything: every trial is a misverdict.
fn claims_success() -> PathBuf {
    let p = tmp("claims_success.yaml");
    std::fs::write(&p, "trees: {M: {root: AlwaysSuccess}}\n").expect("write tree");
    p
}

fn records(p: &Path) -> Vec<Value> {
    std::fs::read_to_string(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

#[test]
fn every_misverdict_is_counted_and_the_first_listed_by_seed() {
    let tree = claims_success();
    let whole = bt_run(&[text(&tree), "--trials", "23", "--seed", "1", "-q"]);
    let out = stdout(&whole);
    assert_eq!(
        whole.status.code(),
        Some(1),
        "a misverdict is no success:\n{out}"
    );
    for want in [
        "success    0/23 = 0.0% ",
        "verdict    23/23 = 100.0% by the tree's own verdict",
        "truth      0/23 = 0.0% with the pin inserted and released",
        "misverdicts 23: ",
        "  seed 1  the tree: success; the simulator: the pin is not inserted in a hole: tip ",
        "  seed 20  the tree: success;",
        "  and 3 more",
        "     23  seed 1  misverdict: the tree reported success",
    ] {
        assert!(out.contains(want), "missing `{want}` in:\n{out}");
    }
    assert!(
        !out.contains("  seed 21 "),
        "only the first 20 are listed:\n{out}"
    );
}

#[test]
fn events_of_a_simulated_run_end_with_one_ground_truth_record() {
    for (tree, inserted) in [("trees/pin_insertion.yaml", true), ("claims", false)] {
        let tree = if tree == "claims" {
            claims_success()
        } else {
            PathBuf::from(tree)
        };
        let ev = tmp(&format!("truth_{inserted}.jsonl"));
        let out = bt_run(&[text(&tree), "--events", text(&ev), "-q"]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let lines = records(&ev);
        let truths: Vec<&Value> = lines.iter().filter(|l| l["event"] == "truth").collect();
        assert_eq!(truths.len(), 1);
        let t = lines.last().unwrap();
        assert_eq!(t["event"], "truth", "the last line: {t}");
        assert_eq!(t["node"], "");
        assert_eq!(t["tick"], lines[lines.len() - 2]["tick"], "{t}");
        assert_eq!(t["released"], true, "{t}");
        if inserted {
            assert_eq!(t["status"], "success", "{t}");
            assert_eq!(t["inserted"], 1, "{t}");
            assert_eq!(t["hole"], 1, "{t}");
            let (depth, lateral) = (t["depth_m"].as_f64().unwrap(), t["lateral_m"].as_f64());
            assert!(depth > 0.005 && depth < 0.015, "{t}");
            assert!(lateral.unwrap() < 0.004, "{t}");
        } else {
            assert_eq!(t["status"], "failure", "{t}");
            assert_eq!(t["inserted"], Value::Null, "{t}");
            assert!(
                t["depth_m"].is_number() && t["lateral_m"].is_number(),
                "{t}"
            );
        }
    }
}
