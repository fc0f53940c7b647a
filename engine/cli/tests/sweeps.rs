//! Sweeps end to end: the ground truth in every trial, `--shard K/M`, `--trials-out` and
//! `bt-run merge` (docs/sweeps.md).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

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

fn sorted_seeds(records: &[Value]) -> Vec<u64> {
    let mut s: Vec<u64> = records
        .iter()
        .map(|r| r["seed"].as_u64().unwrap())
        .collect();
    s.sort_unstable();
    s
}

/// The lines of a summary that a merge must reproduce: every figure, the misverdicts with
/// their seeds, the task times and the failure reasons; not the headers or the wall time.
fn figures(summary: &str) -> Vec<String> {
    let skip = ["trials ", "sweep ", "wall time ", "written ", "sim time "];
    let lines: Vec<String> = summary
        .lines()
        .filter(|l| !l.trim().is_empty() && !skip.iter().any(|s| l.starts_with(s)))
        .map(str::to_string)
        .collect();
    assert!(
        lines.iter().any(|l| l.starts_with("success    ")),
        "no figures in:\n{summary}"
    );
    lines
}

/// Runs `--trials n` whole and as `m` shards, each with `--trials-out`; returns the whole
/// run's output and records, and each shard's records.
fn whole_and_shards(
    tree: &str,
    n: u64,
    m: u64,
    name: &str,
) -> (Output, Vec<Value>, Vec<PathBuf>, Vec<Vec<Value>>) {
    let n_text = n.to_string();
    let whole_file = tmp(&format!("{name}_whole.jsonl"));
    let base = [tree, "--trials", &n_text, "--seed", "1", "-q"];
    let mut args = base.to_vec();
    args.extend(["--trials-out", text(&whole_file)]);
    let whole = bt_run(&args);
    assert!(
        matches!(whole.status.code(), Some(0 | 1)),
        "{}",
        stderr(&whole)
    );
    let mut files = Vec::new();
    let mut shards = Vec::new();
    for k in 1..=m {
        let file = tmp(&format!("{name}_{k}_of_{m}.jsonl"));
        let shard = format!("{k}/{m}");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard, "--trials-out", text(&file)]);
        let out = bt_run(&args);
        assert_eq!(out.status.code(), whole.status.code(), "{}", stderr(&out));
        assert!(
            stdout(&out).contains(&format!("shard {k}/{m} of seeds 1..{n}")),
            "{}",
            stdout(&out)
        );
        shards.push(records(&file));
        files.push(file);
    }
    let whole_records = records(&whole_file);
    (whole, whole_records, files, shards)
}

#[test]
fn shards_partition_the_seeds_and_their_merge_prints_the_figures_of_one_run() {
    let (whole, whole_records, files, shards) =
        whole_and_shards("trees/pin_insertion.yaml", 6, 3, "pin");
    // Each shard is a non-empty contiguous slice; together they are every seed once.
    let mut all = Vec::new();
    for (k, s) in shards.iter().enumerate() {
        let seeds = sorted_seeds(s);
        assert!(!seeds.is_empty(), "shard {} is empty", k + 1);
        assert!(
            seeds.windows(2).all(|w| w[1] == w[0] + 1),
            "shard {}: {seeds:?}",
            k + 1
        );
        all.extend(seeds);
    }
    assert_eq!(
        all,
        (1..=6).collect::<Vec<_>>(),
        "the shards' seeds in order"
    );
    assert_eq!(sorted_seeds(&whole_records), all);
    // A trial is the same whichever run made it: each record equals the whole run's.
    for r in shards.iter().flatten() {
        let same = whole_records.iter().find(|w| w["seed"] == r["seed"]);
        assert_eq!(same, Some(r));
        for field in ["verdict", "truth", "time_s", "reason", "cell", "sweep"] {
            assert!(r.get(field).is_some(), "no `{field}` in {r}");
        }
        assert!(r["truth"]["released"].is_boolean() && r["truth"]["depth_m"].is_number());
    }

    let paths: Vec<&str> = files.iter().map(|f| text(f)).collect();
    let mut args = vec!["merge"];
    args.extend(&paths);
    let merged = bt_run(&args);
    assert_eq!(
        merged.status.code(),
        whole.status.code(),
        "{}",
        stderr(&merged)
    );
    assert_eq!(figures(&stdout(&merged)), figures(&stdout(&whole)));
    assert!(
        stdout(&merged).contains("trials     6 (seeds 1..6) from 3 file(s)")
            && stdout(&merged).contains("sweep      trees/pin_insertion.yaml --rate 100"),
        "{}",
        stdout(&merged)
    );
    assert!(!stdout(&merged).contains("missing"), "{}", stdout(&merged));
    // Two of three shards: the same figures over fewer trials, and the gap named.
    let partial = bt_run(&["merge", paths[0], paths[2]]);
    let out = stdout(&partial);
    assert!(
        out.contains("missing    2 seed(s) between 1 and 6: 3..4"),
        "{out}"
    );
}

