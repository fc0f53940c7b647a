//! Writing tree definitions back out as a tree file (`bt-run --export yaml`).
//!
//! The file is built from a [`TreeLibrary`], so whatever front end read the trees (YAML, XML),
//! the output loads back into the same definitions. Comments and tree descriptions are not in
//! the library, so they are not written.

use bt_core::{
    Literal, NodeCategory, NodeDef, PortDefault, PortDirection, PortSpec, Registry, TreeLibrary,
};
use serde_yaml_ng::{Mapping, Value as Y};

/// The library as a tree file: `main:` (when it names a tree), then every tree in order.
/// `header` becomes comment lines at the top.
pub fn library_to_yaml(lib: &TreeLibrary, registry: &Registry, header: &str) -> String {
    let mut file = Mapping::new();
    if !lib.main.is_empty() {
        file.insert("main".into(), lib.main.clone().into());
    }
    let mut trees = Mapping::new();
    for t in &lib.trees {
        let mut entry = Mapping::new();
        if let Some(ports) = &t.ports {
            let mut decls = Mapping::new();
            for p in ports {
                decls.insert(p.name.clone().into(), Y::Mapping(port_decl(p)));
            }
            entry.insert("ports".into(), Y::Mapping(decls));
        }
        entry.insert("root".into(), node(&t.root, registry));
        trees.insert(t.name.clone().into(), Y::Mapping(entry));
    }
    file.insert("trees".into(), Y::Mapping(trees));
    if !lib.enums.is_empty() {
        let mut enums = Mapping::new();
        for (name, v) in &lib.enums {
            enums.insert(name.clone().into(), (*v).into());
        }
        file.insert("enums".into(), Y::Mapping(enums));
    }
    let body = serde_yaml_ng::to_string(&Y::Mapping(file))
        .unwrap_or_else(|e| format!("# could not write the trees: {e}\n"));
    let mut out = String::new();
    for line in header.lines() {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
    out.push_str(&body);
    out
}

fn port_decl(p: &PortSpec) -> Mapping {
    let mut m = Mapping::new();
    m.insert("type".into(), p.ty.name().into());
    if p.direction != PortDirection::Input {
        m.insert("direction".into(), p.direction.as_str().into());
    }
    match &p.default {
        PortDefault::Literal(l) => {
            m.insert("default".into(), literal_to_yaml(l));
        }
        PortDefault::Key(k) => {
            m.insert("default".into(), format!("{{{k}}}").into());
        }
        PortDefault::Required | PortDefault::Optional => {}
    }
    if !p.doc.is_empty() {
        m.insert("doc".into(), p.doc.clone().into());
    }
    m
}

/// `Kind: {fields}`, or a bare `Kind` when the node has no fields.
fn node(def: &NodeDef, registry: &Registry) -> Y {
    let mut f = Mapping::new();
    if let Some(n) = &def.name {
        f.insert("name".into(), n.clone().into());
    }
    if let Some(d) = &def.description {
        f.insert("description".into(), d.clone().into());
    }
    if let Some(t) = &def.taxonomy {
        let v = match t.as_slice() {
            [one] => Y::from(u64::from(*one)),
            many => Y::Sequence(many.iter().map(|n| Y::from(u64::from(*n))).collect()),
        };
        f.insert("taxonomy".into(), v);
    }
    for (g, text) in &def.guards {
        f.insert(g.field().into(), text.clone().into());
    }
    for (name, value) in &def.ports {
        f.insert(name.clone().into(), literal_to_yaml(value));
    }
    let decorator = registry
        .get(&def.kind)
        .is_some_and(|k| k.category == NodeCategory::Decorator);
    match def.children.as_slice() {
        [] => {}
        [one] if decorator => {
            f.insert("child".into(), node(one, registry));
        }
        many => {
            let items = many.iter().map(|c| node(c, registry)).collect();
            f.insert("children".into(), Y::Sequence(items));
        }
    }
    if f.is_empty() {
        return def.kind.clone().into();
    }
    let mut m = Mapping::new();
    m.insert(def.kind.clone().into(), Y::Mapping(f));
    Y::Mapping(m)
}

/// A literal as the YAML value [`crate::literal`] reads back as the same literal.
pub fn literal_to_yaml(l: &Literal) -> Y {
    match l {
        Literal::Null => Y::Null,
        Literal::Bool(b) => Y::Bool(*b),
        Literal::Int(i) => Y::from(*i),
        Literal::Float(x) => Y::from(*x),
        Literal::Str(s) => Y::String(s.clone()),
        Literal::List(items) => Y::Sequence(items.iter().map(literal_to_yaml).collect()),
        Literal::Map(entries) => Y::Mapping(
            entries
                .iter()
                .map(|(k, v)| (Y::String(k.clone()), literal_to_yaml(v)))
                .collect(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bt_core::{NodeDef, SourceRef};

    fn without_sources(mut lib: TreeLibrary) -> TreeLibrary {
        fn node(n: &mut NodeDef) {
            n.source = SourceRef::default();
            n.children.iter_mut().for_each(node);
        }
        for t in &mut lib.trees {
            t.source = SourceRef::default();
            node(&mut t.root);
        }
        lib
    }

    #[test]
    fn a_written_library_reads_back_the_same() {
        let text = r#"
main: Main
trees:
  Main:
    ports:
      n: {type: int, default: 2, doc: "how many"}
      out: {type: bool, direction: out}
      at: {type: pose, default: {position: [0, 0, 1], rpy: [0, 0, 0]}}
    root:
      Sequence:
        name: main
        description: "quoted: {not a key}"
        children:
          - Repeat: {num_cycles: "{n}", child: {Scripted: {statuses: [success], taxonomy: [9, 11]}}}
          - SubTree: {tree: Sub, autoremap: true, x: "5"}
          - AlwaysSuccess: {skip_if: "{mode} == insert", taxonomy: []}
          - AlwaysFailure
  Sub:
    root: {Sleep: {msec: 10}}
"#;
        let registry = Registry::with_builtins();
        let lib = crate::load_str(text, "t.yaml", &registry)
            .expect("loads")
            .library;
        let written = library_to_yaml(&lib, &registry, "a header\nof two lines");
        assert!(
            written.starts_with("# a header\n# of two lines\n"),
            "{written}"
        );
        assert!(
            written.contains("child:"),
            "a decorator's one child: {written}"
        );
        let back = crate::load_str(&written, "back.yaml", &registry)
            .unwrap_or_else(|d| panic!("{}\n{written}", crate::render(&d)))
            .library;
        assert_eq!(without_sources(back), without_sources(lib), "{written}");
    }
}
