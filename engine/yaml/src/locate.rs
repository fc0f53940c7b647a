//! Finding the line and column of a document path, on demand.
//!
//! serde_yaml_ng keeps positions only in errors. To locate a node after parsing, we walk the
//! document again down a path and raise an error at its end: the error carries the position.
//! This costs a re-parse per diagnostic and nothing on the happy path.

use serde::de::{self, DeserializeSeed, IgnoredAny, MapAccess, SeqAccess, Visitor};
use std::fmt;

/// One step of a path into a YAML document.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Seg {
    Key(String),
    Index(usize),
}

impl fmt::Display for Seg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Seg::Key(k) => write!(f, ".{k}"),
            Seg::Index(i) => write!(f, "[{i}]"),
        }
    }
}

const FOUND: &str = "\u{0}bt-yaml-located";

/// The 1-based (line, column) where the value at `path` starts, or of its deepest existing prefix.
pub fn locate(text: &str, path: &[Seg]) -> Option<(usize, usize)> {
    for len in (0..=path.len()).rev() {
        let de = serde_yaml_ng::Deserializer::from_str(text);
        match (Seeker { path: &path[..len] }).deserialize(de) {
            Err(e) if e.to_string().contains(FOUND) => {
                return e.location().map(|l| (l.line(), l.column()));
            }
            _ => continue,
        }
    }
    None
}

struct Seeker<'p> {
    path: &'p [Seg],
}

impl<'de> DeserializeSeed<'de> for Seeker<'_> {
    type Value = ();

    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Seeker<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any value")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let Some((first, rest)) = self.path.split_first() else {
            return Err(de::Error::custom(FOUND));
        };
        while let Some(key) = map.next_key::<serde_yaml_ng::Value>()? {
            let hit = match (first, &key) {
                (Seg::Key(k), serde_yaml_ng::Value::String(s)) => k == s,
                (Seg::Key(k), other) => scalar_text(other).as_deref() == Some(k.as_str()),
                _ => false,
            };
            if hit {
                return map.next_value_seed(Seeker { path: rest });
            }
            map.next_value::<IgnoredAny>()?;
        }
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let Some((first, rest)) = self.path.split_first() else {
            return Err(de::Error::custom(FOUND));
        };
        let Seg::Index(want) = first else {
            while seq.next_element::<IgnoredAny>()?.is_some() {}
            return Ok(());
        };
        let mut i = 0;
        loop {
            if i == *want {
                return match seq.next_element_seed(Seeker { path: rest })? {
                    Some(()) => Ok(()),
                    None => Ok(()),
                };
            }
            if seq.next_element::<IgnoredAny>()?.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }

    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }

    fn visit_bool<E: de::Error>(self, _: bool) -> Result<(), E> {
        self.leaf()
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<(), E> {
        self.leaf()
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<(), E> {
        self.leaf()
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<(), E> {
        self.leaf()
    }
    fn visit_str<E: de::Error>(self, _: &str) -> Result<(), E> {
        self.leaf()
    }
    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        self.leaf()
    }
    fn visit_none<E: de::Error>(self) -> Result<(), E> {
        self.leaf()
    }
}

impl Seeker<'_> {
    fn leaf<E: de::Error>(self) -> Result<(), E> {
        if self.path.is_empty() {
            Err(E::custom(FOUND))
        } else {
            Ok(())
        }
    }
}

fn scalar_text(v: &serde_yaml_ng::Value) -> Option<String> {
    match v {
        serde_yaml_ng::Value::Bool(b) => Some(b.to_string()),
        serde_yaml_ng::Value::Number(n) => Some(n.to_string()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_positions() {
        let text = "trees:\n  Main:\n    root:\n      Sequence:\n        children:\n          - AlwaysSuccess\n          - Sleep: {msec: 5}\n";
        let k = |s: &str| Seg::Key(s.into());
        assert_eq!(locate(text, &[k("trees")]), Some((2, 3)));
        let p = [
            k("trees"),
            k("Main"),
            k("root"),
            k("Sequence"),
            k("children"),
            Seg::Index(1),
        ];
        assert_eq!(locate(text, &p), Some((7, 13)));
        let mut q = p.to_vec();
        q.extend([k("Sleep"), k("msec")]);
        assert_eq!(locate(text, &q), Some((7, 27)));
        // A path that does not exist falls back to its deepest existing prefix.
        let mut r = p.to_vec();
        r.push(k("nope"));
        assert_eq!(locate(text, &r), Some((7, 13)));
    }
}
