//! Port values as XML attribute text, both ways.
//!
//! XML has only strings; the core converts *literals* by port type at load (and reports a
//! mismatch at the value). This module only gives the text the literal shape its port's type
//! calls for: `5` for an int port, `0;0;1` or `[0, 0, 1]` for a vec3, a string as written.
//! Text that does not fit stays a string, so the core's conversion reports it.

use bt_core::ports::{is_valid_key, parse_key_ref};
use bt_core::{Literal, NodeDef, Registry, ScalarType, TreeLibrary, ValueType};
use std::collections::HashMap;

/// `{key}` or `{=}`: a blackboard reference, whatever the port's type.
pub(crate) fn is_key_ref(text: &str) -> bool {
    parse_key_ref(text).is_some_and(is_valid_key)
}

/// The literal an attribute's text stands for, given its port's type (`None`: not known, as for
/// a SubTree port its tree does not declare).
pub fn literal_from_text(text: &str, ty: Option<ValueType>) -> Literal {
    if is_key_ref(text) {
        return Literal::Str(text.to_string());
    }
    match ty {
        None | Some(ValueType::Any) => infer(text),
        Some(ValueType::Scalar(s)) => match s {
            ScalarType::String => Literal::Str(text.to_string()),
            ScalarType::Bool | ScalarType::Int | ScalarType::Float => scalar(text, s),
            ScalarType::Vec3 | ScalarType::Pose | ScalarType::Wrench => {
                sequence(text, ScalarType::Float)
            }
        },
        Some(ValueType::List(s)) => sequence(text, s),
    }
}

/// One scalar: a bool, an int or a float; text that is none of them stays a string.
fn scalar(text: &str, ty: ScalarType) -> Literal {
    let t = text.trim();
    let as_bool = || match t {
        "true" | "True" | "TRUE" => Some(Literal::Bool(true)),
        "false" | "False" | "FALSE" => Some(Literal::Bool(false)),
        _ => None,
    };
    let parsed = match ty {
        ScalarType::Bool => as_bool(),
        ScalarType::Int
        | ScalarType::Float
        | ScalarType::Vec3
        | ScalarType::Pose
        | ScalarType::Wrench => number(t),
        ScalarType::String => None,
    };
    parsed.unwrap_or_else(|| Literal::Str(text.to_string()))
}

/// An int if the text is one, else a float (ints widen to floats in the core, so `5` stays an
/// int as in YAML). Words like `inf` are not numbers here.
fn number(t: &str) -> Option<Literal> {
    if let Ok(i) = t.parse::<i64>() {
        return Some(Literal::Int(i));
    }
    if !t.bytes().any(|b| b.is_ascii_digit()) {
        return None;
    }
    t.parse::<f64>().ok().map(Literal::Float)
}

/// A list: BT.CPP's `a;b;c`, or a YAML flow sequence `[a, b, c]` (or a flow mapping for the
/// pose and wrench forms `{position: [..], rpy: [..]}`).
fn sequence(text: &str, element: ScalarType) -> Literal {
    let t = text.trim_start();
    if t.starts_with('[') || t.starts_with('{') {
        return bt_yaml::literal_from_str(text).unwrap_or_else(|_| Literal::Str(text.to_string()));
    }
    if text.trim().is_empty() {
        return Literal::List(Vec::new());
    }
    Literal::List(
        text.split(';')
            .map(|item| match element {
                ScalarType::String => Literal::Str(item.to_string()),
                other => scalar(item, other),
            })
            .collect(),
    )
}

/// A value of no declared type, typed as BT.CPP types a SubTree's literal ports (an int, then a
/// float, then a string), plus bools, YAML flow lists and maps, and quoted strings: `'5'` is
/// the string `5`.
fn infer(text: &str) -> Literal {
    let t = text.trim();
    let quoted = t.len() >= 2
        && ((t.starts_with('\'') && t.ends_with('\'')) || (t.starts_with('"') && t.ends_with('"')));
    if quoted || t.starts_with('[') || t.starts_with('{') {
        return match bt_yaml::literal_from_str(t) {
            Ok(l) => l,
            Err(_) => Literal::Str(text.to_string()),
        };
    }
    match t {
        "true" => return Literal::Bool(true),
        "false" => return Literal::Bool(false),
        _ => {}
    }
    number(t).unwrap_or_else(|| Literal::Str(text.to_string()))
}

