//! The behaviour-tree conformance suite: data-driven cases under `tests/conformance/`.
//!
//! # Case files
//!
//! Each `tests/conformance/**/*.yaml` file is one case, in two parts:
//!
//! 1. **The tree**: everything *before* the first line that is exactly `expect:` (at column 0).
//!    It is an ordinary tree file (`trees:` and optionally `main:`), handed verbatim to
//!    `bt_yaml::load_str`, so its line numbers in any diagnostic are the file's own.
//! 2. **The expectations**: the `expect:` section to the end of the file, which the harness
//!    strips before loading (`bt_yaml` rejects unknown top-level keys). Its fields:
//!
//! ```yaml
//! expect:
//!   doc: what the case pins, and the BT.CPP reference   # required
//!   step_ms: 10           # clock step per tick (default 10); tick k reads (k-1)*step_ms
//!   set: {key: value}     # blackboard writes before the first tick
//!   ticks:                # one entry per root tick, in order
//!     - root: running     # the root's status for this tick
//!       repeat: 3         # (optional) the same entry for 3 consecutive ticks; checks run after each
//!       at_ms: 250        # (optional) this tick reads the clock at 250 ms (later ticks continue from it)
//!       set: {key: value} # (optional) blackboard writes before this tick
//!       then_halt: true   # (optional) call `Tree::halt` after the tick (its events belong to this step)
//!       nodes:            # (optional) after the tick: counters and status by node path
//!         Sequence/a: {ticks: 1, halts: 0, status: running}
//!       halts: [Sequence/a]   # (optional) the exact ordered list of halt events in this step
//!       order:            # (optional) these events occur in this step, in this order (a subsequence)
//!         - halt Sequence/a   # event lines: `enter P`, `tick P [status]`, `halt P`,
//!         - enter Sequence/b  # `status P from->to`; `tick P` matches any status
//!       events: [...]     # (optional) the exact list of this step's events, enter events excluded
//! ```
//!
//! `tests/btcpp/NAME.xml` are BT.CPP v4 XML trees (BT.CPP's tutorials, and one per node kind
//! added for issue 11), each with its expectations in `NAME.yaml` (only the `expect:` part);
//! `btcpp_trees` loads them through `bt_xml`, and `engine/xml/tools/btcpp_check.py tests/btcpp`
//! loads them in BT.CPP.
//!
//! Counters are cumulative since load (`Tree::counters`). A failure names the case file, the tick
//! and the node path. All failures are collected and reported together.

use bt_core::{RecordedKind, Recorder, Registry, Status, Tree, Value};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;
use workspace_tests::event_line;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExpectFile {
    expect: Expect,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Expect {
    doc: String,
    #[serde(default = "default_step")]
    step_ms: u64,
    #[serde(default)]
    set: BTreeMap<String, serde_yaml_ng::Value>,
    ticks: Vec<TickExpect>,
}

fn default_step() -> u64 {
    10
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TickExpect {
    root: String,
    #[serde(default)]
    repeat: Option<u32>,
    #[serde(default)]
    at_ms: Option<u64>,
    #[serde(default)]
    set: BTreeMap<String, serde_yaml_ng::Value>,
    #[serde(default)]
    then_halt: bool,
    #[serde(default)]
    nodes: BTreeMap<String, NodeExpect>,
    #[serde(default)]
    halts: Option<Vec<String>>,
    #[serde(default)]
    order: Vec<String>,
    #[serde(default)]
    events: Option<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeExpect {
    ticks: Option<u64>,
    halts: Option<u64>,
    status: Option<String>,
}

fn case_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("dir entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            case_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "yaml") {
            out.push(p);
        }
    }
}

/// Splits a case file at the `expect:` line into (tree text, expectation text).
fn split(text: &str) -> Option<(&str, &str)> {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        if line.trim_end() == "expect:" {
            return Some((&text[..offset], &text[offset..]));
        }
        offset += line.len();
    }
    None
}

