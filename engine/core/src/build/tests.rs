//! Builder unit tests.

use super::*;
use crate::def::{NodeDef, TreeDef, TreeLibrary};

fn lib(root: NodeDef) -> TreeLibrary {
    TreeLibrary {
        trees: vec![TreeDef {
            name: "Main".into(),
            ports: None,
            root,
            source: SourceRef::default(),
        }],
        main: "Main".into(),
        enums: Vec::new(),
    }
}

/// Sibling paths were computed with a count over all siblings per child (quadratic: a flat
/// list of 400k leaves took minutes). 99,999 unnamed siblings share one segment.
#[test]
fn a_flat_list_of_many_leaves_builds_in_linear_time() {
    let n = MAX_NODES - 1;
    let root = NodeDef::new("Sequence").children((0..n).map(|_| NodeDef::new("AlwaysSuccess")));
    let reg = Registry::with_builtins();
    let t = std::time::Instant::now();
    let out = build(&reg, &lib(root)).expect("builds");
    assert_eq!(out.tree.len(), MAX_NODES);
    assert_eq!(
        out.tree.info[n].path,
        format!("Sequence/AlwaysSuccess#{}", n - 1)
    );
    // Quadratic, this is ~10^10 string comparisons: far beyond the bound even optimised.
    assert!(t.elapsed().as_secs() < 20, "took {:?}", t.elapsed());
}

