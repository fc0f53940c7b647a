//! Node kinds: the built-in controls, decorators and leaves, plus registered leaf kinds.

use crate::leaf::LeafFactory;
use crate::ports::{PortConstraints, PortDefault, PortDirection, PortSpec};
use crate::value::{Literal, ScalarType, Value, ValueType};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The kind of a node, in BehaviorTree.CPP's layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NodeCategory {
    Control,
    Decorator,
    Action,
    Condition,
    SubTree,
}

impl NodeCategory {
    pub fn as_str(self) -> &'static str {
        match self {
            NodeCategory::Control => "control",
            NodeCategory::Decorator => "decorator",
            NodeCategory::Action => "action",
            NodeCategory::Condition => "condition",
            NodeCategory::SubTree => "subtree",
        }
    }
}

/// How many children a kind takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChildCount {
    None,
    Exactly(usize),
    AtLeast(usize),
    Between(usize, usize),
    /// Checked by the kind itself (Switch: one per case plus a default).
    Custom,
}

impl ChildCount {
    pub fn accepts(self, n: usize) -> bool {
        match self {
            ChildCount::None => n == 0,
            ChildCount::Exactly(k) => n == k,
            ChildCount::AtLeast(k) => n >= k,
            ChildCount::Between(a, b) => (a..=b).contains(&n),
            ChildCount::Custom => true,
        }
    }

    pub fn describe(self) -> String {
        match self {
            ChildCount::None => "no children".into(),
            ChildCount::Exactly(1) => "exactly one child".into(),
            ChildCount::Exactly(k) => format!("exactly {k} children"),
            ChildCount::AtLeast(1) => "at least one child".into(),
            ChildCount::AtLeast(k) => format!("at least {k} children"),
            ChildCount::Between(a, b) => format!("{a} to {b} children"),
            ChildCount::Custom => "children as documented".into(),
        }
    }
}

/// Descriptive data about a kind, shown by `--list-primitives` and the timeline.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct KindMeta {
    /// Taxonomy numbers served (the paper's Section II), empty for generic nodes.
    pub taxonomy: Vec<u32>,
    /// `position`, `compliant`, ... for primitives.
    pub control_mode: Option<String>,
    /// Where the kind comes from: `builtin`, or a plugin's file.
    pub provider: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Builtin {
    Sequence,
    ReactiveSequence,
    SequenceWithMemory,
    AsyncSequence,
    Fallback,
    AsyncFallback,
    ReactiveFallback,
    Parallel,
    ParallelAll,
    IfThenElse,
    WhileDoElse,
    Switch,
    TryCatch,
    Inverter,
    ForceSuccess,
    ForceFailure,
    Repeat,
    RetryUntilSuccessful,
    KeepRunningUntilFailure,
    Timeout,
    Delay,
    RunOnce,
    Precondition,
    LoopInt,
    LoopBool,
    LoopDouble,
    LoopString,
    SkipUnlessUpdated,
    WaitValueUpdate,
    SubTree,
    AlwaysSuccess,
    AlwaysFailure,
    Sleep,
    SetBlackboard,
    UnsetBlackboard,
    WasEntryUpdated,
    Check,
    Script,
    ScriptCondition,
    Scripted,
}

#[derive(Clone)]
pub(crate) enum KindImpl {
    Builtin(Builtin),
    Leaf(Arc<dyn LeafFactory>),
}

/// A node kind: its name, category, ports and child count.
#[derive(Clone)]
pub struct NodeKind {
    pub name: String,
    pub category: NodeCategory,
    pub ports: Arc<[PortSpec]>,
    pub children: ChildCount,
    pub doc: String,
    pub meta: KindMeta,
    /// Conditions never return Running; reactive nodes re-tick them freely.
    pub(crate) imp: KindImpl,
}

impl std::fmt::Debug for NodeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeKind")
            .field("name", &self.name)
            .field("category", &self.category)
            .field("ports", &self.ports)
            .finish()
    }
}

