//! Regression tests for issue 10 §2: large, deep, odd or broken tree files.

use bt_core::Registry;
use bt_yaml::{Diagnostic, load_file, load_str};
use std::fmt::Write;
use std::time::Instant;

fn errors(text: &str) -> Vec<Diagnostic> {
    match load_str(text, "t.yaml", &Registry::with_builtins()) {
        Ok(_) => panic!("expected errors"),
        Err(d) => d,
    }
}

fn temp_file(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("bt-yaml-hardening-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn flat(n: usize, kind: &str) -> String {
    let mut s = String::from("trees:\n  Main:\n    root:\n      Sequence:\n        children:\n");
    for _ in 0..n {
        writeln!(s, "          - {kind}").unwrap();
    }
    s
}

/// Each diagnostic re-parsed the file (and the build's sibling paths were quadratic): 400k
/// misspelt leaves took hours. Now all are located in one pass and the report stops at 50.
#[test]
fn many_misspelt_leaves_stop_after_fifty_errors_saying_how_many_more() {
    let n = 20_000;
    let t = Instant::now();
    let d = errors(&flat(n, "AlwaysSucess"));
    let took = t.elapsed();
    assert_eq!(d.len(), 51, "{}", bt_yaml::render(&d[..3]));
    assert!(
        d[0].message.contains("unknown node kind `AlwaysSucess`"),
        "{}",
        d[0]
    );
    assert_eq!((d[0].line, d[0].col), (6, 13), "{}", d[0]);
    assert_eq!(d[49].line, 6 + 49);
    let last = &d[50];
    assert!(
        last.message
            .starts_with(&format!("{} more errors not shown", n - 50)),
        "{last}"
    );
    assert_eq!(last.line, 6 + 50, "{last}");
    // One re-parse of this 600 KB file per error was ~50 ms each in a debug build.
    assert!(took.as_secs() < 30, "took {took:?}");
}

#[test]
fn a_flat_list_past_the_node_limit_is_refused_quickly() {
    let n = bt_core::build::MAX_NODES + 10;
    let t = Instant::now();
    let d = errors(&flat(n, "AlwaysSuccess"));
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(d[0].message.contains("more than 100000 nodes"), "{}", d[0]);
    assert!(d[0].line > 100_000, "{}", d[0]);
    assert!(t.elapsed().as_secs() < 60, "took {:?}", t.elapsed());
}

fn nested(depth: usize) -> String {
    let mut s = String::from("trees:\n  Main:\n    root:\n");
    let mut ind = 6;
    for _ in 0..depth {
        writeln!(s, "{:ind$}Sequence:\n{:w$}children:", "", "", w = ind + 2).unwrap();
        ind += 4;
        write!(s, "{:w$}- ", "", w = ind - 2).unwrap();
        s.push('\n');
    }
    writeln!(s, "{:ind$}AlwaysSuccess", "").unwrap();
    s
}

/// serde_yaml_ng stops at 128 levels of YAML ("recursion limit exceeded", unlocated): the limit
/// is documented and the message says what it is and where it was hit.
#[test]
fn nesting_works_to_the_documented_limit_and_past_it_is_a_clear_located_error() {
    let reg = Registry::with_builtins();
    let ok = bt_yaml::load::MAX_TREE_DEPTH - 2;
    let l =
        load_str(&nested(ok), "t.yaml", &reg).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    assert_eq!(l.tree.len(), ok + 1);
    let d = errors(&nested(50));
    assert_eq!(d.len(), 1);
    assert!(
        d[0].message.contains("nests deeper than 128 levels"),
        "{}",
        d[0]
    );
    assert!(d[0].line > 80, "{}", d[0]);
    assert!(d[0].help.as_deref().unwrap().contains("SubTree"));
}

#[test]
fn a_utf8_byte_order_mark_is_accepted() {
    let text = "\u{feff}trees:\n  Main:\n    root: AlwaysSuccess\n";
    load_str(text, "t.yaml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let p = temp_file("bom.yaml", text.as_bytes());
    load_file(&p, &Registry::with_builtins()).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    // Positions after the mark are unchanged.
    let d = errors("\u{feff}trees:\n  Main:\n    root: Nope\n");
    assert_eq!((d[0].line, d[0].col), (3, 11), "{}", d[0]);
}

/// Without `main:`, one name written twice is one error, not also "the file defines 2 trees".
#[test]
fn a_lone_tree_written_twice_is_one_error() {
    let d = errors("trees:\n  Main:\n    root: AlwaysSuccess\n  Main:\n    root: AlwaysFailure\n");
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(
        d[0].message.contains("tree `Main` is defined twice"),
        "{}",
        d[0]
    );
}

#[test]
fn two_trees_with_one_name_are_an_error_naming_both() {
    let d = errors(
        "main: Main\ntrees:\n  Main:\n    root: AlwaysSuccess\n  Other:\n    root: AlwaysSuccess\n  Main:\n    root: AlwaysFailure\n",
    );
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(
        d[0].message.contains("tree `Main` is defined twice"),
        "{}",
        d[0]
    );
    assert_eq!((d[0].line, d[0].col), (7, 3), "{}", d[0]);
    assert!(
        d[0].help.as_deref().unwrap().contains("t.yaml:3:3"),
        "{}",
        d[0]
    );
}

#[test]
fn a_port_declared_twice_is_an_error_naming_both() {
    let d = errors(
        "trees:\n  Main:\n    ports:\n      a: {type: int, default: 1}\n      a: {type: int, default: 2}\n    root: AlwaysSuccess\n",
    );
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(
        d[0].message.contains("port `a` is defined twice"),
        "{}",
        d[0]
    );
    assert_eq!((d[0].line, d[0].col), (5, 7));
    assert!(
        d[0].help.as_deref().unwrap().contains("t.yaml:4:7"),
        "{}",
        d[0]
    );
}

#[test]
fn a_nan_in_a_vector_literal_is_named() {
    let d = errors(
        "main: Main\ntrees:\n  Main:\n    root: {SubTree: {tree: S, v: [1, .nan, 0]}}\n  S:\n    ports: {v: {type: vec3}}\n    root: AlwaysSuccess\n",
    );
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(
        d[0].message
            .contains("the non-finite number `NaN` at index 1"),
        "{}",
        d[0]
    );
    assert_eq!((d[0].line, d[0].col), (4, 34), "{}", d[0]);
    // A declared default too.
    let d = errors(
        "trees:\n  Main:\n    ports: {p: {type: pose, default: [0, 0, 0, 0, .inf, 0]}}\n    root: AlwaysSuccess\n",
    );
    assert!(d[0].message.contains("`inf` at index 4"), "{}", d[0]);
}

#[test]
fn bad_bytes_are_located_at_their_line_and_column() {
    // Latin-1 `é` (0xE9) on line 3, column 21.
    let p = temp_file(
        "latin1.yaml",
        b"trees:\n  Main:\n    root: {Log: {caf\xE9: 1}}\n",
    );
    let d = load_file(&p, &Registry::with_builtins()).unwrap_err();
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(d[0].message.contains("not UTF-8: byte 0xE9"), "{}", d[0]);
    assert_eq!((d[0].line, d[0].col), (3, 21), "{}", d[0]);
    assert!(d[0].file.ends_with("latin1.yaml"));
    // A NUL on line 4, after a multi-byte character.
    let d = errors("trees:\n  Main:\n    root:\n      Sleep: {name: \"é\0\", msec: 1}\n");
    assert!(d[0].message.contains("U+0000 (NUL)"), "{}", d[0]);
    assert_eq!((d[0].line, d[0].col), (4, 23), "{}", d[0]);
    // In an included file too.
    let inc = temp_file("bad_inc.yaml", b"trees:\n  Sub:\n    root: \xFF\n");
    let main = temp_file(
        "inc_main.yaml",
        format!(
            "include: [{}]\ntrees:\n  Main:\n    root: AlwaysSuccess\n",
            inc.display()
        )
        .as_bytes(),
    );
    let d = load_file(&main, &Registry::with_builtins()).unwrap_err();
    assert!(d[0].message.contains("byte 0xFF"), "{}", d[0]);
    assert!(d[0].file.ends_with("bad_inc.yaml"), "{}", d[0]);
    assert_eq!((d[0].line, d[0].col), (3, 11));
}

#[test]
fn a_misspelt_port_is_located_at_its_key() {
    let d = errors("trees:\n  Main:\n    root:\n      Sleep: {msecc: 5}\n");
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(d[0].message.contains("has no port `msecc`"));
    assert_eq!((d[0].line, d[0].col), (4, 15), "{}", d[0]);
    // A subtree's misspelt remapping too.
    let d = errors(
        "main: Main\ntrees:\n  Main:\n    root: {SubTree: {tree: S, speeed: 1}}\n  S:\n    ports: {speed: {type: int}}\n    root: AlwaysSuccess\n",
    );
    let e = d
        .iter()
        .find(|d| d.message.contains("no port `speeed`"))
        .unwrap();
    assert_eq!((e.line, e.col), (4, 31), "{e}");
}

#[test]
fn deep_flow_nesting_is_refused_in_linear_time() {
    // 100,000 levels took 375 s inside the YAML scanner before its own limit tripped.
    let n = 100_000;
    let text = format!(
        "trees:\n  Main:\n    root: {}AlwaysSuccess{}\n",
        "{Inverter: {child: ".repeat(n),
        "}}".repeat(n)
    );
    let started = std::time::Instant::now();
    let d = match bt_yaml::load_str(&text, "deep.yaml", &bt_core::Registry::with_builtins()) {
        Ok(_) => panic!("a 100,000-deep tree loaded"),
        Err(d) => d,
    };
    assert!(
        started.elapsed() < std::time::Duration::from_secs(2),
        "{:?}",
        started.elapsed()
    );
    assert!(
        d[0].message.contains("nests deeper than"),
        "{}",
        d[0].message
    );
    assert_eq!(d[0].line, 3, "{}", bt_yaml::render(&d));
    // Braces inside quotes and comments do not count.
    let quoted = format!(
        "# {}\ntrees:\n  Main:\n    root: {{Check: {{expr: \"{}\"}}}}\n",
        "{".repeat(500),
        "{x".repeat(200)
    );
    if let Err(d) = bt_yaml::load_str(&quoted, "q.yaml", &bt_core::Registry::with_builtins()) {
        assert!(
            d.iter().all(|d| !d.message.contains("nests deeper")),
            "{}",
            bt_yaml::render(&d)
        );
    }
}

/// A tree the main tree never uses is still checked, as BT.CPP checks every tree of a file: a
/// misspelt port in it is a located error at load, not a surprise when it is first used.
#[test]
fn a_tree_the_main_tree_never_uses_is_checked_too() {
    let d = errors(
        "main: Main\ntrees:\n  Main:\n    root: AlwaysSuccess\n  Spare:\n    root:\n      SetBlackboard: {output_key: \"{k}\", valuee: 1}\n",
    );
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(d[0].message.contains("has no port `valuee`"), "{}", d[0]);
    assert_eq!(d[0].line, 7, "{}", d[0]);
}
