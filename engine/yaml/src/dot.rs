//! Graphviz export of a built tree (`bt-run --dot`), through petgraph.

use bt_core::{NodeCategory, Tree};
use petgraph::dot::{Config, Dot};
use petgraph::graph::DiGraph;

/// The tree as a DOT digraph: controls as boxes, decorators as octagons, position-mode leaves
/// as rectangles and compliant leaves as ellipses (the paper's taxonomy notation).
pub fn tree_to_dot(tree: &Tree) -> String {
    let mut g: DiGraph<String, ()> = DiGraph::new();
    let mut idx = Vec::with_capacity(tree.len());
    for (_, info) in tree.nodes() {
        let mut label = info.kind.clone();
        if let Some(n) = &info.name {
            label = format!("{n}\\n{label}");
        }
        if !info.taxonomy.is_empty() {
            let nums: Vec<String> = info.taxonomy.iter().map(u32::to_string).collect();
            label.push_str(&format!("\\n#{}", nums.join(",")));
        }
        let shape = match (info.category, info.control_mode.as_deref()) {
            (NodeCategory::Control, _) => "box, style=bold",
            (NodeCategory::Decorator, _) => "octagon",
            (NodeCategory::SubTree, _) => "box, style=dashed",
            (NodeCategory::Condition, _) => "diamond",
            (_, Some("compliant" | "impedance")) => "ellipse",
            _ => "box, style=rounded",
        };
        idx.push(g.add_node(format!(
            "label=\"{}\", shape={shape}",
            label.replace('"', "'")
        )));
    }
    for (id, info) in tree.nodes() {
        for c in &info.children {
            g.add_edge(idx[id.index()], idx[c.index()], ());
        }
    }
    let body = format!(
        "{:?}",
        Dot::with_attr_getters(
            &g,
            &[Config::EdgeNoLabel, Config::NodeNoLabel],
            &|_, _| String::new(),
            &|_, (_, attrs)| attrs.clone(),
        )
    );
    body.replacen("digraph {", "digraph tree {\n    rankdir=TB;", 1)
}
