//! The blackboard: a flat arena of typed entries, one slot per key per scope.
//!
//! Keys are resolved to [`SlotId`]s at load, so a tick never hashes a string. Each SubTree gets its
//! own scope; an explicit remapping makes a subtree key share its parent's slot.

use crate::value::{Value, ValueType};
use std::collections::HashMap;

/// An entry in the blackboard arena.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SlotId(pub u32);

#[derive(Debug, Clone)]
struct Entry {
    /// Scoped name for diagnostics: `key` at the root, `subtree_path/key` inside a subtree.
    name: Box<str>,
    ty: ValueType,
    value: Option<Value>,
    initial: Option<Value>,
    /// Bumped by every write and unset (BT.CPP 4.6's entry `sequence_id`), so a node can tell
    /// that an entry changed without comparing values.
    seq: u64,
}

/// A write or read that does not fit the entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BlackboardError {
    #[error("blackboard entry `{key}` holds {expected}, not {found}")]
    TypeMismatch {
        key: String,
        expected: ValueType,
        found: ValueType,
    },
    #[error("blackboard entry `{key}` was read before anything set it")]
    Unset { key: String },
    #[error("no blackboard entry `{key}` at the root scope")]
    UnknownKey { key: String },
}

#[derive(Debug, Clone, Default)]
pub struct Blackboard {
    entries: Vec<Entry>,
    root_keys: HashMap<String, SlotId>,
}

impl Blackboard {
    /// Adds a slot. `root_key` is set for keys of the root scope, which `--set` can address.
    pub(crate) fn add(&mut self, name: String, ty: ValueType, root_key: Option<&str>) -> SlotId {
        let id = SlotId(self.entries.len() as u32);
        self.entries.push(Entry {
            name: name.into(),
            ty,
            value: None,
            initial: None,
            seq: 0,
        });
        if let Some(k) = root_key {
            self.root_keys.insert(k.to_string(), id);
        }
        id
    }

    pub(crate) fn set_type(&mut self, id: SlotId, ty: ValueType) {
        self.entries[id.0 as usize].ty = ty;
    }

    pub(crate) fn set_initial(&mut self, id: SlotId, v: Value) {
        let e = &mut self.entries[id.0 as usize];
        e.initial = Some(v.clone());
        e.value = Some(v);
        e.seq += 1;
    }

    /// How many times the entry was written or unset since load.
    pub fn sequence_id(&self, id: SlotId) -> u64 {
        self.entries[id.0 as usize].seq
    }

    /// Removes the entry's value (BT.CPP's `Blackboard::unset`): it reads as unset again.
    pub fn unset(&mut self, id: SlotId) {
        let e = &mut self.entries[id.0 as usize];
        e.value = None;
        e.seq += 1;
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn entry_type(&self, id: SlotId) -> ValueType {
        self.entries[id.0 as usize].ty
    }

    pub fn entry_name(&self, id: SlotId) -> &str {
        &self.entries[id.0 as usize].name
    }

    pub fn get(&self, id: SlotId) -> Option<&Value> {
        self.entries.get(id.0 as usize)?.value.as_ref()
    }

    /// Reads an entry, with a clear error if nothing has set it yet.
    pub fn read(&self, id: SlotId) -> Result<&Value, BlackboardError> {
        let e = &self.entries[id.0 as usize];
        e.value.as_ref().ok_or_else(|| BlackboardError::Unset {
            key: e.name.to_string(),
        })
    }

    /// Writes an entry, checking the value against the entry's type.
    ///
    /// An `any` entry takes its type from the first write, like BT.CPP's type lock.
    pub fn write(&mut self, id: SlotId, v: Value) -> Result<(), BlackboardError> {
        let e = &mut self.entries[id.0 as usize];
        let vt = v.value_type();
        if e.ty == ValueType::Any {
            if vt != ValueType::Any {
                e.ty = vt;
            }
        } else if !vt.compatible_with(e.ty) {
            // Ints widen into float entries; nothing else converts silently.
            if let (ValueType::FLOAT, Value::Int(i)) = (e.ty, &v) {
                e.value = Some(Value::Float(*i as f64));
                e.seq += 1;
                return Ok(());
            }
            return Err(BlackboardError::TypeMismatch {
                key: e.name.to_string(),
                expected: e.ty,
                found: vt,
            });
        }
        e.value = Some(v);
        e.seq += 1;
        Ok(())
    }

    /// The slot of a root-scope key.
    pub fn root_slot(&self, key: &str) -> Option<SlotId> {
        self.root_keys.get(key).copied()
    }

    /// Root-scope keys, sorted, for listings and "did you mean".
    pub fn root_keys(&self) -> Vec<&str> {
        let mut keys: Vec<&str> = self.root_keys.keys().map(String::as_str).collect();
        keys.sort_unstable();
        keys
    }

    /// Every entry as (scoped name, type, value), in slot order.
    pub fn entries(&self) -> impl Iterator<Item = (&str, ValueType, Option<&Value>)> {
        self.entries
            .iter()
            .map(|e| (&*e.name, e.ty, e.value.as_ref()))
    }

    /// Back to the values the tree was loaded with.
    pub fn reset(&mut self) {
        for e in &mut self.entries {
            e.value = e.initial.clone();
            e.seq += 1;
        }
    }

    /// Sets a root key before a run (`--set`), creating it if no node uses it.
    pub fn set_root(&mut self, key: &str, v: Value) -> Result<SlotId, BlackboardError> {
        let id = match self.root_slot(key) {
            Some(id) => id,
            None => self.add(key.to_string(), ValueType::Any, Some(key)),
        };
        self.write(id, v.clone())?;
        let e = &mut self.entries[id.0 as usize];
        e.initial = e.value.clone();
        Ok(id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_writes() {
        let mut bb = Blackboard::default();
        let f = bb.add("f".into(), ValueType::FLOAT, Some("f"));
        assert!(matches!(bb.read(f), Err(BlackboardError::Unset { .. })));
        bb.write(f, Value::Int(3)).unwrap();
        assert_eq!(bb.get(f), Some(&Value::Float(3.0)));
        let e = bb.write(f, Value::Bool(true)).unwrap_err();
        assert!(e.to_string().contains("holds float, not bool"), "{e}");
    }

    #[test]
    fn any_locks_on_first_write() {
        let mut bb = Blackboard::default();
        let a = bb.add("a".into(), ValueType::Any, Some("a"));
        bb.write(a, Value::Bool(true)).unwrap();
        assert_eq!(bb.entry_type(a), ValueType::BOOL);
        assert!(bb.write(a, Value::string("x")).is_err());
    }

    #[test]
    fn reset_restores_initial_values() {
        let mut bb = Blackboard::default();
        let a = bb.set_root("a", Value::Int(1)).unwrap();
        bb.write(a, Value::Int(2)).unwrap();
        bb.reset();
        assert_eq!(bb.get(a), Some(&Value::Int(1)));
    }
}