/// The attribute text for a literal: the plainest text that reads back as the same literal
/// for this port type (`0.0;0.0;0.05` for a vec3, `[a, b]` for an untyped list, `'5'` for an
/// untyped string `5`).
pub fn text_from_literal(l: &Literal, ty: Option<ValueType>) -> String {
    let plain = plain_text(l);
    if let Some(p) = &plain
        && literal_from_text(p, ty) == *l
    {
        return p.clone();
    }
    let flow = flow(l);
    if literal_from_text(&flow, ty) == *l {
        return flow;
    }
    // Nothing reads back the same (a value that does not fit its port): keep what was written.
    plain.unwrap_or(flow)
}

/// Scalars as they are; a list of scalars joined with `;` as BT.CPP writes vectors.
fn plain_text(l: &Literal) -> Option<String> {
    Some(match l {
        Literal::Null => String::new(),
        Literal::Bool(b) => b.to_string(),
        Literal::Int(i) => i.to_string(),
        Literal::Float(x) => float_text(*x),
        Literal::Str(s) => s.clone(),
        Literal::List(items) if !items.is_empty() => {
            let parts: Option<Vec<String>> = items
                .iter()
                .map(|i| match i {
                    Literal::List(_) | Literal::Map(_) | Literal::Null => None,
                    other => plain_text(other),
                })
                .collect();
            parts?.join(";")
        }
        Literal::List(_) | Literal::Map(_) => return None,
    })
}

/// A float that reads back as the same float, and as a float: `5.0`, not `5`.
pub(crate) fn float_text(x: f64) -> String {
    if x.is_finite() && x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{x:.1}")
    } else {
        format!("{x:?}")
    }
}

/// A literal as YAML flow text, which `bt_yaml::literal_from_str` reads back.
pub(crate) fn flow(l: &Literal) -> String {
    match l {
        Literal::Null => "~".into(),
        Literal::Bool(b) => b.to_string(),
        Literal::Int(i) => i.to_string(),
        Literal::Float(x) if x.is_nan() => ".nan".into(),
        Literal::Float(x) if x.is_infinite() => if *x > 0.0 { ".inf" } else { "-.inf" }.into(),
        Literal::Float(x) => float_text(*x),
        Literal::Str(s) => flow_string(s),
        Literal::List(items) => {
            let parts: Vec<String> = items.iter().map(flow).collect();
            format!("[{}]", parts.join(", "))
        }
        Literal::Map(entries) => {
            let parts: Vec<String> = entries
                .iter()
                .map(|(k, v)| format!("{}: {}", flow_string(k), flow(v)))
                .collect();
            format!("{{{}}}", parts.join(", "))
        }
    }
}

/// A plain word when YAML reads it back as that string, else single-quoted.
fn flow_string(s: &str) -> String {
    let word = s
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '*' | '.' | '-'));
    let special = matches!(
        s.to_ascii_lowercase().as_str(),
        "true" | "false" | "null" | "yes" | "no" | "on" | "off" | "y" | "n"
    );
    if word && !special {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "''"))
    }
}

/// Every tree's declared port types, by tree name, for typing SubTree remappings.
pub(crate) type Interfaces = HashMap<String, Vec<(String, ValueType)>>;

pub(crate) fn interfaces(lib: &TreeLibrary) -> Interfaces {
    lib.trees
        .iter()
        .filter_map(|t| {
            let ports = t.ports.as_ref()?;
            Some((
                t.name.clone(),
                ports.iter().map(|p| (p.name.clone(), p.ty)).collect(),
            ))
        })
        .collect()
}

