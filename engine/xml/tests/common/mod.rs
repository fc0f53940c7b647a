//! Helpers shared by the bt-xml tests.

use bt_core::{NodeDef, SourceRef, TreeLibrary};

/// A library as the comparison sees it: without source references (each loader numbers its
/// own), and with each script in BT.CPP's notation, since the XML writer writes keys bare and
/// the reader braces them back (`{m} == insert`, `m == 'insert'` and `{m} == 'insert'` are one
/// condition; so are `w < 1` and `{w} < 1` when `w` is a key).
pub fn comparable(lib: &TreeLibrary) -> TreeLibrary {
    let enums: Vec<String> = lib.enums.iter().map(|(n, _)| n.clone()).collect();
    let btcpp = |text: &mut String| {
        if let Ok(t) = bt_xml::scripts::to_btcpp(text, &|n| enums.iter().any(|e| e == n)) {
            *text = t;
        }
    };
    fn node(n: &mut NodeDef, btcpp: &dyn Fn(&mut String)) {
        n.source = SourceRef::default();
        for (_, text) in &mut n.guards {
            btcpp(text);
        }
        for (port, value) in &mut n.ports {
            let script = matches!(
                (n.kind.as_str(), port.as_str()),
                ("Check", "expr") | ("Script" | "ScriptCondition", "code") | ("Precondition", "if")
            );
            if script && let bt_core::Literal::Str(text) = value {
                btcpp(text);
            }
        }
        n.children.iter_mut().for_each(|c| node(c, btcpp));
    }
    let mut lib = lib.clone();
    for t in &mut lib.trees {
        t.source = SourceRef::default();
        node(&mut t.root, &btcpp);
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
