//! Finding the line and column of a document path.
//!
//! serde_yaml_ng keeps positions only in errors. To locate nodes after parsing, a [`PosIndex`]
//! walks the document's events once (saphyr-parser, which carries marks) and keeps every node's
//! position and every mapping key's position; each diagnostic is then a walk down that index.
//! The index is built only when a file has a diagnostic, so the happy path pays nothing. If the
//! event parser refuses a document serde_yaml_ng accepted, [`locate`] falls back to walking the
//! document with serde_yaml_ng and raising an error at the path's end (one parse per call).

use saphyr_parser::{Event, Parser};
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
    match PosIndex::new(text) {
        Some(ix) => ix.locate(path, false),
        None => locate_by_reparse(text, path),
    }
}

/// 1-based (line, column).
type Pos = (u32, u32);
/// An open collection while indexing: its node, and for a mapping a key waiting for its value.
type Open = (u32, Option<(Option<String>, Pos)>);

#[derive(Debug, Clone)]
enum PKind {
    Leaf,
    Seq(Vec<u32>),
    /// Key text (scalar keys only), key position, value node.
    Map(Vec<(Option<String>, Pos, u32)>),
}

#[derive(Debug, Clone)]
struct PNode {
    pos: Pos,
    kind: PKind,
}

/// Every node's and every mapping key's position in one document, from one pass over its
/// events, and where each line starts (for the excerpt under a diagnostic).
#[derive(Debug, Clone)]
pub struct PosIndex {
    nodes: Vec<PNode>,
    /// The first document's root node.
    root: Option<u32>,
    /// Byte offset of the start of each line.
    line_starts: Vec<usize>,
}

impl PosIndex {
    /// Indexes `text`; `None` if the event parser refuses it.
    pub fn new(text: &str) -> Option<PosIndex> {
        let mut nodes: Vec<PNode> = Vec::new();
        // Open collections: node index, and for a mapping, a key waiting for its value.
        let mut open: Vec<Open> = Vec::new();
        let mut root = None;
        let mut ended_doc = false;
        for ev in Parser::new_from_str(text) {
            let (ev, span) = ev.ok()?;
            let pos = (span.start.line() as u32, span.start.col() as u32 + 1);
            let (kind, key_text) = match ev {
                Event::DocumentEnd => {
                    ended_doc = true;
                    continue;
                }
                Event::Scalar(v, ..) => (PKind::Leaf, Some(v.into_owned())),
                Event::Alias(_) => (PKind::Leaf, None),
                Event::SequenceStart(..) => (PKind::Seq(Vec::new()), None),
                Event::MappingStart(..) => (PKind::Map(Vec::new()), None),
                Event::SequenceEnd | Event::MappingEnd => {
                    open.pop();
                    continue;
                }
                _ => continue,
            };
            if ended_doc {
                break; // only the first document
            }
            let is_collection = !matches!(kind, PKind::Leaf);
            let id = nodes.len() as u32;
            // Attach to the parent: a sequence element, a mapping key, or a mapping value.
            let mut is_key = false;
            match open.last_mut() {
                None => root = root.or(Some(id)),
                Some((parent, pending)) => match &mut nodes[*parent as usize].kind {
                    PKind::Seq(items) => items.push(id),
                    PKind::Map(entries) => match pending.take() {
                        Some((k, kpos)) => entries.push((k, kpos, id)),
                        None => {
                            *pending = Some((key_text.clone(), pos));
                            is_key = true;
                        }
                    },
                    PKind::Leaf => {}
                },
            }
            if is_key && !is_collection {
                continue; // a scalar key is recorded in its mapping only
            }
            nodes.push(PNode { pos, kind });
            if is_collection {
                open.push((id, None));
            }
        }
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Some(PosIndex {
            nodes,
            root,
            line_starts,
        })
    }

    /// The 1-based (line, column) where the value at `path` starts (with `key`, where the last
    /// key of the path is written), or of its deepest existing prefix.
    pub fn locate(&self, path: &[Seg], key: bool) -> Option<(usize, usize)> {
        let mut at = self.nodes.get(self.root? as usize)?;
        let mut pos = at.pos;
        for (i, seg) in path.iter().enumerate() {
            let next = match (&at.kind, seg) {
                (PKind::Seq(items), Seg::Index(n)) => items.get(*n).map(|c| (None, *c)),
                (PKind::Map(entries), Seg::Key(k)) => entries
                    .iter()
                    .find(|(ek, _, _)| ek.as_deref() == Some(k.as_str()))
                    .map(|(_, kpos, c)| (Some(*kpos), *c)),
                _ => None,
            };
            let Some((kpos, child)) = next else {
                break;
            };
            at = &self.nodes[child as usize];
            pos = match kpos {
                Some(kp) if key && i + 1 == path.len() => kp,
                _ => at.pos,
            };
        }
        Some((pos.0 as usize, pos.1 as usize))
    }

    /// Where each value of key `key` in the mapping at `path` is written (a key written twice).
    pub fn key_positions(&self, path: &[Seg], key: &str) -> Vec<(usize, usize)> {
        let mut at = match self.root {
            Some(r) => &self.nodes[r as usize],
            None => return Vec::new(),
        };
        for seg in path {
            let next = match (&at.kind, seg) {
                (PKind::Seq(items), Seg::Index(n)) => items.get(*n).copied(),
                (PKind::Map(entries), Seg::Key(k)) => entries
                    .iter()
                    .find(|(ek, _, _)| ek.as_deref() == Some(k.as_str()))
                    .map(|(_, _, c)| *c),
                _ => None,
            };
            match next {
                Some(c) => at = &self.nodes[c as usize],
                None => return Vec::new(),
            }
        }
        match &at.kind {
            PKind::Map(entries) => entries
                .iter()
                .filter(|(ek, _, _)| ek.as_deref() == Some(key))
                .map(|(_, kp, _)| (kp.0 as usize, kp.1 as usize))
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The text of 1-based line `line`, without its line break.
    pub fn line<'t>(&self, text: &'t str, line: usize) -> Option<&'t str> {
        let start = *self.line_starts.get(line.checked_sub(1)?)?;
        let end = self
            .line_starts
            .get(line)
            .map_or(text.len(), |e| e.saturating_sub(1));
        text.get(start..end)
            .map(|l| l.strip_suffix('\r').unwrap_or(l))
    }
}

/// The fallback: walk the document with serde_yaml_ng down `path` and raise an error there.
pub(crate) fn locate_by_reparse(text: &str, path: &[Seg]) -> Option<(usize, usize)> {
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
        // The same answers from the serde_yaml_ng fallback.
        for path in [&p[..], &q[..], &r[..], &[k("trees")][..]] {
            assert_eq!(
                locate(text, path),
                locate_by_reparse(text, path),
                "{path:?}"
            );
        }
        // A key's own position.
        let ix = PosIndex::new(text).unwrap();
        assert_eq!(ix.locate(&q, true), Some((7, 21)));
        assert_eq!(ix.line(text, 7), Some("          - Sleep: {msec: 5}"));
    }

    #[test]
    fn a_key_written_twice_has_both_positions() {
        let text = "trees:\n  Main: {root: A}\n  Main: {root: B}\n";
        let ix = PosIndex::new(text).unwrap();
        assert_eq!(
            ix.key_positions(&[Seg::Key("trees".into())], "Main"),
            vec![(2, 3), (3, 3)]
        );
    }
}