/// A leaf kind to register: everything but the factory.
#[derive(Debug, Clone)]
pub struct LeafKindDecl {
    pub name: String,
    /// `Action` or `Condition`. A condition must never return Running.
    pub category: NodeCategory,
    pub ports: Vec<PortSpec>,
    pub doc: String,
    pub meta: KindMeta,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegistryError {
    #[error("node kind `{0}` is already registered (by {1})")]
    Duplicate(String, String),
    #[error("node kind `{kind}`: port `{port}`: {message}")]
    BadPort {
        kind: String,
        port: String,
        message: String,
    },
    #[error(
        "node kind name `{0}` is not valid: use letters, digits and `_`, starting with a letter"
    )]
    BadName(String),
    #[error("node kind `{0}`: a leaf must be an action or a condition")]
    BadCategory(String),
    #[error(
        "enum name `{0}` is not valid: use letters, digits and `_`, starting with a letter or `_` (and not `true`, `false`, `vec3` or `pose`)"
    )]
    BadEnumName(String),
    #[error("enum `{name}` is already registered as {old}, not {new}")]
    EnumConflict { name: String, old: i64, new: i64 },
}

/// Field names every node takes; no port may use them.
pub const RESERVED_FIELDS: &[&str] = &[
    "name",
    "description",
    "taxonomy",
    "children",
    "child",
    "skip_if",
    "success_if",
    "failure_if",
    "while",
    "on_success",
    "on_failure",
    "post",
    "on_halted",
];

/// Every node kind the loader knows.
#[derive(Clone, Default)]
pub struct Registry {
    kinds: BTreeMap<String, Arc<NodeKind>>,
    /// Script enums: a name standing for an int (BT.CPP's `registerScriptingEnum`).
    enums: BTreeMap<String, i64>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.kinds.keys()).finish()
    }
}

impl Registry {
    /// A registry holding the built-in node kinds.
    pub fn with_builtins() -> Self {
        let mut r = Registry::default();
        for k in builtin_kinds() {
            r.kinds.insert(k.name.clone(), Arc::new(k));
        }
        r
    }

    /// Registers a script enum: `name` then stands for `value` in every script, guard and
    /// `Check` (BT.CPP's `registerScriptingEnum`). The same name twice must have one value.
    pub fn register_enum(&mut self, name: &str, value: i64) -> Result<(), RegistryError> {
        if !is_enum_name(name) {
            return Err(RegistryError::BadEnumName(name.to_string()));
        }
        match self.enums.insert(name.to_string(), value) {
            Some(old) if old != value => {
                self.enums.insert(name.to_string(), old);
                Err(RegistryError::EnumConflict {
                    name: name.to_string(),
                    old,
                    new: value,
                })
            }
            _ => Ok(()),
        }
    }

    /// Every registered script enum.
    pub fn enums(&self) -> &BTreeMap<String, i64> {
        &self.enums
    }

    pub fn get(&self, name: &str) -> Option<&Arc<NodeKind>> {
        self.kinds.get(name)
    }

    pub fn kinds(&self) -> impl Iterator<Item = &Arc<NodeKind>> {
        self.kinds.values()
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.kinds.keys().map(String::as_str)
    }

