//! Every user mistake gives a located, helpful error.

use bt_core::Registry;
use bt_yaml::{Diagnostic, load_file, load_str};
use std::path::Path;

fn errors(text: &str) -> Vec<Diagnostic> {
    match load_str(text, "t.yaml", &Registry::with_builtins()) {
        Ok(_) => panic!("expected errors for:\n{text}"),
        Err(d) => d,
    }
}

fn one(text: &str) -> Diagnostic {
    let d = errors(text);
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    d.into_iter().next().unwrap()
}

#[test]
fn misspelt_kind_says_did_you_mean_and_where() {
    let d = one(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - AlwaysSuccess\n          - Sequnce: {children: [AlwaysSuccess]}\n",
    );
    // The second child is the misspelt control.
    assert_eq!(d.message, "unknown node kind `Sequnce`");
    assert_eq!((d.line, d.col), (7, 13));
    assert_eq!(d.help.as_deref(), Some("did you mean `Sequence`?"));
}

#[test]
fn misspelt_leaf_kind_is_found_too() {
    let d = errors(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - AlwaysSucces\n",
    );
    assert_eq!(d[0].message, "unknown node kind `AlwaysSucces`");
    assert_eq!((d[0].line, d[0].col), (6, 13));
    assert_eq!(d[0].help.as_deref(), Some("did you mean `AlwaysSuccess`?"));
}

#[test]
fn wrong_port_type_points_at_the_value() {
    let d = one("trees:\n  Main:\n    root:\n      Sleep: {msec: fast}\n");
    assert!(
        d.message
            .contains("port `msec` (int): expected an int, found a string \"fast\""),
        "{d}"
    );
    assert_eq!((d.line, d.col), (4, 21));
    assert_eq!(d.node_path.as_deref(), Some("Sleep"));
}

#[test]
fn misspelt_port_says_did_you_mean() {
    let d = one(
        "trees:\n  Main:\n    root:\n      Timeout:\n        msecs: 100\n        child: AlwaysSuccess\n",
    );
    assert!(d.message.contains("has no port `msecs`"), "{d}");
    assert_eq!(d.help.as_deref(), Some("did you mean `msec`?"));
    assert_eq!(d.line, 5);
}

#[test]
fn missing_port_names_type_and_doc() {
    let d = one("trees:\n  Main:\n    root:\n      Repeat: {child: AlwaysSuccess}\n");
    assert!(d.message.contains("needs port `num_cycles` (int)"), "{d}");
    assert_eq!(d.line, 4);
}

#[test]
fn wrong_child_count() {
    let d = one(
        "trees:\n  Main:\n    root:\n      Inverter:\n        children: [AlwaysSuccess, AlwaysFailure]\n",
    );
    assert!(
        d.message.contains("takes exactly one child, but has 2"),
        "{d}"
    );
}