/// A leaf with constrained ports that reads `speed` and fails with the read's error.
fn constrained_registry() -> Registry {
    use crate::leaf::{Leaf, LeafContext};
    use crate::ports::{PortConstraints, PortSpec};
    struct Reader;
    impl Leaf for Reader {
        fn tick(&mut self, ctx: &mut LeafContext<'_>) -> Status {
            match ctx.input_f64("speed") {
                Ok(_) => Status::Success,
                Err(e) => {
                    ctx.error(&e.to_string());
                    Status::Failure
                }
            }
        }
    }
    let mut reg = Registry::with_builtins();
    reg.register_leaf(
        crate::registry::LeafKindDecl {
            name: "Move".into(),
            category: NodeCategory::Action,
            ports: vec![
                PortSpec::input("speed", ValueType::FLOAT)
                    .default(Literal::Float(0.002))
                    .constraints(PortConstraints::default().positive().max(0.01)),
                PortSpec::input("arm", ValueType::STRING)
                    .default(Literal::Str("left".into()))
                    .constraints(PortConstraints::default().one_of(&["left", "right"])),
                PortSpec::input("axis", ValueType::VEC3)
                    .optional()
                    .constraints(PortConstraints::default().non_zero()),
            ],
            doc: String::new(),
            meta: Default::default(),
        },
        Arc::new(|_: &LeafConfig<'_>| Ok(Box::new(Reader) as Box<dyn crate::leaf::Leaf>)),
    )
    .unwrap();
    reg
}

#[test]
fn literals_outside_their_constraints_are_load_errors_at_the_value() {
    let reg = constrained_registry();
    let f = |x: f64| Literal::Float(x);
    let root = NodeDef::new("Sequence").children([
        NodeDef::new("Move").named("a").port("speed", f(1e308)),
        NodeDef::new("Move")
            .named("b")
            .port("arm", Literal::Str("middle".into())),
        NodeDef::new("Move")
            .named("c")
            .port("axis", Literal::List(vec![f(0.0), f(0.0), f(0.0)])),
        NodeDef::new("Move").named("d").port("speed", f(0.005)),
    ]);
    let errs = build(&reg, &lib(root)).unwrap_err();
    assert_eq!(errs.len(), 3, "{errs:?}");
    let at = |i: usize| {
        (
            errs[i].path.as_str(),
            errs[i].field.as_deref(),
            errs[i].at_key,
        )
    };
    assert_eq!(at(0), ("Sequence/a", Some("speed"), false));
    assert_eq!(
        errs[0].message,
        "port `speed` (float) must be in (0, 0.01], found 1e308"
    );
    assert_eq!(at(1), ("Sequence/b", Some("arm"), false));
    assert!(
        errs[1]
            .message
            .contains("must be one of `left`, `right`, found `middle`"),
        "{errs:?}"
    );
    assert_eq!(at(2), ("Sequence/c", Some("axis"), false));
    assert!(
        errs[2].message.contains("must be a non-zero vector"),
        "{errs:?}"
    );
}

#[test]
fn a_blackboard_value_outside_the_constraints_fails_the_read_naming_port_and_constraint() {
    let reg = constrained_registry();
    let root = NodeDef::new("Move").port("speed", Literal::Str("{v}".into()));
    let mut out = build(&reg, &lib(root)).expect("builds").tree;
    out.blackboard_mut()
        .set_root("v", Value::Float(0.5))
        .unwrap();
    let mut rec = crate::event::Recorder::default();
    assert_eq!(out.tick(Duration::ZERO, &mut rec), Status::Failure);
    let logs: Vec<String> = rec
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            crate::event::RecordedKind::Log { message, .. } => Some(message.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(
        logs,
        ["port `speed` must be in (0, 0.01], found 0.5 (read from blackboard entry `v`)"]
    );
    out.blackboard_mut()
        .set_root("v", Value::Float(0.01))
        .unwrap();
    assert_eq!(out.tick(Duration::ZERO, &mut rec), Status::Success);
}

#[test]
fn a_default_outside_the_constraints_is_refused_at_registration() {
    use crate::ports::{PortConstraints, PortSpec};
    let mut reg = Registry::with_builtins();
    let r = reg.register_leaf(
        crate::registry::LeafKindDecl {
            name: "Bad".into(),
            category: NodeCategory::Action,
            ports: vec![
                PortSpec::input("speed", ValueType::FLOAT)
                    .default(Literal::Float(-1.0))
                    .constraints(PortConstraints::default().positive()),
            ],
            doc: String::new(),
            meta: Default::default(),
        },
        Arc::new(|_: &LeafConfig<'_>| Err::<Box<dyn crate::leaf::Leaf>, _>("unused".into())),
    );
    let e = r.unwrap_err().to_string();
    assert!(e.contains("its default must be > 0, found -1"), "{e}");
}

#[test]
fn duplicate_sibling_names_are_still_found() {
    let root = NodeDef::new("Sequence").children([
        NodeDef::new("AlwaysSuccess").named("a"),
        NodeDef::new("AlwaysFailure").named("b"),
        NodeDef::new("AlwaysFailure").named("a"),
    ]);
    let errs = build(&Registry::with_builtins(), &lib(root)).unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(errs[0].message.contains("both named `a`"), "{errs:?}");
    assert_eq!(errs[0].path, "Sequence/a");
}

#[test]
fn errors_stop_after_max_errors_and_say_how_many_more() {
    let n = 400;
    let root = NodeDef::new("Sequence")
        .children((0..n).map(|i| NodeDef::new("AlwaysSucess").named(&format!("l{i}"))));
    let errs = build(&Registry::with_builtins(), &lib(root)).unwrap_err();
    assert_eq!(errs.len(), MAX_ERRORS + 1, "{errs:?}");
    assert!(
        errs[0]
            .help
            .as_deref()
            .unwrap_or("")
            .contains("AlwaysSuccess")
    );
    let last = &errs[MAX_ERRORS];
    assert!(
        last.message
            .starts_with(&format!("{} more errors not shown", n - MAX_ERRORS)),
        "{last:?}"
    );
    assert_eq!(last.path, format!("Sequence/l{MAX_ERRORS}"));
}

/// A leaf kind with these ports.
fn kind(name: &str, ports: Vec<crate::ports::PortSpec>) -> crate::registry::LeafKindDecl {
    crate::registry::LeafKindDecl {
        name: name.into(),
        category: NodeCategory::Action,
        ports,
        doc: String::new(),
        meta: Default::default(),
    }
}

/// Leaves that succeed.
fn no_leaf() -> Arc<dyn crate::leaf::LeafFactory> {
    struct Done;
    impl crate::leaf::Leaf for Done {
        fn tick(&mut self, _: &mut crate::leaf::LeafContext<'_>) -> Status {
            Status::Success
        }
    }
    Arc::new(|_: &LeafConfig<'_>| Ok(Box::new(Done) as Box<dyn crate::leaf::Leaf>))
}

#[test]
fn the_arm_is_the_port_declared_names_arm_not_a_port_called_arm() {
    use crate::ports::{PortConstraints, PortSpec};
    let mut reg = Registry::with_builtins();
    let side = PortSpec::input("side", ValueType::STRING)
        .default(Literal::Str("left".into()))
        .constraints(PortConstraints::default().names_arm());
    reg.register_leaf(kind("Slide", vec![side]), no_leaf())
        .unwrap();
    let arm = PortSpec::input("arm", ValueType::STRING).default(Literal::Str("left".into()));
    reg.register_leaf(kind("Probe", vec![arm]), no_leaf())
        .unwrap();
    let s = |x: &str| Literal::Str(x.into());
    let root = NodeDef::new("Sequence").children([
        NodeDef::new("Slide")
            .named("written")
            .port("side", s("right")),
        NodeDef::new("Slide").named("defaulted"),
        NodeDef::new("Slide")
            .named("keyed")
            .port("side", s("{which}")),
        NodeDef::new("Probe")
            .named("unflagged")
            .port("arm", s("right")),
    ]);
    let out = build(&reg, &lib(root)).expect("builds");
    let arm_of = |name: &str| {
        let (_, info) = out
            .tree
            .nodes()
            .find(|(_, i)| i.name.as_deref() == Some(name))
            .expect("node");
        info.arm.clone()
    };
    assert_eq!(arm_of("written").as_deref(), Some("right"));
    assert_eq!(arm_of("defaulted").as_deref(), Some("left"));
    assert_eq!(arm_of("keyed").as_deref(), Some("{which}"));
    assert_eq!(arm_of("unflagged"), None);
}

#[test]
fn names_arm_is_refused_on_a_second_port_an_output_or_a_non_string() {
    use crate::ports::{PortConstraints, PortSpec};
    let flagged = |p: PortSpec| p.constraints(PortConstraints::default().names_arm());
    let cases = [
        (
            vec![
                flagged(PortSpec::input("a", ValueType::STRING)),
                flagged(PortSpec::input("b", ValueType::STRING)),
            ],
            "port `b`: port `a` already names the arm",
        ),
        (
            vec![flagged(PortSpec::output("a", ValueType::STRING))],
            "an output port cannot name the arm",
        ),
        (
            vec![flagged(PortSpec::input("a", ValueType::INT))],
            "only a string port can name the arm, not int",
        ),
    ];
    for (ports, want) in cases {
        let mut reg = Registry::with_builtins();
        let e = reg
            .register_leaf(kind("Bad", ports), no_leaf())
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e}");
    }
}
