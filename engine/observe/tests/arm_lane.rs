//! Table II's arm comes from the port a kind declares `names_arm`, whatever it is called.

use bt_core::{
    KindMeta, Leaf, LeafConfig, LeafContext, LeafKindDecl, Literal, NodeCategory, NodeDef,
    PortConstraints, PortSpec, Registry, Status, TreeDef, TreeLibrary, ValueType,
};
use bt_observe::timeline::TimelineSink;
use std::sync::Arc;
use std::time::Duration;

struct Done;
impl Leaf for Done {
    fn tick(&mut self, _: &mut LeafContext<'_>) -> Status {
        Status::Success
    }
}

fn kind(name: &str, port: PortSpec) -> LeafKindDecl {
    LeafKindDecl {
        name: name.into(),
        category: NodeCategory::Action,
        ports: vec![port.default(Literal::Str("left".into()))],
        doc: String::new(),
        meta: KindMeta {
            taxonomy: vec![14],
            control_mode: Some("compliant".into()),
            provider: "test".into(),
        },
    }
}

#[test]
fn a_flagged_side_port_sets_the_lane_and_an_unflagged_arm_port_does_not() {
    let mut reg = Registry::with_builtins();
    let factory = || Arc::new(|_: &LeafConfig<'_>| Ok(Box::new(Done) as Box<dyn Leaf>));
    let side = PortSpec::input("side", ValueType::STRING)
        .constraints(PortConstraints::default().names_arm());
    reg.register_leaf(kind("Push", side), factory()).unwrap();
    let arm = PortSpec::input("arm", ValueType::STRING);
    reg.register_leaf(kind("OldPush", arm), factory()).unwrap();
    let right = || Literal::Str("right".into());
    let lib = TreeLibrary {
        trees: vec![TreeDef {
            name: "Main".into(),
            ports: None,
            root: NodeDef::new("Sequence").children([
                NodeDef::new("Push").named("flagged").port("side", right()),
                NodeDef::new("OldPush")
                    .named("unflagged")
                    .port("arm", right()),
            ]),
            source: Default::default(),
        }],
        main: "Main".into(),
        enums: Vec::new(),
    };
    let mut tree = bt_core::build(&reg, &lib).expect("builds").tree;
    let mut sink = TimelineSink::new(&tree);
    let mut status = Status::Running;
    for i in 0..5u64 {
        status = tree.tick(Duration::from_millis(10 * i), &mut sink);
        if status != Status::Running {
            break;
        }
    }
    assert_eq!(status, Status::Success);
    let lanes: Vec<(&str, &str)> = sink
        .runs
        .iter()
        .map(|r| (r.path.as_str(), r.arm.as_str()))
        .collect();
    assert_eq!(
        lanes,
        [("Sequence/flagged", "right"), ("Sequence/unflagged", "-")]
    );
    let line = bt_observe::jsonl::tree_line(&tree);
    let v: serde_json::Value = serde_json::from_str(&line).expect("json");
    let arms: Vec<&serde_json::Value> = v["nodes"].as_array().unwrap()[1..]
        .iter()
        .map(|n| &n["arm"])
        .collect();
    assert_eq!(
        arms,
        [&serde_json::json!("right"), &serde_json::Value::Null]
    );
}