#[test]
fn type_conflict_between_two_ports_names_both() {
    let d = one(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Sleep: {msec: \"{t}\"}\n          - RunOnce: {then_skip: \"{t}\", child: AlwaysSuccess}\n",
    );
    assert!(
        d.message
            .contains("as bool here, but as int by port `msec`"),
        "{d}"
    );
    assert_eq!(d.line, 7);
}

#[test]
fn duplicate_sibling_names() {
    let d = one(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - AlwaysSuccess: {name: a}\n          - AlwaysFailure: {name: a}\n",
    );
    assert!(d.message.contains("both named `a`"), "{d}");
    assert_eq!(d.line, 7);
}

#[test]
fn unknown_subtree_and_cycle() {
    let d = one(
        "main: A\ntrees:\n  A:\n    root: {SubTree: {tree: Grsap}}\n  Grasp:\n    root: {SubTree: {tree: A}}\n",
    );
    assert!(d.message.contains("no tree named `Grsap`"), "{d}");
    assert_eq!(d.help.as_deref(), Some("did you mean `Grasp`?"));
    let d = one(
        "main: A\ntrees:\n  A:\n    root: {SubTree: {tree: B}}\n  B:\n    root: {Sequence: {children: [{SubTree: {tree: A}}]}}\n",
    );
    assert!(d.message.starts_with("subtree cycle:"), "{d}");
    assert!(d.line > 0);
}

#[test]
fn structural_errors_from_serde_are_located() {
    let d = one("trees:\n  Main:\n    rot: {AlwaysSuccess: {}}\n");
    assert!(d.message.contains("unknown field `rot`"), "{d}");
    assert_eq!(d.line, 3);
    let d = one("trees: [1, 2]\n");
    assert!(d.line > 0, "{d}");
    let d = one("trees:\n  Main:\n    root:\n      Sequence: {children: [AlwaysSuccess]\n");
    assert!(d.line > 0, "{d}");
}

#[test]
fn node_with_two_kinds_explains_indentation() {
    let d = one("trees:\n  Main:\n    root:\n      Sleep:\n      msec: 5\n");
    assert!(d.message.contains("exactly one key"), "{d}");
    assert!(d.help.as_deref().unwrap_or("").contains("indent"), "{d}");
}

#[test]
fn bad_condition_is_located() {
    let d = one("trees:\n  Main:\n    root:\n      AlwaysSuccess: {skip_if: \"{x} ~ 2\"}\n");
    assert!(d.message.contains("unexpected `~`"), "{d}");
    assert!(
        d.help
            .as_deref()
            .unwrap_or("")
            .contains("comparison operators"),
        "{d}"
    );
    // The caret is at the `~` inside the string.
    assert_eq!((d.line, d.col), (4, 37), "{d}");
}

#[test]
fn include_cycle_and_missing_file() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let d = load_file(&dir.join("cycle_a.yaml"), &Registry::with_builtins()).unwrap_err();
    assert!(
        d.iter().any(|d| d.message.starts_with("include cycle:")),
        "{}",
        bt_yaml::render(&d)
    );
    let cyc = d
        .iter()
        .find(|d| d.message.starts_with("include cycle:"))
        .unwrap();
    assert!(cyc.line > 0 && cyc.file.ends_with(".yaml"), "{cyc}");
    let d = load_file(
        &dir.join("missing_include.yaml"),
        &Registry::with_builtins(),
    )
    .unwrap_err();
    assert!(
        d[0].message.contains("cannot read included file"),
        "{}",
        d[0]
    );
    assert_eq!(d[0].line, 2);
    let d = load_file(&dir.join("nope.yaml"), &Registry::with_builtins()).unwrap_err();
    assert!(d[0].message.contains("cannot read tree file"), "{}", d[0]);
}

#[test]
fn includes_resolve_relative_to_the_including_file() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let loaded = load_file(&dir.join("uses_sub.yaml"), &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    assert!(
        loaded.tree.find("main/Greet/say").is_some(),
        "{:?}",
        loaded
            .tree
            .nodes()
            .map(|(_, n)| n.path.clone())
            .collect::<Vec<_>>()
    );
}

#[test]
fn duplicate_tree_across_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let d = load_file(&dir.join("dup_tree.yaml"), &Registry::with_builtins()).unwrap_err();
    assert!(
        d[0].message.contains("tree `Greet` is defined twice"),
        "{}",
        d[0]
    );
    assert!(
        d[0].help.as_deref().unwrap_or("").contains("dup_tree.yaml"),
        "{}",
        d[0]
    );
}

#[test]
fn rendering_shows_the_line_and_a_caret() {
    let d = one("trees:\n  Main:\n    root:\n      Sleep: {msec: fast}\n");
    let text = d.to_string();
    assert!(text.contains("--> t.yaml:4:21"), "{text}");
    assert!(text.contains("4 |       Sleep: {msec: fast}"), "{text}");
    assert!(text.contains("^^^^"), "{text}");
}

