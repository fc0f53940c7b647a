//! Scripts in tree files: they run, their mistakes are located inside the string, and a pose
//! a Script computes reaches a leaf's pose port.

use bt_core::{
    Leaf, LeafConfig, LeafContext, LeafKindDecl, NodeCategory, PortSpec, Recorder, Registry,
    Status, Value, ValueType,
};
use bt_yaml::{Diagnostic, load_str};
use std::sync::{Arc, Mutex};
use std::time::Duration;

fn errors(text: &str) -> Vec<Diagnostic> {
    match load_str(text, "t.yaml", &Registry::with_builtins()) {
        Ok(_) => panic!("expected errors for:\n{text}"),
        Err(d) => d,
    }
}

fn root_value(tree: &bt_core::Tree, key: &str) -> Option<Value> {
    let bb = tree.blackboard();
    bb.root_slot(key).and_then(|s| bb.get(s).cloned())
}

#[test]
fn a_script_computes_a_search_window_and_a_pose_that_a_pose_port_reads() {
    // A leaf with a pose port that records what it read.
    let seen: Arc<Mutex<Option<Value>>> = Arc::default();
    struct Reach(Arc<Mutex<Option<Value>>>);
    impl Leaf for Reach {
        fn tick(&mut self, ctx: &mut LeafContext<'_>) -> Status {
            match ctx.input("target") {
                Ok(v) => {
                    *self.0.lock().unwrap() = Some(v.clone());
                    Status::Success
                }
                Err(_) => Status::Failure,
            }
        }
    }
    let mut reg = Registry::with_builtins();
    let s = seen.clone();
    reg.register_leaf(
        LeafKindDecl {
            name: "Reach".into(),
            category: NodeCategory::Action,
            ports: vec![PortSpec::input("target", ValueType::POSE)],
            doc: String::new(),
            meta: Default::default(),
        },
        Arc::new(move |_: &LeafConfig<'_>| Ok(Box::new(Reach(s.clone())) as Box<dyn Leaf>)),
    )
    .unwrap();
    let text = r#"
trees:
  Main:
    ports:
      perception_error: {type: float, default: 0.002}
    root:
      Sequence:
        children:
          - Script: {code: "window := 2 * {perception_error} + 0.003; start := pose(-({perception_error} + 0.0015), 0, 0, 0, 0, 0)"}
          - ScriptCondition: {name: wide, code: "window > 0.005 && start.x < 0"}
          - Reach: {target: "{start}"}
"#;
    let mut loaded =
        load_str(text, "t.yaml", &reg).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut rec = Recorder::default();
    assert_eq!(loaded.tree.tick(Duration::ZERO, &mut rec), Status::Success);
    assert_eq!(
        root_value(&loaded.tree, "window"),
        Some(Value::Float(2.0 * 0.002 + 0.003))
    );
    let Some(Value::Pose(p)) = seen.lock().unwrap().clone() else {
        panic!("the pose port read {:?}", seen.lock().unwrap());
    };
    assert!((p.translation.vector.x + 0.0035).abs() < 1e-12);
}

#[test]
fn a_type_error_in_a_script_is_located_at_the_operator_inside_the_string() {
    let d = errors(
        "trees:\n  Main:\n    ports:\n      flag: {type: bool, default: false}\n    root:\n      Script: {code: \"x := {flag} + 1\"}\n",
    );
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert!(d[0].message.contains("`+` takes numbers"), "{}", d[0]);
    // `      Script: {code: "x := ` is 27 characters: `{flag}` starts at column 28.
    assert_eq!((d[0].line, d[0].col), (6, 28), "{}", bt_yaml::render(&d));
    assert_eq!(d[0].len, "{flag} + 1".len());
}

#[test]
fn assigning_a_float_to_an_int_entry_follows_the_type_rules() {
    let d = errors(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Repeat: {num_cycles: \"{n}\", child: AlwaysSuccess}\n          - Script: {code: \"n = 2.5\"}\n",
    );
    assert!(
        d[0].message
            .contains("`{n}` holds int, but `=` assigns float"),
        "{}",
        d[0]
    );
}

#[test]
fn eq_to_a_key_nothing_uses_is_an_error_and_colon_eq_creates_it() {
    let d = errors("trees:\n  Main:\n    root:\n      Script: {code: \"count = 1\"}\n");
    assert!(
        d[0].message.contains("nothing in the tree uses `count`"),
        "{}",
        d[0]
    );
    assert!(
        d[0].help.as_deref().unwrap_or("").contains(":="),
        "{}",
        d[0]
    );
    load_str(
        "trees:\n  Main:\n    root:\n      Script: {code: \"count := 1; count += 1\"}\n",
        "t.yaml",
        &Registry::with_builtins(),
    )
    .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
}

#[test]
fn a_bare_name_is_a_key_the_tree_uses_else_an_error_that_suggests_braces() {
    let ok = "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Script: {code: \"x := 0\"}\n          - AlwaysSuccess: {skip_if: \"x == 0\"}\n          - AlwaysFailure: {skip_if: \"x == 0\"}\n";
    let mut loaded = load_str(ok, "t.yaml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    assert_eq!(
        loaded.tree.tick(Duration::ZERO, &mut Recorder::default()),
        Status::Success
    );
    let d = errors("trees:\n  Main:\n    root:\n      AlwaysSuccess: {skip_if: \"x == 0\"}\n");
    assert!(
        d[0].message.contains("`x` is not a blackboard key"),
        "{}",
        d[0]
    );
    assert!(
        d[0].help.as_deref().unwrap_or("").contains("`{x} == 0`"),
        "{}",
        d[0]
    );
}

#[test]
fn enums_declared_in_the_file_stand_for_ints() {
    let text = "enums: {LEFT: 0, RIGHT: 1}\ntrees:\n  Main:\n    ports:\n      side: {type: int, default: 1}\n    root:\n      ScriptCondition: {code: \"side == RIGHT && LEFT == 0\"}\n";
    let mut loaded = load_str(text, "t.yaml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    assert_eq!(
        loaded.tree.tick(Duration::ZERO, &mut Recorder::default()),
        Status::Success
    );
    let d = errors("enums: {true: 1}\ntrees:\n  Main:\n    root: AlwaysSuccess\n");
    assert!(d[0].message.contains("cannot be an enum name"), "{}", d[0]);
    // Registered in code, as BT.CPP's registerScriptingEnum.
    let mut reg = Registry::with_builtins();
    reg.register_enum("GRIP", 7).unwrap();
    assert!(reg.register_enum("GRIP", 8).is_err());
    let text = "trees:\n  Main:\n    root:\n      ScriptCondition: {code: \"GRIP == 7\"}\n";
    let mut loaded =
        load_str(text, "t.yaml", &reg).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    assert_eq!(
        loaded.tree.tick(Duration::ZERO, &mut Recorder::default()),
        Status::Success
    );
}

#[test]
fn a_runtime_error_fails_the_script_node_with_a_message() {
    let text = "trees:\n  Main:\n    ports:\n      d: {type: int, default: 0}\n    root:\n      Script: {code: \"q := 10 / {d}\"}\n";
    let mut loaded = load_str(text, "t.yaml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut rec = Recorder::default();
    assert_eq!(loaded.tree.tick(Duration::ZERO, &mut rec), Status::Failure);
    let logs: Vec<String> = rec
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            bt_core::RecordedKind::Log { message, .. } => Some(message.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(logs, ["division by zero in `10 / {d}`"]);
}

#[test]
fn post_condition_hooks_assign_and_their_mistakes_are_located_in_the_string() {
    let text = "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Script: {code: \"n := 0\"}\n          - AlwaysSuccess: {on_success: \"n += 1\", post: \"n *= 10\", on_failure: \"n = 99\"}\n";
    let mut tree = load_str(text, "t.yaml", &Registry::with_builtins())
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)))
        .tree;
    assert_eq!(
        tree.tick(Duration::ZERO, &mut Recorder::default()),
        Status::Success
    );
    assert_eq!(root_value(&tree, "n"), Some(Value::Int(10)));

    // A syntax error: at the operator's missing operand, inside the string.
    let d = errors(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Script: {code: \"n := 0\"}\n          - AlwaysSuccess: {on_success: \"n += \"}\n",
    );
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert_eq!(d[0].line, 7, "{}", bt_yaml::render(&d));
    assert!(d[0].col > 40, "{}", bt_yaml::render(&d));
    // A post-condition is a script, so a type error is one too: n is an int.
    let d = errors(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Script: {code: \"n := 0\"}\n          - AlwaysSuccess: {post: \"n = 'text'\"}\n",
    );
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    assert_eq!(d[0].line, 7, "{}", bt_yaml::render(&d));
    // A guard stays a condition: it cannot assign.
    let d = errors(
        "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - Script: {code: \"n := 0\"}\n          - AlwaysSuccess: {skip_if: \"n := 1\"}\n",
    );
    assert_eq!(d[0].line, 7, "{}", bt_yaml::render(&d));
}