/// The type of each of a node's ports, in order: from its kind, or for a SubTree's remappings
/// from the tree's declared ports (`None` where nothing declares one).
pub(crate) fn port_types(
    def: &NodeDef,
    registry: &Registry,
    interfaces: &Interfaces,
) -> Vec<Option<ValueType>> {
    let kind = registry.get(&def.kind);
    let subtree = def.kind == "SubTree";
    let target = def.ports.iter().find_map(|(k, v)| match (k.as_str(), v) {
        ("tree", Literal::Str(t)) if subtree => interfaces.get(t),
        _ => None,
    });
    def.ports
        .iter()
        .map(|(name, _)| {
            let own = kind.and_then(|k| k.ports.iter().find(|p| &p.name == name).map(|p| p.ty));
            match (own, subtree) {
                (Some(t), _) => Some(t),
                (None, true) => {
                    target.and_then(|ports| ports.iter().find(|(n, _)| n == name).map(|(_, t)| *t))
                }
                (None, false) => None,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bt_core::ValueType as T;

    fn round(l: Literal, ty: Option<ValueType>) -> String {
        let text = text_from_literal(&l, ty);
        assert_eq!(literal_from_text(&text, ty), l, "via {text:?}");
        text
    }

    #[test]
    fn typed_text_reads_as_its_port_type() {
        assert_eq!(literal_from_text("500", Some(T::INT)), Literal::Int(500));
        assert_eq!(
            literal_from_text(" 0.2 ", Some(T::FLOAT)),
            Literal::Float(0.2)
        );
        assert_eq!(literal_from_text("5", Some(T::FLOAT)), Literal::Int(5));
        assert_eq!(
            literal_from_text("true", Some(T::BOOL)),
            Literal::Bool(true)
        );
        assert_eq!(
            literal_from_text("true", Some(T::STRING)),
            Literal::Str("true".into())
        );
        assert_eq!(
            literal_from_text("{x}", Some(T::INT)),
            Literal::Str("{x}".into())
        );
        assert_eq!(
            literal_from_text("{=}", Some(T::INT)),
            Literal::Str("{=}".into())
        );
        assert_eq!(
            literal_from_text("0;0;0.05", Some(T::Scalar(ScalarType::Vec3))),
            Literal::List(vec![Literal::Int(0), Literal::Int(0), Literal::Float(0.05)])
        );
        assert_eq!(
            literal_from_text("[1, 2, 3]", Some(T::Scalar(ScalarType::Vec3))),
            Literal::List(vec![Literal::Int(1), Literal::Int(2), Literal::Int(3)])
        );
        // Not a number: left as text for the core to report at the value.
        assert_eq!(
            literal_from_text("abc", Some(T::INT)),
            Literal::Str("abc".into())
        );
        assert_eq!(
            literal_from_text("inf", Some(T::FLOAT)),
            Literal::Str("inf".into())
        );
    }

    #[test]
    fn untyped_text_is_an_int_then_a_float_then_a_string() {
        assert_eq!(literal_from_text("3", None), Literal::Int(3));
        assert_eq!(literal_from_text("3.5", None), Literal::Float(3.5));
        assert_eq!(literal_from_text("left", None), Literal::Str("left".into()));
        assert_eq!(literal_from_text("'5'", None), Literal::Str("5".into()));
        assert_eq!(literal_from_text("a;b", None), Literal::Str("a;b".into()));
    }

    #[test]
    fn every_literal_reads_back_the_same() {
        let vec3 = Some(T::Scalar(ScalarType::Vec3));
        assert_eq!(
            round(
                Literal::List(vec![
                    Literal::Float(0.0),
                    Literal::Int(0),
                    Literal::Float(1e-7)
                ]),
                vec3
            ),
            "0.0;0;1e-7"
        );
        let pose = Literal::Map(vec![(
            "position".into(),
            Literal::List(vec![
                Literal::Float(0.0),
                Literal::Float(0.0),
                Literal::Float(0.05),
            ]),
        )]);
        assert_eq!(
            round(pose, Some(T::Scalar(ScalarType::Pose))),
            "{position: [0.0, 0.0, 0.05]}"
        );
        let cases = Literal::List(vec![
            Literal::Str("explore".into()),
            Literal::Str("insert".into()),
        ]);
        assert_eq!(round(cases, Some(T::Any)), "[explore, insert]");
        assert_eq!(round(Literal::Str("true".into()), None), "'true'");
        assert_eq!(round(Literal::Str("it's".into()), None), "it's");
        assert_eq!(round(Literal::Str("5".into()), None), "'5'");
        assert_eq!(round(Literal::Float(5.0), Some(T::FLOAT)), "5.0");
        assert_eq!(round(Literal::Int(-1), Some(T::INT)), "-1");
        let statuses = Literal::List(vec![
            Literal::Str("running*3".into()),
            Literal::Str("failure".into()),
        ]);
        assert_eq!(
            round(statuses, Some(T::List(ScalarType::String))),
            "running*3;failure"
        );
        let odd = Literal::List(vec![Literal::Str("a;b".into()), Literal::Str("".into())]);
        assert_eq!(round(odd, Some(T::List(ScalarType::String))), "['a;b', '']");
        round(Literal::List(vec![]), Some(T::List(ScalarType::Int)));
        round(Literal::Str("{key}".into()), Some(T::FLOAT));
        round(Literal::Bool(false), None);
        round(Literal::Float(-0.5), None);
    }
}