#[test]
fn a_literal_given_to_a_subtree_is_type_checked_against_its_uses() {
    // No declaration: the literal's own type (a string) meets the int port inside.
    let d = one(
        "main: Main\ntrees:\n  Main:\n    root: {SubTree: {tree: Inner, wait: fast}}\n  Inner:\n    root: {Sleep: {msec: \"{wait}\"}}\n",
    );
    assert!(
        d.message
            .contains("as int here, but as string by the value `wait: fast`"),
        "{d}"
    );
    // Declared float, used as an int inside: the declaration and the use disagree.
    let d = one(
        "main: Main\ntrees:\n  Main:\n    root: {SubTree: {tree: Inner, wait: 5.0}}\n  Inner:\n    ports: {wait: {type: float}}\n    root: {Sleep: {msec: \"{wait}\"}}\n",
    );
    assert!(d.message.contains("as int here, but as float"), "{d}");
    let d = one(
        "main: Main\ntrees:\n  Main:\n    root: {SubTree: {tree: Inner}}\n  Inner:\n    ports: {wait: {type: float, default: 5.0}}\n    root: {Sleep: {msec: \"{wait}\"}}\n",
    );
    assert!(
        d.message
            .contains("as int here, but as float by the declaration"),
        "{d}"
    );
}

#[test]
fn a_subtree_dag_that_multiplies_is_refused_not_built() {
    // 30 levels of "a Sequence of two uses of the next tree": 2^30 leaves.
    let mut text = String::from("main: T0\ntrees:\n");
    for i in 0..30 {
        text.push_str(&format!(
            "  T{i}:\n    root: {{Sequence: {{children: [{{SubTree: {{tree: T{n}}}}}, {{SubTree: {{tree: T{n}}}}}]}}}}\n",
            n = i + 1
        ));
    }
    text.push_str("  T30:\n    root: AlwaysSuccess\n");
    let d = errors(&text);
    assert!(
        d.iter()
            .any(|d| d.message.contains("more than 100000 nodes")),
        "{}",
        bt_yaml::render(&d)
    );
}

fn warnings(text: &str) -> Vec<Diagnostic> {
    match load_str(text, "t.yaml", &Registry::with_builtins()) {
        Ok(loaded) => loaded.warnings,
        Err(d) => panic!("{}", bt_yaml::render(&d)),
    }
}

#[test]
fn reactive_recovery_pattern_loads_without_warning() {
    let w = warnings(
        "trees:\n  Main:\n    ports: {ok: {type: bool, default: true}}\n    root:\n      ReactiveSequence:\n        children:\n          - Fallback: {children: [{Check: {expr: \"{ok}\"}}, {Sleep: {msec: 10}}]}\n          - Sleep: {name: go, msec: 30}\n",
    );
    assert!(w.is_empty(), "{}", bt_yaml::render(&w));
}

#[test]
fn reactive_child_that_starts_every_tick_is_warned_about() {
    let w = warnings(
        "trees:\n  Main:\n    root:\n      ReactiveSequence:\n        children:\n          - Sequence: {name: eager, children: [{Sleep: {msec: 0}}]}\n          - Check: {expr: \"true\"}\n          - Sleep: {name: go, msec: 30}\n",
    );
    assert_eq!(w.len(), 1, "{}", bt_yaml::render(&w));
    assert_eq!(
        w[0].message,
        "`ReactiveSequence`: `ReactiveSequence/eager` starts an action on every tick, so \
         `ReactiveSequence/go` is halted and restarted each tick and can never finish"
    );
    assert_eq!((w[0].line, w[0].col), (4, 7));
    // A guard on the eager child makes the start conditional: no warning.
    let guarded = warnings(
        "trees:\n  Main:\n    root:\n      ReactiveSequence:\n        children:\n          - Sleep: {msec: 0, skip_if: \"{done} == true\"}\n          - Sleep: {name: go, msec: 30}\n",
    );
    assert!(guarded.is_empty(), "{}", bt_yaml::render(&guarded));
}
