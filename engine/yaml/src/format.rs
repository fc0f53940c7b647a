//! The tree file format, as serde types. The JSON Schema is generated from these types, plus one
//! schema per registered node kind.

use schemars::JsonSchema;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A behaviour-tree file.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "Behaviour-tree file", rename = "TreeFile")]
pub struct TreeFile {
    /// The tree to run. May be left out when the file defines a single tree.
    #[serde(default)]
    pub main: Option<String>,
    /// Tree files whose trees this file uses as subtrees, relative to this file.
    #[serde(default)]
    pub include: Vec<String>,
    /// The trees this file defines, by name.
    #[serde(default)]
    #[schemars(with = "BTreeMap<String, TreeEntry>")]
    pub trees: Entries<TreeEntry>,
    /// Script enums: names that stand for ints in scripts, guards and `Check` (BT.CPP's
    /// `registerScriptingEnum`), for every tree of the build.
    #[serde(default)]
    #[schemars(with = "BTreeMap<String, i64>")]
    pub enums: Entries<i64>,
}

/// A named tree.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TreeEntry {
    /// What the tree does, for listings.
    #[serde(default)]
    pub description: Option<String>,
    /// The ports of this tree when used as a subtree. Without it, any remapping is accepted.
    #[serde(default)]
    #[schemars(with = "Option<BTreeMap<String, PortDecl>>")]
    pub ports: Option<Entries<PortDecl>>,
    /// The root node.
    pub root: NodeValue,
}

/// A port of a subtree's interface.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PortDecl {
    /// bool, int, float, string, vec3, pose, wrench, list<...> or any.
    #[serde(rename = "type")]
    #[schemars(schema_with = "port_type_schema")]
    pub ty: String,
    /// in (default), out or inout.
    #[serde(default)]
    #[schemars(schema_with = "direction_schema")]
    pub direction: Option<String>,
    /// The value when the SubTree does not set the port; a `{key}` string names a parent key.
    #[serde(default)]
    #[schemars(with = "Option<serde_json::Value>")]
    pub default: Option<serde_yaml_ng::Value>,
    /// One line saying what the port is for.
    #[serde(default)]
    pub doc: Option<String>,
}

/// The type names `bt_core::ValueType::parse` accepts (it trims; an editor sees the exact names).
fn port_type_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let names = bt_core::ValueType::all_names();
    schemars::json_schema!({
        "description": "bool, int, float, string, vec3, pose, wrench, list<...> or any.",
        "type": "string",
        "enum": names,
    })
}

/// The directions `bt_core::PortDirection::parse` accepts.
fn direction_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "description": "in (default), out or inout.",
        "type": ["string", "null"],
        "enum": ["in", "input", "out", "output", "inout", null],
    })
}

/// A node: `Kind: {fields}` or a bare `Kind`. Checked against the registry, not by serde.
#[derive(Debug)]
pub struct NodeValue(pub serde_yaml_ng::Value);

impl<'de> Deserialize<'de> for NodeValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        serde_yaml_ng::Value::deserialize(d).map(NodeValue)
    }
}

impl JsonSchema for NodeValue {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "node".into()
    }

    // Inline the reference: the `node` definition itself is generated from the registry.
    fn inline_schema() -> bool {
        true
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({ "$ref": "#/definitions/node" })
    }
}

/// A mapping read in file order, keeping keys written twice (a `BTreeMap` keeps only the last),
/// so the loader can refuse them naming both places.
#[derive(Debug)]
pub struct Entries<T>(pub Vec<(String, T)>);

impl<T> Default for Entries<T> {
    fn default() -> Self {
        Entries(Vec::new())
    }
}

impl<T> Entries<T> {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn len(&self) -> usize {
        self.0.len()
    }
    pub fn keys(&self) -> impl Iterator<Item = &String> {
        self.0.iter().map(|(k, _)| k)
    }
    pub fn contains_key(&self, key: &str) -> bool {
        self.0.iter().any(|(k, _)| k == key)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Entries<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for V<T> {
            type Value = Entries<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a mapping of names")
            }
            fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
                Ok(Entries(Vec::new()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(e) = map.next_entry::<String, T>()? {
                    out.push(e);
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}