    /// Registers a leaf kind. Its port defaults are type-checked now, once.
    pub fn register_leaf(
        &mut self,
        decl: LeafKindDecl,
        factory: Arc<dyn LeafFactory>,
    ) -> Result<(), RegistryError> {
        let valid_name = decl
            .name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic())
            && decl
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !valid_name {
            return Err(RegistryError::BadName(decl.name));
        }
        if let Some(existing) = self.kinds.get(&decl.name) {
            let by = if existing.meta.provider.is_empty() {
                "builtin".to_string()
            } else {
                existing.meta.provider.clone()
            };
            return Err(RegistryError::Duplicate(decl.name, by));
        }
        if !matches!(
            decl.category,
            NodeCategory::Action | NodeCategory::Condition
        ) {
            return Err(RegistryError::BadCategory(decl.name));
        }
        let bad = |port: &str, message: String| RegistryError::BadPort {
            kind: decl.name.clone(),
            port: port.to_string(),
            message,
        };
        for (i, p) in decl.ports.iter().enumerate() {
            if RESERVED_FIELDS.contains(&p.name.as_str()) {
                return Err(bad(&p.name, "the name is reserved for every node".into()));
            }
            if decl.ports[..i].iter().any(|q| q.name == p.name) {
                return Err(bad(&p.name, "declared twice".into()));
            }
            p.constraints
                .applies_to(p.ty)
                .map_err(|e| bad(&p.name, e))?;
            if p.constraints.names_arm {
                if p.direction == PortDirection::Output {
                    return Err(bad(&p.name, "an output port cannot name the arm".into()));
                }
                if let Some(q) = decl.ports[..i].iter().find(|q| q.constraints.names_arm) {
                    return Err(bad(
                        &p.name,
                        format!("port `{}` already names the arm", q.name),
                    ));
                }
            }
            if let PortDefault::Literal(lit) = &p.default {
                let v = Value::from_literal(lit, p.ty).map_err(|e| bad(&p.name, e.to_string()))?;
                p.constraints
                    .check(&v)
                    .map_err(|e| bad(&p.name, format!("its default {e}")))?;
            }
        }
        self.kinds.insert(
            decl.name.clone(),
            Arc::new(NodeKind {
                name: decl.name,
                category: decl.category,
                ports: decl.ports.into(),
                children: ChildCount::None,
                doc: decl.doc,
                meta: decl.meta,
                imp: KindImpl::Leaf(factory),
            }),
        );
        Ok(())
    }
}

/// A name a script can read as a bare identifier, and not one of the language's own words.
pub fn is_enum_name(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !matches!(name, "true" | "false" | "vec3" | "pose")
}

fn int(v: i64) -> Literal {
    Literal::Int(v)
}

/// BT.CPP's `LoopNode<T>` (`decorators/loop_node.h`) for one element type.
fn loop_kind(name: &str, b: Builtin, t: ScalarType) -> NodeKind {
    NodeKind {
        name: name.to_string(),
        category: NodeCategory::Decorator,
        ports: vec![
            PortSpec::inout("queue", ValueType::List(t))
                .doc("the elements: a list literal (`[1, 2]`; `1;2` in XML), copied at each start, or a {key} whose list is popped"),
            PortSpec::output("value", ValueType::Scalar(t)).doc("the {key} each element is written to"),
            PortSpec::input("if_empty", ValueType::STRING)
                .default(Literal::Str("success".into()))
                .doc("the status when no element is left: success, failure or skipped"),
        ]
        .into(),
        children: ChildCount::Exactly(1),
        doc: "Pops one element per iteration into `value` and ticks the child with it; running until the queue is empty, then `if_empty`; fails when the child fails.".into(),
        meta: KindMeta {
            provider: "builtin".into(),
            ..KindMeta::default()
        },
        imp: KindImpl::Builtin(b),
    }
}

