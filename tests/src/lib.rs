//! Shared helpers for workspace tests.

use bt_core::{RecordedEvent, RecordedKind};

/// One recorded event as a line: `enter P`, `tick P running`, `status P idle->running`,
/// `halt P`, `log P warn: message`.
pub fn event_line(e: &RecordedEvent) -> String {
    let p = &e.path;
    match &e.kind {
        RecordedKind::Enter => format!("enter {p}"),
        RecordedKind::Tick(s) => format!("tick {p} {}", s.as_str()),
        RecordedKind::Status { from, to } => {
            format!("status {p} {}->{}", from.as_str(), to.as_str())
        }
        RecordedKind::Halt => format!("halt {p}"),
        RecordedKind::Log { level, message } => format!("log {p} {}: {message}", level.as_str()),
    }
}

use bt_core::{Literal, NodeDef, Registry, TreeDef, TreeLibrary};

/// A library with one tree whose root is `root`.
pub fn library(root: NodeDef) -> TreeLibrary {
    TreeLibrary {
        trees: vec![TreeDef {
            name: "Main".into(),
            ports: None,
            root,
            source: Default::default(),
        }],
        main: "Main".into(),
        enums: Vec::new(),
    }
}

/// Builds a tree from a root definition with the built-in registry, panicking on errors.
pub fn build(root: NodeDef) -> bt_core::Tree {
    match bt_core::build(&Registry::with_builtins(), &library(root)) {
        Ok(out) => out.tree,
        Err(e) => panic!("build failed: {e:?}"),
    }
}

/// A `Scripted` leaf returning `statuses` (the last repeats).
pub fn scripted(name: &str, statuses: &[&str]) -> NodeDef {
    NodeDef::new("Scripted").named(name).port(
        "statuses",
        Literal::List(
            statuses
                .iter()
                .map(|s| Literal::Str(s.to_string()))
                .collect(),
        ),
    )
}

/// A Sequence of `n` AlwaysSuccess leaves.
pub fn wide_sequence(n: usize) -> NodeDef {
    NodeDef::new("Sequence")
        .children((0..n).map(|i| NodeDef::new("AlwaysSuccess").named(&format!("s{i}"))))
}

/// A ReactiveSequence of `n - 1` AlwaysSuccess leaves and one Scripted `[running]` leaf.
pub fn wide_reactive(n: usize) -> NodeDef {
    NodeDef::new("ReactiveSequence")
        .children((0..n - 1).map(|i| NodeDef::new("AlwaysSuccess").named(&format!("s{i}"))))
        .child(scripted("run", &["running"]))
}

/// The built-in kinds and the standard primitives (in-process, through the C ABI tables), bound
/// to `cell`: what `bt-run` registers.
pub fn standard_registry(cell: &bt_host::SharedCell) -> Registry {
    let mut set = bt_host::PluginSet::default();
    for (table, name) in primitives_standard::tables() {
        set.add_static(table, name)
            .expect("add a standard primitive");
    }
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, Some(cell.clone()))
        .expect("register the standard primitives");
    registry
}
