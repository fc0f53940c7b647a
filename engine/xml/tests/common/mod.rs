//! Helpers shared by the bt-xml tests.

use bt_core::{NodeDef, SourceRef, TreeLibrary};

/// A library as the comparison sees it: without source references (each loader numbers its
/// own), and with each guard as its parsed condition, since the XML writer quotes a bare word
/// (`{m} == insert` is written `{m} == 'insert'`: the same condition).
pub fn comparable(lib: &TreeLibrary) -> TreeLibrary {
    fn node(n: &mut NodeDef) {
        n.source = SourceRef::default();
        for (_, text) in &mut n.guards {
            *text = bt_core::expr::quote_legacy_bare_words(text);
        }
        for (port, value) in &mut n.ports {
            let script = matches!(
                (n.kind.as_str(), port.as_str()),
                ("Check", "expr") | ("Script" | "ScriptCondition", "code")
            );
            if script && let bt_core::Literal::Str(text) = value {
                *text = bt_core::expr::quote_legacy_bare_words(text);
            }
        }
        n.children.iter_mut().for_each(node);
    }
    let mut lib = lib.clone();
    for t in &mut lib.trees {
        t.source = SourceRef::default();
        node(&mut t.root);
    }
    lib
}

/// The tree part of a conformance case: everything before its `expect:` line.
pub fn case_tree(text: &str) -> &str {
    match text.find("\nexpect:") {
        Some(i) => &text[..i + 1],
        None => text,
    }
}
