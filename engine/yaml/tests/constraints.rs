//! Port constraints: a literal outside them is a load error located at the value, and the
//! schema says them to editors.

use bt_core::{
    Leaf, LeafConfig, LeafContext, LeafKindDecl, Literal, NodeCategory, PortConstraints, PortSpec,
    Registry, Status, ValueType,
};
use bt_yaml::{load_str, schema::tree_schema};
use std::sync::Arc;

struct Nop;
impl Leaf for Nop {
    fn tick(&mut self, _: &mut LeafContext<'_>) -> Status {
        Status::Success
    }
}

fn registry() -> Registry {
    let mut reg = Registry::with_builtins();
    reg.register_leaf(
        LeafKindDecl {
            name: "Press".into(),
            category: NodeCategory::Action,
            ports: vec![
                PortSpec::input("arm", ValueType::STRING)
                    .default(Literal::Str("left".into()))
                    .constraints(PortConstraints::default().one_of(&["left", "right"])),
                PortSpec::input("force", ValueType::FLOAT)
                    .default(Literal::Float(5.0))
                    .constraints(PortConstraints::default().positive().max(200.0)),
                PortSpec::input("tolerance", ValueType::FLOAT)
                    .default(Literal::Float(0.001))
                    .constraints(PortConstraints::default().positive()),
                PortSpec::input("axis", ValueType::VEC3)
                    .default(Literal::List(vec![
                        Literal::Float(0.0),
                        Literal::Float(0.0),
                        Literal::Float(-1.0),
                    ]))
                    .constraints(PortConstraints::default().non_zero()),
                PortSpec::input("steps", ValueType::List(bt_core::ScalarType::Int))
                    .optional()
                    .constraints(PortConstraints::default().min(0.0)),
            ],
            doc: "test".into(),
            meta: Default::default(),
        },
        Arc::new(|_: &LeafConfig<'_>| Ok(Box::new(Nop) as Box<dyn Leaf>)),
    )
    .unwrap();
    reg
}

fn one(port_line: &str) -> bt_yaml::Diagnostic {
    let text = format!("trees:\n  Main:\n    root:\n      Press:\n        {port_line}\n");
    let d = match load_str(&text, "t.yaml", &registry()) {
        Ok(_) => panic!("expected an error for `{port_line}`"),
        Err(d) => d,
    };
    assert_eq!(d.len(), 1, "{}", bt_yaml::render(&d));
    d.into_iter().next().unwrap()
}

#[test]
fn out_of_range_literals_are_located_at_the_value() {
    let d = one("force: 1e308");
    assert_eq!(
        d.message,
        "port `force` (float) must be in (0, 200], found 1e308"
    );
    assert_eq!((d.line, d.col), (5, 16));
    assert_eq!(d.node_path.as_deref(), Some("Press"));
    let d = one("tolerance: -0.001");
    assert_eq!(
        d.message,
        "port `tolerance` (float) must be > 0, found -0.001"
    );
    assert_eq!((d.line, d.col), (5, 20));
    let d = one("steps: [1, -2]");
    assert!(
        d.message.contains("element 1 must be >= 0, found -2"),
        "{d}"
    );
}

#[test]
fn a_string_not_one_of_the_allowed_is_located_and_suggests() {
    let d = one("arm: rigth");
    assert!(
        d.message
            .contains("must be one of `left`, `right`, found `rigth` (did you mean `right`?)"),
        "{d}"
    );
    assert_eq!((d.line, d.col), (5, 14));
    assert!(
        d.help
            .as_deref()
            .unwrap_or("")
            .contains("one of left, right"),
        "{d}"
    );
}

#[test]
fn a_zero_vector_is_located() {
    let d = one("axis: [0, 0, 0]");
    assert!(
        d.message
            .contains("must be a non-zero vector, found [0, 0, 0]"),
        "{d}"
    );
    assert_eq!((d.line, d.col), (5, 15));
}

#[test]
fn values_inside_the_constraints_and_keys_load() {
    let text = "trees:\n  Main:\n    root:\n      Press: {arm: right, force: 200, tolerance: 1e-9, axis: [0, 1e-3, 0], steps: [0, 3], }\n";
    load_str(text, "t.yaml", &registry()).expect("loads");
    let text = "trees:\n  Main:\n    root:\n      Press: {force: \"{f}\", arm: \"{a}\"}\n";
    load_str(text, "t.yaml", &registry()).expect("keys are checked at run time");
}

#[test]
fn the_schema_carries_the_constraints() {
    let s = tree_schema(&registry());
    let alts = s["definitions"]["node"]["anyOf"].as_array().unwrap();
    let press = alts
        .iter()
        .find(|a| a["properties"].get("Press").is_some())
        .expect("Press is in the schema");
    let props = &press["properties"]["Press"]["anyOf"][1]["properties"];
    let typed = |p: &str| props[p]["anyOf"][0].clone();
    assert_eq!(typed("arm")["enum"], serde_json::json!(["left", "right"]));
    assert_eq!(typed("force")["exclusiveMinimum"], 0.0);
    assert_eq!(typed("force")["maximum"], 200.0);
    assert_eq!(
        typed("axis")["not"],
        serde_json::json!({"items": {"const": 0}})
    );
    assert_eq!(typed("steps")["items"]["minimum"], 0.0);
    assert!(
        props["force"]["description"]
            .as_str()
            .unwrap()
            .contains("in (0, 200]")
    );
    // A tree's port declarations name a known type.
    let ty = &s["definitions"]["PortDecl"]["properties"]["type"];
    assert!(
        ty["enum"].as_array().unwrap().contains(&"float".into()),
        "{ty}"
    );
    assert!(!ty["enum"].as_array().unwrap().contains(&"poze".into()));
}

/// The built-ins declare their ranges as data too: a negative duration or count is a located
/// load error, and the schema carries the bound.
#[test]
fn builtin_durations_and_counts_have_declared_ranges() {
    let cases = [
        ("Sleep: {msec: -5}", "must be >= 0, found -5"),
        (
            "Timeout: {msec: -1, children: [{AlwaysSuccess: {}}]}",
            "must be >= 0, found -1",
        ),
        (
            "Delay: {delay_msec: -3, children: [{AlwaysSuccess: {}}]}",
            "must be >= 0, found -3",
        ),
        (
            "Repeat: {num_cycles: -2, children: [{AlwaysSuccess: {}}]}",
            "must be >= -1, found -2",
        ),
        (
            "RetryUntilSuccessful: {num_attempts: -7, children: [{AlwaysSuccess: {}}]}",
            "must be >= -1, found -7",
        ),
    ];
    for (node, want) in cases {
        let text = format!("trees:\n  Main:\n    root:\n      {node}\n");
        let d = match load_str(&text, "t.yaml", &Registry::with_builtins()) {
            Ok(_) => panic!("expected an error for `{node}`"),
            Err(d) => d,
        };
        let text = bt_yaml::render(&d);
        assert!(text.contains(want), "{node}: {text}");
        assert!(
            text.contains("t.yaml:4:"),
            "located on the node's line: {text}"
        );
    }
    let schema = serde_json::to_string(&tree_schema(&Registry::with_builtins())).unwrap();
    assert!(
        schema.contains("\"minimum\":-1"),
        "Repeat's bound in the schema"
    );
}