#[test]
fn every_misverdict_is_counted_and_the_first_listed_by_seed_through_a_merge() {
    let tree = claims_success();
    let (whole, whole_records, files, _) = whole_and_shards(text(&tree), 23, 2, "claims");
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
    for r in &whole_records {
        assert_eq!(r["verdict"], "success");
        assert_eq!(r["truth"]["inserted"], Value::Null);
        assert_eq!(r["truth"]["released"], true);
    }
    let merged = bt_run(&["merge", text(&files[1]), text(&files[0])]);
    assert_eq!(merged.status.code(), Some(1));
    assert_eq!(figures(&stdout(&merged)), figures(&out));
}

/// A trial record as `--trials-out` writes it.
fn record(seed: u64, verdict: &str, inserted: Option<u64>, reason: Option<&str>) -> String {
    serde_json::json!({
        "seed": seed,
        "verdict": verdict,
        "truth": {
            "inserted": inserted,
            "hole": 1,
            "depth_m": if inserted.is_some() { 0.013 } else { -0.02 },
            "lateral_m": 0.0001,
            "released": true
        },
        "time_s": 30.0 + seed as f64,
        "reason": reason,
        "cell": "a cell",
        "sweep": "a.yaml"
    })
    .to_string()
}

fn write(name: &str, lines: &[String]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(
        &p,
        lines.iter().map(|l| format!("{l}\n")).collect::<String>(),
    )
    .unwrap();
    p
}

#[test]
fn merge_counts_success_only_when_the_tree_and_the_truth_agree() {
    let a = write(
        "agree_a.jsonl",
        &[
            record(1, "success", Some(1), None),
            record(2, "failure", None, Some("insert failed")),
        ],
    );
    let b = write(
        "agree_b.jsonl",
        &[
            record(3, "success", None, None),
            String::new(), // a blank line is skipped
            record(5, "failure", Some(0), Some("insert: jammed at 3.1 mm")),
        ],
    );
    let out = bt_run(&["merge", text(&a), text(&b)]);
    let s = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{s}{}", stderr(&out));
    for want in [
        "trials     4 (seeds 1..5) from 2 file(s)",
        "missing    1 seed(s) between 1 and 5: 4",
        "sweep      a.yaml",
        "cell       a cell",
        "success    1/4 = 25.0% ",
        "verdict    2/4 = 50.0% ",
        "truth      2/4 = 50.0% ",
        "misverdicts 2: ",
        "  seed 3  the tree: success; the simulator: the pin is not inserted in a hole: tip 20.00 mm above hole 1's mouth",
        "  seed 5  the tree: failure (insert: jammed at 3.1 mm); the simulator: the pin is inserted in hole 0",
        "task time  median 31.00 s",
    ] {
        assert!(s.contains(want), "missing `{want}` in:\n{s}");
    }
    let all_good = write("agree_c.jsonl", &[record(1, "success", Some(1), None)]);
    let out = bt_run(&["merge", text(&all_good)]);
    assert_eq!(out.status.code(), Some(0), "{}", stdout(&out));
}