fn parse_status(s: &str) -> Result<Status, String> {
    Status::parse(s).ok_or_else(|| format!("`{s}` is not a status"))
}

fn set_blackboard(
    tree: &mut Tree,
    set: &BTreeMap<String, serde_yaml_ng::Value>,
) -> Result<(), String> {
    for (k, v) in set {
        let lit = bt_yaml::literal(v)?;
        let bb = tree.blackboard_mut();
        match bb.root_slot(k) {
            Some(slot) => {
                let v =
                    Value::from_literal(&lit, bb.entry_type(slot)).map_err(|e| e.to_string())?;
                bb.write(slot, v).map_err(|e| e.to_string())?;
            }
            None => {
                let v = Value::from_literal(&lit, bt_core::ValueType::Any)
                    .map_err(|e| e.to_string())?;
                bb.set_root(k, v).map_err(|e| e.to_string())?;
            }
        }
    }
    Ok(())
}

/// Runs one case; returns every mismatch, each naming the tick and path.
fn run_case(path: &Path) -> Result<usize, Vec<String>> {
    let text = std::fs::read_to_string(path).map_err(|e| vec![e.to_string()])?;
    let (tree_text, expect_text) =
        split(&text).ok_or_else(|| vec!["no `expect:` line at column 0".to_string()])?;
    let expect: ExpectFile = serde_yaml_ng::from_str(expect_text)
        .map_err(|e| vec![format!("bad expect section: {e}")])?;
    let expect = expect.expect;
    if expect.doc.trim().is_empty() {
        return Err(vec!["`doc` is empty".into()]);
    }
    let name = path.display().to_string();
    let loaded = bt_yaml::load_str(tree_text, &name, &Registry::with_builtins())
        .map_err(|d| vec![format!("the tree does not load:\n{}", bt_yaml::render(&d))])?;
    run_expect(loaded.tree, &expect)
}

/// A BT.CPP tree of `tests/btcpp/`: `NAME.xml`, loaded by the XML front end as `bt-run` loads
/// it, and its expectations, `NAME.yaml` (an `expect:` section as a case's).
fn run_btcpp_tree(xml: &Path) -> Result<usize, Vec<String>> {
    let expect_path = xml.with_extension("yaml");
    let text = std::fs::read_to_string(&expect_path)
        .map_err(|e| vec![format!("{}: {e}", expect_path.display())])?;
    let expect: ExpectFile =
        serde_yaml_ng::from_str(&text).map_err(|e| vec![format!("bad expect file: {e}")])?;
    let expect = expect.expect;
    if expect.doc.trim().is_empty() {
        return Err(vec!["`doc` is empty".into()]);
    }
    let loaded = bt_xml::load_file(xml, &Registry::with_builtins())
        .map_err(|d| vec![format!("the tree does not load:\n{}", bt_yaml::render(&d))])?;
    run_expect(loaded.tree, &expect)
}

