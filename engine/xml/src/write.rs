//! Writing a tree library as BehaviorTree.CPP v4 XML (`bt-run --export xml`): one
//! `<BehaviorTree>` per tree, and a `<TreeNodesModel>` describing every kind BT.CPP does not
//! have built in (our primitives, `Check`, `Scripted`, `Switch`) and every tree's declared
//! ports, so that BT.CPP can load it with those kinds registered and Groot2 can draw it.
//!
//! A small writer rather than an XML crate: the output is elements and attributes only, and
//! escaping is the one thing to get right (`escape`).

use crate::btcpp;
use crate::typing::{self, Interfaces};
use bt_core::{NodeCategory, NodeDef, PortDefault, PortSpec, Registry, TreeLibrary};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// The library as an XML document, or why it cannot be one (a name XML cannot hold).
pub fn library_to_xml(
    lib: &TreeLibrary,
    registry: &Registry,
    comment: &str,
) -> Result<String, String> {
    let interfaces = typing::interfaces(lib);
    let mut w = Writer {
        out: String::new(),
        registry,
        interfaces: &interfaces,
        used: BTreeMap::new(),
        enums: lib
            .enums
            .iter()
            .map(|(n, _)| n.clone())
            .chain(registry.enums().keys().cloned())
            .collect(),
    };
    w.out
        .push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    if !comment.is_empty() {
        // `--` may not appear inside a comment.
        let _ = writeln!(w.out, "<!-- {} -->", comment.replace("--", "- -"));
    }
    w.out.push_str("<root BTCPP_format=\"4\"");
    if !lib.main.is_empty() {
        let _ = write!(
            w.out,
            " main_tree_to_execute=\"{}\"",
            escape(&lib.main, true)?
        );
    }
    w.out.push_str(">\n");
    if !lib.enums.is_empty() {
        // BT.CPP has no XML form for enums: they are registered in C++.
        let list: Vec<String> = lib
            .enums
            .iter()
            .map(|(n, v)| format!("{n} = {v}"))
            .collect();
        let _ = writeln!(
            w.out,
            "  <!-- {} {} -->",
            crate::read::ENUM_COMMENT,
            list.join(", ")
        );
    }
    for t in &lib.trees {
        let _ = writeln!(w.out, "  <BehaviorTree ID=\"{}\">", escape(&t.name, true)?);
        w.node(&t.root, 2)?;
        w.out.push_str("  </BehaviorTree>\n");
    }
    w.out.push_str("  <TreeNodesModel>\n");
    for t in &lib.trees {
        if let Some(ports) = &t.ports {
            w.model("SubTree", &t.name, ports)?;
        }
    }
    let used: Vec<String> = w.used.keys().cloned().collect();
    for kind in used {
        let Some(k) = registry.get(&kind) else {
            continue;
        };
        let element = match k.category {
            NodeCategory::Action => "Action",
            NodeCategory::Condition => "Condition",
            NodeCategory::Control => "Control",
            NodeCategory::Decorator => "Decorator",
            NodeCategory::SubTree => continue,
        };
        w.model(element, &k.name, &k.ports)?;
    }
    w.out.push_str("  </TreeNodesModel>\n</root>\n");
    Ok(w.out)
}

struct Writer<'a> {
    out: String,
    registry: &'a Registry,
    interfaces: &'a Interfaces,
    /// The kinds used that BT.CPP does not have built in: their models are written.
    used: BTreeMap<String, ()>,
    /// The script enums' names: a bare name in a script means one of them first.
    enums: BTreeSet<String>,
}