#[test]
fn malformed_files_and_repeated_seeds_are_located_errors_exit_2() {
    let good = record(1, "success", Some(1), None);
    let other = record(2, "success", Some(1), None);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "cut.jsonl",
            format!("{good}\n{}", &other[..40]).into_bytes(),
            "cut.jsonl:2:40: not a trial record: EOF while parsing",
        ),
        (
            "type.jsonl",
            format!(
                "{good}\n{}\n",
                other.replace(r#""seed":2"#, r#""seed":"2""#)
            )
            .into_bytes(),
            "type.jsonl:2:",
        ),
        (
            "verdict.jsonl",
            format!("{}\n", good.replace("\"success\"", "\"won\"")).into_bytes(),
            "verdict.jsonl:1: not a trial record: verdict `won`",
        ),
        (
            "field.jsonl",
            b"{\"verdict\":\"success\",\"time_s\":1}\n".to_vec(),
            "field.jsonl:1:",
        ),
        (
            "bytes.jsonl",
            [good.as_bytes(), b"\n\xff\xfe\n"].concat(),
            "bytes.jsonl:2:1: not UTF-8",
        ),
        ("empty.jsonl", Vec::new(), "no trials in 1 file(s)"),
    ];
    for (name, bytes, want) in cases {
        let p = tmp(name);
        std::fs::write(&p, bytes).unwrap();
        let out = bt_run(&["merge", text(&p)]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(want), "{name}: want `{want}` in:\n{err}");
        if name == "type.jsonl" {
            assert!(
                err.contains(r#"invalid type: string "2", expected u64"#),
                "{err}"
            );
        }
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(out.stdout.is_empty(), "{name}: printed a summary");
    }
    // A seed in two files: the error names it and where it came again.
    let a = write("dup_a.jsonl", &[good.clone(), other.clone()]);
    let b = write("dup_b.jsonl", &[record(3, "success", Some(1), None), other]);
    let out = bt_run(&["merge", text(&a), text(&b)]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("1 trial(s) repeat a seed")
            && err.contains("seed 2 again at ")
            && err.contains("dup_b.jsonl:2"),
        "{err}"
    );
    let out = bt_run(&["merge", text(&a), text(&a)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("is named twice"), "{}", stderr(&out));
    let out = bt_run(&["merge", text(&tmp("does_not_exist.jsonl"))]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("cannot read"), "{}", stderr(&out));
}

#[test]
fn a_bad_shard_exits_2_with_what_is_wrong_before_any_trial() {
    for (shard, want) in [
        ("0/3", "K counts from 1"),
        ("4/3", "K is 4, past M"),
        ("1/0", "M, the number of slices, must be at least 1"),
        ("2", "expected K/M"),
        ("a/3", "K `a` is not a whole number"),
        ("1/-3", "not a whole number"),
        (
            "1/7",
            "--shard 1/7 with --trials 6: more slices than trials",
        ),
    ] {
        let out = bt_run(&[
            "trees/pin_insertion.yaml",
            "--trials",
            "6",
            "--shard",
            shard,
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "--shard {shard}: {err}");
        assert!(
            err.contains(want),
            "--shard {shard}: want `{want}` in {err}"
        );
        assert!(out.stdout.is_empty(), "--shard {shard} ran trials");
    }
    for flag in [["--shard", "1/2"], ["--trials-out", "x.jsonl"]] {
        let out = bt_run(&["trees/pin_insertion.yaml", flag[0], flag[1]]);
        assert_eq!(out.status.code(), Some(2), "{flag:?}");
        assert!(stderr(&out).contains("--trials <N>"), "{}", stderr(&out));
    }
}

/// Starts a sweep of `args` writing to `file`, SIGKILLs it once the file holds `bytes` (or
/// after 20 s), and returns the file's bytes.
fn kill_when_written(args: &[&str], file: &Path, bytes: u64) -> Vec<u8> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_bt-run"))
        .current_dir(root())
        .args(args)
        .args(["-q", "--trials-out", text(file)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("bt-run starts");
    let start = std::time::Instant::now();
    while std::fs::metadata(file).map_or(0, |m| m.len()) < bytes
        && start.elapsed() < Duration::from_secs(20)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    std::fs::read(file).expect("written")
}

#[test]
fn a_killed_sweep_leaves_every_finished_trial_as_a_whole_line() {
    // Each trial's line is in the file as soon as it finishes, not when a buffer fills: two
    // trials of the real task (about a second each) are there long before 20 s.
    let slow = tmp("killed_slow.jsonl");
    let bytes = kill_when_written(&["trees/pin_insertion.yaml", "--trials", "1000"], &slow, 1);
    assert!(!bytes.is_empty(), "no line after 20 s");
    assert_eq!(bytes.last(), Some(&b'\n'), "the last line is cut");
    assert!(!records(&slow).is_empty());
    // Trials of one tick, hundreds a second: the kill lands mid-stream, between whole lines.
    let fast = tmp("killed_fast.jsonl");
    let trials = [
        "trees/pin_insertion.yaml",
        "--trials",
        "100000000",
        "--max-ticks",
        "1",
    ];
    let bytes = kill_when_written(&trials, &fast, 100_000);
    assert!(bytes.len() >= 100_000, "only {} bytes written", bytes.len());
    assert_eq!(bytes.last(), Some(&b'\n'), "the last line is cut");
    let n = records(&fast).len();
    let out = bt_run(&["merge", text(&fast)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stdout(&out).contains(&format!("trials     {n} (seeds ")),
        "{}",
        stdout(&out)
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
