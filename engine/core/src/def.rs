//! The input of the tree builder: nodes and trees as a front end (YAML, code) describes them.

use crate::ports::PortSpec;
use crate::value::Literal;

/// An opaque reference to where a definition came from. The front end that made the definition
/// maps it back to file:line:col; the core only carries it into errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SourceRef(pub u32);

/// A guard condition or a post-condition script on a node: BT.CPP's `_skipIf` family
/// (`tree_node.cpp` checkPreConditions) and its `_onSuccess` family (checkPostConditions,
/// haltNode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GuardKind {
    /// Checked when the node is idle: true fails the node without ticking it.
    FailureIf,
    /// Checked when the node is idle: true succeeds the node without ticking it.
    SuccessIf,
    /// Checked when the node is idle: true skips the node.
    SkipIf,
    /// Checked on every tick: false skips an idle node, and halts a running one.
    While,
    /// A script run when the node returns Success.
    OnSuccess,
    /// A script run when the node returns Failure.
    OnFailure,
    /// A script run when the node returns Success or Failure, after the two above.
    Post,
    /// A script run when the running node is halted.
    OnHalted,
}

impl GuardKind {
    pub const ALL: [GuardKind; 8] = [
        GuardKind::FailureIf,
        GuardKind::SuccessIf,
        GuardKind::SkipIf,
        GuardKind::While,
        GuardKind::OnSuccess,
        GuardKind::OnFailure,
        GuardKind::Post,
        GuardKind::OnHalted,
    ];

    pub fn field(self) -> &'static str {
        match self {
            GuardKind::FailureIf => "failure_if",
            GuardKind::SuccessIf => "success_if",
            GuardKind::SkipIf => "skip_if",
            GuardKind::While => "while",
            GuardKind::OnSuccess => "on_success",
            GuardKind::OnFailure => "on_failure",
            GuardKind::Post => "post",
            GuardKind::OnHalted => "on_halted",
        }
    }

    /// A condition checked before the tick (one bool expression), not a script run after it.
    pub fn is_precondition(self) -> bool {
        matches!(
            self,
            GuardKind::FailureIf | GuardKind::SuccessIf | GuardKind::SkipIf | GuardKind::While
        )
    }
}

/// One node as written.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeDef {
    pub kind: String,
    pub name: Option<String>,
    pub description: Option<String>,
    /// The paper's primitive numbers this node performs. `None`: the kind's; `Some(vec![])`:
    /// none (a helper step that Table II does not list).
    pub taxonomy: Option<Vec<u32>>,
    /// Port values in file order. A string `{key}` is a blackboard reference.
    pub ports: Vec<(String, Literal)>,
    /// Guards and post-condition scripts, in file order.
    pub guards: Vec<(GuardKind, String)>,
    pub children: Vec<NodeDef>,
    pub source: SourceRef,
}

impl NodeDef {
    pub fn new(kind: &str) -> Self {
        Self {
            kind: kind.to_string(),
            ..Self::default()
        }
    }

    pub fn named(mut self, name: &str) -> Self {
        self.name = Some(name.to_string());
        self
    }

    pub fn port(mut self, name: &str, value: Literal) -> Self {
        self.ports.push((name.to_string(), value));
        self
    }

    pub fn guard(mut self, kind: GuardKind, cond: &str) -> Self {
        self.guards.push((kind, cond.to_string()));
        self
    }

    pub fn child(mut self, c: NodeDef) -> Self {
        self.children.push(c);
        self
    }

    pub fn children(mut self, cs: impl IntoIterator<Item = NodeDef>) -> Self {
        self.children.extend(cs);
        self
    }
}

/// A named tree, with an optional declared port interface (used when it is a subtree).
#[derive(Debug, Clone, PartialEq)]
pub struct TreeDef {
    pub name: String,
    /// `None`: no declared interface, any remapping is accepted.
    pub ports: Option<Vec<PortSpec>>,
    pub root: NodeDef,
    pub source: SourceRef,
}

/// Every tree a build can use, and which one is the main tree.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TreeLibrary {
    pub trees: Vec<TreeDef>,
    pub main: String,
    /// Script enums declared by the files (`enums:`), added to the registry's.
    pub enums: Vec<(String, i64)>,
}

impl TreeLibrary {
    pub fn get(&self, name: &str) -> Option<&TreeDef> {
        self.trees.iter().find(|t| t.name == name)
    }
}
