//! Port declarations (per node kind) and port bindings (per node instance).

use crate::blackboard::SlotId;
use crate::value::{Literal, Value, ValueType};

/// Which way data flows through a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PortDirection {
    Input,
    Output,
    InOut,
}

impl PortDirection {
    pub fn as_str(self) -> &'static str {
        match self {
            PortDirection::Input => "in",
            PortDirection::Output => "out",
            PortDirection::InOut => "inout",
        }
    }

    pub fn parse(s: &str) -> Option<PortDirection> {
        match s {
            "in" | "input" => Some(PortDirection::Input),
            "out" | "output" => Some(PortDirection::Output),
            "inout" => Some(PortDirection::InOut),
            _ => None,
        }
    }

    pub fn reads(self) -> bool {
        !matches!(self, PortDirection::Output)
    }

    pub fn writes(self) -> bool {
        !matches!(self, PortDirection::Input)
    }
}

/// What a port takes when the tree does not set it.
#[derive(Debug, Clone, PartialEq)]
pub enum PortDefault {
    /// The tree must set it (inputs only).
    Required,
    /// Left unset; the node copes (outputs default to this: their writes are dropped).
    Optional,
    /// A literal, converted to the port type when the kind is registered.
    Literal(Literal),
    /// A blackboard key, as if the tree had written `{key}`.
    Key(String),
}

/// One port of a node kind: name, type, direction, default and a doc line.
#[derive(Debug, Clone, PartialEq)]
pub struct PortSpec {
    pub name: String,
    pub ty: ValueType,
    pub direction: PortDirection,
    pub default: PortDefault,
    pub doc: String,
    /// The value is always a literal: a `{...}` string is text (a condition), not a key.
    pub literal_only: bool,
}

impl PortSpec {
    pub fn input(name: &str, ty: ValueType) -> Self {
        Self {
            name: name.into(),
            ty,
            direction: PortDirection::Input,
            default: PortDefault::Required,
            doc: String::new(),
            literal_only: false,
        }
    }

    pub fn output(name: &str, ty: ValueType) -> Self {
        Self {
            name: name.into(),
            ty,
            direction: PortDirection::Output,
            default: PortDefault::Optional,
            doc: String::new(),
            literal_only: false,
        }
    }

    pub fn inout(name: &str, ty: ValueType) -> Self {
        Self {
            direction: PortDirection::InOut,
            ..Self::input(name, ty)
        }
    }

    pub fn default(mut self, lit: Literal) -> Self {
        self.default = PortDefault::Literal(lit);
        self
    }

    pub fn default_key(mut self, key: &str) -> Self {
        self.default = PortDefault::Key(key.into());
        self
    }

    pub fn optional(mut self) -> Self {
        self.default = PortDefault::Optional;
        self
    }

    /// Marks the port as taking only literals (see [`PortSpec::literal_only`]).
    pub fn literal(mut self) -> Self {
        self.literal_only = true;
        self
    }

    pub fn doc(mut self, doc: &str) -> Self {
        self.doc = doc.into();
        self
    }

    pub fn is_required(&self) -> bool {
        matches!(self.default, PortDefault::Required)
    }
}

/// How a node instance's port is connected, resolved at load.
#[derive(Debug, Clone, PartialEq)]
pub enum PortBinding {
    /// A literal, already converted to the port's type.
    Literal(Value),
    /// A blackboard entry.
    Entry(SlotId),
    /// Not connected (optional ports only).
    Unset,
}

/// If `s` is a blackboard reference `{key}`, returns `key` (trimmed).
pub fn parse_key_ref(s: &str) -> Option<&str> {
    let inner = s.trim().strip_prefix('{')?.strip_suffix('}')?.trim();
    (!inner.is_empty()).then_some(inner)
}

/// Whether `key` is a valid blackboard key: `[A-Za-z_][A-Za-z0-9_.]*`, or `=` (same as the port).
pub fn is_valid_key(key: &str) -> bool {
    if key == "=" {
        return true;
    }
    let mut chars = key.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_refs() {
        assert_eq!(parse_key_ref("{pin_pose}"), Some("pin_pose"));
        assert_eq!(parse_key_ref(" { a } "), Some("a"));
        assert_eq!(parse_key_ref("{}"), None);
        assert_eq!(parse_key_ref("pin"), None);
        assert!(is_valid_key("a.b_1"));
        assert!(!is_valid_key("1a"));
        assert!(!is_valid_key("a b"));
    }
}