fn builtin_kinds() -> Vec<NodeKind> {
    use Builtin as B;
    use ChildCount as C;
    use NodeCategory as N;
    let k = |name: &str, b: Builtin, cat, children, ports: Vec<PortSpec>, doc: &str| NodeKind {
        name: name.to_string(),
        category: cat,
        ports: ports.into(),
        children,
        doc: doc.to_string(),
        meta: KindMeta {
            provider: "builtin".into(),
            ..KindMeta::default()
        },
        imp: KindImpl::Builtin(b),
    };
    let some = C::AtLeast(1);
    vec![
        k("Sequence", B::Sequence, N::Control, some, vec![],
          "Ticks children in order; fails on the first failure; resumes at the running child."),
        k("ReactiveSequence", B::ReactiveSequence, N::Control, some, vec![],
          "Re-ticks every child from the first on each tick; halts the running child before another may start."),
        k("SequenceWithMemory", B::SequenceWithMemory, N::Control, some, vec![],
          "Like Sequence, but a failure keeps the position: the next tick resumes at the failed child. A halt resets it."),
        k("AsyncSequence", B::AsyncSequence, N::Control, some, vec![],
          "Like Sequence, but returns running for one tick after each child that succeeds without running; a failure restarts it at the first child."),
        k("Fallback", B::Fallback, N::Control, some, vec![],
          "Ticks children in order until one succeeds; fails when all have failed."),
        k("AsyncFallback", B::AsyncFallback, N::Control, some, vec![],
          "Like Fallback, but returns running for one tick after each child that fails without running."),
        k("ReactiveFallback", B::ReactiveFallback, N::Control, some, vec![],
          "Re-ticks every child from the first on each tick until one succeeds."),
        k("Parallel", B::Parallel, N::Control, some, vec![
            PortSpec::input("success_count", ValueType::INT).default(int(-1))
                .doc("successes needed; negative counts from the number of children (-1 = all)"),
            PortSpec::input("failure_count", ValueType::INT).default(int(1))
                .doc("failures that make it fail; negative counts from the number of children"),
          ], "Ticks every unfinished child each tick; finishes as soon as a threshold is reached."),
        k("ParallelAll", B::ParallelAll, N::Control, some, vec![
            PortSpec::input("max_failures", ValueType::INT).default(int(1))
                .doc("fails when at least this many children failed; negative counts from the number of children"),
          ], "Waits until every child has finished."),
        k("IfThenElse", B::IfThenElse, N::Control, C::Between(2, 3), vec![],
          "Ticks the condition (first child) until it decides, then the then-branch or the else-branch."),
        k("WhileDoElse", B::WhileDoElse, N::Control, C::Between(2, 3), vec![],
          "Re-ticks the condition every tick; switching branches halts the other branch."),
        k("Switch", B::Switch, N::Control, C::Custom, vec![
            PortSpec::input("variable", ValueType::Any).doc("the value to match, usually a {key}"),
            PortSpec::input("cases", ValueType::Any).doc("the list of case values; one child per case, then the default child"),
          ], "Ticks the child whose case matches the variable, or the last (default) child."),
        k("TryCatch", B::TryCatch, N::Control, C::AtLeast(2), vec![
            PortSpec::input("catch_on_halt", ValueType::BOOL).default(Literal::Bool(false))
                .doc("also run the catch child when halted"),
          ], "Runs all but the last child as a Sequence; on failure runs the last (catch) child, then fails."),
        k("Inverter", B::Inverter, N::Decorator, C::Exactly(1), vec![],
          "Swaps success and failure."),
        k("ForceSuccess", B::ForceSuccess, N::Decorator, C::Exactly(1), vec![],
          "Turns a finished child's result into success."),
        k("ForceFailure", B::ForceFailure, N::Decorator, C::Exactly(1), vec![],
          "Turns a finished child's result into failure."),
        k("Repeat", B::Repeat, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("num_cycles", ValueType::INT).constraints(PortConstraints::NONE.min(-1.0)).doc("successes to repeat; -1 repeats forever"),
          ], "Repeats the child until it has succeeded num_cycles times; fails on its first failure."),
        k("RetryUntilSuccessful", B::RetryUntilSuccessful, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("num_attempts", ValueType::INT).constraints(PortConstraints::NONE.min(-1.0)).doc("attempts before failing; -1 retries forever"),
          ], "Re-runs a failing child up to num_attempts times."),
        k("KeepRunningUntilFailure", B::KeepRunningUntilFailure, N::Decorator, C::Exactly(1), vec![],
          "Restarts the child after each success; fails when it fails."),
        k("Timeout", B::Timeout, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("msec", ValueType::INT).constraints(PortConstraints::NONE.non_negative()).doc("time limit in milliseconds of the injected clock"),
          ], "Halts the child and fails once it has run for msec."),
        k("Delay", B::Delay, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("delay_msec", ValueType::INT).constraints(PortConstraints::NONE.non_negative()).doc("wait before the first tick of the child, in ms"),
          ], "Waits delay_msec (injected clock), then ticks the child."),
        k("RunOnce", B::RunOnce, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("then_skip", ValueType::BOOL).default(Literal::Bool(true))
                .doc("after the first run, return skipped (true) or the first result (false)"),
          ], "Runs the child to completion once."),
        k("Precondition", B::Precondition, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("if", ValueType::STRING)
                .literal()
                .doc("a condition in the script language, like `n < 3`"),
            PortSpec::input("else", ValueType::STRING).default(Literal::Str("failure".into()))
                .doc("the status returned when the condition is false: success, failure, skipped or running"),
          ], "Ticks the child when the condition holds, else returns `else`; the condition is not re-evaluated while the child runs."),
        loop_kind("LoopInt", B::LoopInt, ScalarType::Int),
        loop_kind("LoopBool", B::LoopBool, ScalarType::Bool),
        loop_kind("LoopDouble", B::LoopDouble, ScalarType::Float),
        loop_kind("LoopString", B::LoopString, ScalarType::String),
        k("SkipUnlessUpdated", B::SkipUnlessUpdated, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("entry", ValueType::Any).doc("the {key} to watch"),
          ], "Ticks the child only if the entry was written since this node last looked (a running child goes on); else skipped."),
        k("WaitValueUpdate", B::WaitValueUpdate, N::Decorator, C::Exactly(1), vec![
            PortSpec::input("entry", ValueType::Any).doc("the {key} to watch"),
          ], "Running until the entry is written (since this node last looked), then ticks the child."),
        k("SubTree", B::SubTree, N::SubTree, C::None, vec![
            PortSpec::input("tree", ValueType::STRING).doc("the name of the tree to instantiate"),
            PortSpec::input("autoremap", ValueType::BOOL).default(Literal::Bool(false))
                .doc("share every key with the parent scope under the same name"),
          ], "Instantiates a named tree with its own blackboard scope; other fields remap its ports."),
        k("AlwaysSuccess", B::AlwaysSuccess, N::Action, C::None, vec![], "Succeeds."),
        k("AlwaysFailure", B::AlwaysFailure, N::Action, C::None, vec![], "Fails."),
        k("Sleep", B::Sleep, N::Action, C::None, vec![
            PortSpec::input("msec", ValueType::INT).constraints(PortConstraints::NONE.non_negative()).doc("how long to run, in ms of the injected clock"),
          ], "Runs for msec, then succeeds."),
        k("SetBlackboard", B::SetBlackboard, N::Action, C::None, vec![
            PortSpec::output("output_key", ValueType::Any).doc("the {key} to write"),
            PortSpec::input("value", ValueType::Any).doc("the value, a literal or a {key}"),
          ], "Writes a value to the blackboard and succeeds."),
        k("UnsetBlackboard", B::UnsetBlackboard, N::Action, C::None, vec![
            PortSpec::input("key", ValueType::Any).doc("the {key} to clear"),
          ], "Clears the entry, so that it reads as unset, and succeeds."),
        k("WasEntryUpdated", B::WasEntryUpdated, N::Condition, C::None, vec![
            PortSpec::input("entry", ValueType::Any).doc("the {key} to watch"),
          ], "Succeeds if the entry was written since this node last looked, fails otherwise (and when it is unset)."),
        k("Check", B::Check, N::Condition, C::None, vec![
            PortSpec::input("expr", ValueType::STRING)
                .literal()
                .doc("a condition in the script language, like `{force} >= 5.0`, `{done}` or `!{done} && {n} < 3`"),
          ], "Succeeds when the condition holds, fails otherwise (the same as ScriptCondition)."),
        k("Script", B::Script, N::Action, C::None, vec![
            PortSpec::input("code", ValueType::STRING)
                .literal()
                .doc("statements separated by `;`, like `n := 0; window := 2 * {err} + 0.003`"),
          ], "Runs the statements (BT.CPP's script language) and succeeds; fails on a runtime error."),
        k("ScriptCondition", B::ScriptCondition, N::Condition, C::None, vec![
            PortSpec::input("code", ValueType::STRING)
                .literal()
                .doc("an expression that gives a bool, like `{n} >= 3 && !{done}`"),
          ], "Succeeds when the expression is true, fails otherwise."),
        k("Scripted", B::Scripted, N::Action, C::None, vec![
            PortSpec::input("statuses", ValueType::List(ScalarType::String))
                .doc("statuses returned on successive ticks (running, success, failure, skipped; `running*N` repeats one); the last repeats"),
          ], "A test leaf: returns the next scripted status each tick, and counts its ticks and halts."),
    ]
}