/// Ticks the tree as the expectations say and checks each step.
fn run_expect(mut tree: Tree, expect: &Expect) -> Result<usize, Vec<String>> {
    set_blackboard(&mut tree, &expect.set).map_err(|e| vec![format!("set: {e}")])?;

    let mut errors = Vec::new();
    let mut now = Duration::ZERO;
    let mut tick = 0u64;
    for step in &expect.ticks {
        for _ in 0..step.repeat.unwrap_or(1) {
            tick += 1;
            let at = |m: &str| format!("tick {tick}: {m}");
            if let Some(ms) = step.at_ms {
                now = Duration::from_millis(ms);
            }
            if let Err(e) = set_blackboard(&mut tree, &step.set) {
                errors.push(at(&format!("set: {e}")));
                return Err(errors);
            }
            let mut rec = Recorder {
                with_enter: true,
                ..Recorder::default()
            };
            let st = tree.tick(now, &mut rec);
            if step.then_halt {
                tree.halt(now, &mut rec);
            }
            now += Duration::from_millis(expect.step_ms);
            match parse_status(&step.root) {
                Ok(want) if want != st => errors.push(at(&format!(
                    "root returned {}, expected {}",
                    st.as_str(),
                    want.as_str()
                ))),
                Ok(_) => {}
                Err(e) => errors.push(at(&e)),
            }
            for (p, want) in &step.nodes {
                let Some(id) = tree.find(p) else {
                    let known: Vec<&str> = tree.nodes().map(|(_, n)| n.path.as_str()).collect();
                    errors.push(at(&format!(
                        "no node at path `{p}`; the paths are: {}",
                        known.join(", ")
                    )));
                    continue;
                };
                let c = tree.counters(id);
                if let Some(t) = want.ticks
                    && t != c.ticks
                {
                    errors.push(at(&format!("`{p}`: {} ticks, expected {t}", c.ticks)));
                }
                if let Some(h) = want.halts
                    && h != c.halts
                {
                    errors.push(at(&format!("`{p}`: {} halts, expected {h}", c.halts)));
                }
                if let Some(s) = &want.status {
                    match parse_status(s) {
                        Ok(s) if s != tree.status(id) => errors.push(at(&format!(
                            "`{p}`: status {}, expected {}",
                            tree.status(id).as_str(),
                            s.as_str()
                        ))),
                        Ok(_) => {}
                        Err(e) => errors.push(at(&format!("`{p}`: {e}"))),
                    }
                }
            }
            let lines: Vec<String> = rec.events.iter().map(event_line).collect();
            if let Some(want) = &step.halts {
                let got: Vec<&str> = rec
                    .events
                    .iter()
                    .filter(|e| e.kind == RecordedKind::Halt)
                    .map(|e| e.path.as_str())
                    .collect();
                if got != *want {
                    errors.push(at(&format!("halts were {got:?}, expected {want:?}")));
                }
            }
            if !step.order.is_empty() {
                let mut it = lines.iter();
                for want in &step.order {
                    let found = it.any(|l| l == want || l.starts_with(&format!("{want} ")));
                    if !found {
                        errors.push(at(&format!(
                            "event `{want}` missing or out of order (expected order {:?}); events:\n    {}",
                            step.order,
                            lines.join("\n    ")
                        )));
                        break;
                    }
                }
            }
            if let Some(want) = &step.events {
                let got: Vec<&String> = lines.iter().filter(|l| !l.starts_with("enter ")).collect();
                if got
                    .iter()
                    .map(|s| s.as_str())
                    .ne(want.iter().map(|s| s.as_str()))
                {
                    errors.push(at(&format!(
                        "events differ; got:\n    {}",
                        got.iter()
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join("\n    ")
                    )));
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(tick as usize)
    } else {
        Err(errors)
    }
}

#[test]
fn conformance_cases() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("conformance");
    let mut files = Vec::new();
    case_files(&root, &mut files);
    let filter = std::env::var("CONFORMANCE_FILTER").ok();
    let mut failures = Vec::new();
    let mut ran = 0;
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap_or(f).display().to_string();
        if filter.as_ref().is_some_and(|w| !rel.contains(w.as_str())) {
            continue;
        }
        ran += 1;
        if let Err(errs) = run_case(f) {
            failures.push(format!("{rel}:\n  {}", errs.join("\n  ")));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {ran} conformance cases failed:\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
    if filter.is_none() {
        assert!(
            ran >= 60,
            "only {ran} conformance cases were found under {}",
            root.display()
        );
    }
}

#[test]
fn btcpp_trees() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("btcpp");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    files.sort();
    let mut failures = Vec::new();
    for f in &files {
        if let Err(errs) = run_btcpp_tree(f) {
            let rel = f.strip_prefix(&root).unwrap_or(f).display();
            failures.push(format!("{rel}:\n  {}", errs.join("\n  ")));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} BT.CPP trees failed:\n\n{}",
        failures.len(),
        files.len(),
        failures.join("\n\n")
    );
    assert!(
        files.len() >= 10,
        "only {} trees under {}",
        files.len(),
        root.display()
    );
}