impl Writer<'_> {
    fn node(&mut self, def: &NodeDef, depth: usize) -> Result<(), String> {
        let pad = "  ".repeat(depth);
        let subtree = def.kind == "SubTree";
        if !is_xml_name(&def.kind) {
            return Err(format!(
                "node kind `{}` cannot be an XML element name",
                def.kind
            ));
        }
        // Our Switch with 2 to 6 cases is BT.CPP's SwitchN with `case_1`..`case_N`.
        let switch_cases = match def.ports.iter().find(|(k, _)| k == "cases") {
            Some((_, bt_core::Literal::List(items)))
                if def.kind == "Switch" && (2..=6).contains(&items.len()) =>
            {
                Some(items)
            }
            _ => None,
        };
        let element = match switch_cases {
            Some(items) => format!("Switch{}", items.len()),
            None => def.kind.clone(),
        };
        if !btcpp::BUILTIN_IDS.contains(&element.as_str()) {
            self.used.insert(def.kind.clone(), ());
        }
        let _ = write!(self.out, "{pad}<{element}");
        if let Some(n) = &def.name {
            let _ = write!(self.out, " name=\"{}\"", escape(n, true)?);
        }
        // The SubTree's own fields stay where they were written among its ports, so that the
        // ports read back in the same order.
        let types = typing::port_types(def, self.registry, self.interfaces);
        for ((name, value), ty) in def.ports.iter().zip(types) {
            if switch_cases.is_some() && name == "cases" {
                continue;
            }
            let attribute = match name.as_str() {
                "tree" if subtree => "ID",
                "autoremap" if subtree => "_autoremap",
                other => {
                    if !is_xml_name(other) || other.starts_with('_') || other == "ID" {
                        return Err(format!(
                            "port `{other}` of `{}` cannot be an XML attribute (BT.CPP reserves `ID` and names starting with `_`)",
                            def.kind
                        ));
                    }
                    other
                }
            };
            let text = match (def.kind.as_str(), name.as_str(), value) {
                // BT.CPP reads SetBlackboard's `output_key` (and the like) as the entry's bare name.
                (kind, port, bt_core::Literal::Str(s))
                    if btcpp::is_bare_key_port(kind, port)
                        && bt_core::ports::parse_key_ref(s).is_some_and(|k| k != "=") =>
                {
                    bt_core::ports::parse_key_ref(s)
                        .unwrap_or_default()
                        .to_string()
                }
                (kind, port, bt_core::Literal::Str(s))
                    if crate::read::is_script_port(kind, port) =>
                {
                    self.script(s)?
                }
                (kind, port, bt_core::Literal::Str(s)) if btcpp::is_status_port(kind, port) => {
                    s.to_ascii_uppercase()
                }
                _ => typing::text_from_literal(value, ty),
            };
            let _ = write!(self.out, " {attribute}=\"{}\"", escape(&text, true)?);
        }
        for (k, case) in switch_cases.into_iter().flatten().enumerate() {
            // BT.CPP compares a case as text: a string goes as it is, unquoted.
            let text = match case {
                bt_core::Literal::Str(s) => s.clone(),
                other => typing::text_from_literal(other, None),
            };
            let _ = write!(self.out, " case_{}=\"{}\"", k + 1, escape(&text, true)?);
        }
        for (g, text) in &def.guards {
            let _ = write!(
                self.out,
                " {}=\"{}\"",
                btcpp::guard_attribute(*g),
                escape(&self.script(text)?, true)?
            );
        }
        if let Some(d) = &def.description {
            let _ = write!(self.out, " _description=\"{}\"", escape(d, true)?);
        }
        if let Some(t) = &def.taxonomy {
            let nums: Vec<String> = t.iter().map(u32::to_string).collect();
            let _ = write!(self.out, " _taxonomy=\"{}\"", nums.join(","));
        }
        if def.children.is_empty() {
            self.out.push_str("/>\n");
            return Ok(());
        }
        self.out.push_str(">\n");
        for c in &def.children {
            self.node(c, depth + 1)?;
        }
        let _ = writeln!(self.out, "{pad}</{element}>");
        Ok(())
    }

    /// A script as BT.CPP reads it: keys bare (`crate::scripts`).
    fn script(&self, text: &str) -> Result<String, String> {
        crate::scripts::to_btcpp(text, &|n| self.enums.contains(n))
    }

    /// One model of `<TreeNodesModel>`: `<Action ID="...">` and its ports.
    fn model(&mut self, element: &str, id: &str, ports: &[PortSpec]) -> Result<(), String> {
        let _ = write!(self.out, "    <{element} ID=\"{}\"", escape(id, true)?);
        if ports.is_empty() {
            self.out.push_str("/>\n");
            return Ok(());
        }
        self.out.push_str(">\n");
        for p in ports {
            let element = match p.direction {
                bt_core::PortDirection::Input => "input_port",
                bt_core::PortDirection::Output => "output_port",
                bt_core::PortDirection::InOut => "inout_port",
            };
            let _ = write!(
                self.out,
                "      <{element} name=\"{}\" type=\"{}\"",
                escape(&p.name, true)?,
                escape(&p.ty.name(), true)?
            );
            match &p.default {
                PortDefault::Literal(l) => {
                    let text = typing::text_from_literal(l, Some(p.ty));
                    let _ = write!(self.out, " default=\"{}\"", escape(&text, true)?);
                }
                PortDefault::Key(k) => {
                    let _ = write!(self.out, " default=\"{{{}}}\"", escape(k, true)?);
                }
                PortDefault::Required | PortDefault::Optional => {}
            }
            let accepts = p.constraints.describe();
            let doc = match (p.doc.is_empty(), accepts.is_empty()) {
                (_, true) => p.doc.clone(),
                (true, false) => format!("[{accepts}]"),
                (false, false) => format!("{} [{accepts}]", p.doc),
            };
            if doc.is_empty() {
                self.out.push_str("/>\n");
            } else {
                let _ = writeln!(self.out, ">{}</{element}>", escape(&doc, false)?);
            }
        }
        let _ = writeln!(self.out, "    </{element}>");
        Ok(())
    }
}

/// Whether `s` can be an element or attribute name (ASCII subset: what our kinds and ports use).
fn is_xml_name(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        && !s.to_ascii_lowercase().starts_with("xml")
}

/// Escapes text for an attribute value (`attribute`) or element content. Line breaks and tabs
/// in attributes become character references: a parser turns literal ones into spaces.
fn escape(s: &str, attribute: bool) -> Result<String, String> {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' if attribute => out.push_str("&quot;"),
            '\n' if attribute => out.push_str("&#10;"),
            '\t' if attribute => out.push_str("&#9;"),
            '\r' => out.push_str("&#13;"),
            c if (c < ' ' && c != '\n' && c != '\t') || c == '\u{fffe}' || c == '\u{ffff}' => {
                return Err(format!(
                    "the text {s:?} holds the character U+{:04X}, which XML 1.0 cannot hold",
                    c as u32
                ));
            }
            c => out.push(c),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_what_xml_needs_and_refuses_what_it_cannot_hold() {
        assert_eq!(
            escape("a<b & \"c\"\n", true).unwrap(),
            "a&lt;b &amp; &quot;c&quot;&#10;"
        );
        assert_eq!(escape("x > 1\n", false).unwrap(), "x &gt; 1\n");
        assert!(escape("bell\u{7}", true).is_err());
    }
}
