//! From definitions to a flat, type-checked [`Tree`].
//!
//! Every user mistake found here is a [`BuildError`] naming the node's path and its source, and
//! saying what would be valid. The build collects as many errors as it can in one pass.

mod bind;
mod errors;
mod scripts;
mod state;
mod subtree;

pub use errors::{BuildError, BuildOutput, MAX_ERRORS, did_you_mean};

use crate::blackboard::{Blackboard, SlotId};
use crate::def::{GuardKind, NodeDef, SourceRef, TreeDef, TreeLibrary};
use crate::expr::{self, Mode, Program};
use crate::leaf::LeafConfig;
use crate::ports::{
    PortBinding, PortDefault, PortDirection, PortSpec, is_valid_key, parse_key_ref,
};
use crate::registry::{Builtin, KindImpl, NodeCategory, NodeKind, RESERVED_FIELDS, Registry};
use crate::status::Status;
use crate::tree::{Guards, Node, NodeId, NodeInfo, NodeState, Tree};
use crate::value::{Literal, Value, ValueType};
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use std::time::Duration;

/// The largest `status*N` repeat a Scripted leaf accepts (a guard against huge allocations).
pub const MAX_SCRIPT_REPEAT: usize = 1_000_000;

/// The most nodes a tree may have after its subtrees are instantiated: a guard against a DAG of
/// subtrees that multiplies into billions of nodes.
pub const MAX_NODES: usize = 100_000;

/// Builds the library's main tree.
pub fn build(registry: &Registry, lib: &TreeLibrary) -> Result<BuildOutput, Vec<BuildError>> {
    let mut b = Builder {
        reg: registry,
        lib,
        tree: Tree {
            nodes: Vec::new(),
            child_ids: Vec::new(),
            bindings: Vec::new(),
            specs: Vec::new(),
            leaves: Vec::new(),
            guards: Vec::new(),
            blackboard: Blackboard::default(),
            info: Vec::new(),
            tick_count: 0,
            last_now: Duration::ZERO,
            preempt: Vec::new(),
        },
        errors: Vec::new(),
        warnings: Vec::new(),
        scopes: vec![Scope {
            map: HashMap::new(),
            parent: None,
            autoremap: false,
            prefix: String::new(),
        }],
        slot_types: Vec::new(),
        stack: Vec::new(),
        deferred: Vec::new(),
        enums: registry.enums().clone(),
        too_many_nodes: false,
        more_errors: (0, None),
        more_warnings: (0, None),
    };
    let mut names: HashMap<&str, &TreeDef> = HashMap::new();
    for t in &lib.trees {
        if let Some(first) = names.insert(&t.name, t) {
            b.errors.push(BuildError {
                source: t.source,
                field: None,
                at_key: false,
                path: String::new(),
                message: format!("tree `{}` is defined twice", t.name),
                help: Some(format!(
                    "the other definition is at {:?}; rename one",
                    first.source
                )),
                text_span: None,
            });
        }
    }
    let Some(main) = lib.get(&lib.main) else {
        let help = did_you_mean(&lib.main, lib.trees.iter().map(|t| t.name.as_str()))
            .map(|s| format!("did you mean `{s}`?"))
            .or_else(|| Some(format!("trees: {}", tree_names(lib))));
        return Err(vec![BuildError {
            source: SourceRef::default(),
            field: None,
            at_key: false,
            path: String::new(),
            message: format!("there is no tree named `{}` to run", lib.main),
            help,
            text_span: None,
        }]);
    };
    b.merge_enums();
    b.stack.push(main.name.clone());
    b.main_tree_ports(main);
    let root_seg = segment(&main.root);
    b.build_node(&main.root, 0, root_seg, None, 0);
    b.check_deferred();
    b.summarise_overflow();
    if b.errors.is_empty() {
        // At most one entry per reactive node is ever waiting, so this never reallocates.
        let reactive = b
            .tree
            .nodes
            .iter()
            .filter(|n| {
                matches!(
                    n.state,
                    NodeState::ReactiveSequence { .. } | NodeState::ReactiveFallback { .. }
                )
            })
            .count();
        b.tree.preempt.reserve_exact(reactive);
        Ok(BuildOutput {
            tree: b.tree,
            warnings: b.warnings,
        })
    } else {
        Err(b.errors)
    }
}

fn tree_names(lib: &TreeLibrary) -> String {
    lib.trees
        .iter()
        .map(|t| t.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn segment(def: &NodeDef) -> String {
    if let Some(n) = &def.name {
        return n.clone();
    }
    if def.kind == "SubTree"
        && let Some((_, Literal::Str(t))) = def.ports.iter().find(|(k, _)| k == "tree")
    {
        return t.clone();
    }
    def.kind.clone()
}

struct Scope {
    map: HashMap<String, SlotId>,
    parent: Option<usize>,
    autoremap: bool,
    prefix: String,
}

/// Checks that run once every slot has its final type.
enum Deferred {
    /// A literal written to an `any` output: convert it to the entry's type.
    Literal {
        node: NodeId,
        binding: usize,
        slot: SlotId,
        raw: Literal,
        field: String,
    },
    /// Switch cases: convert them to the variable's type.
    Cases {
        node: NodeId,
        slot: SlotId,
        raw: Vec<Literal>,
    },
    /// A guard, `Check`, `ScriptCondition` or `Script`: bare names are resolved and types
    /// checked once every key of the tree is bound, then the result is put in place.
    Script {
        node: NodeId,
        field: String,
        scope: usize,
        prog: Program,
        site: ScriptSite,
    },
}

/// Where a resolved script goes.
#[derive(Clone, Copy)]
enum ScriptSite {
    Guard(usize, GuardKind),
    /// `Check` and `ScriptCondition`.
    Condition,
    /// A Precondition's `if`.
    Precondition,
    Script,
}

struct Builder<'a> {
    reg: &'a Registry,
    lib: &'a TreeLibrary,
    tree: Tree,
    errors: Vec<BuildError>,
    warnings: Vec<BuildError>,
    scopes: Vec<Scope>,
    /// The first typed use of each slot: its type, and who fixed it (for conflict messages).
    slot_types: Vec<Option<(ValueType, String)>>,
    stack: Vec<String>,
    deferred: Vec<Deferred>,
    /// The script enums: the registry's and the library's.
    enums: BTreeMap<String, i64>,
    /// Set once [`MAX_NODES`] is reached (reported once).
    too_many_nodes: bool,
    /// Errors and warnings past [`MAX_ERRORS`]: how many, and the first of them.
    more_errors: (usize, Option<BuildError>),
    more_warnings: (usize, Option<BuildError>),
}

impl Builder<'_> {
    fn new_slot(&mut self, scope: usize, key: &str, ty: ValueType) -> SlotId {
        let s = &self.scopes[scope];
        let name = if s.prefix.is_empty() {
            key.to_string()
        } else {
            format!("{}/{key}", s.prefix)
        };
        let root_key = (scope == 0).then_some(key);
        let id = self.tree.blackboard.add(name, ty, root_key);
        self.slot_types.push(None);
        self.scopes[scope].map.insert(key.to_string(), id);
        id
    }

    /// The slot a key names in a scope, created on first use.
    fn lookup(&mut self, scope: usize, key: &str) -> SlotId {
        if let Some(&id) = self.scopes[scope].map.get(key) {
            return id;
        }
        if self.scopes[scope].autoremap
            && let Some(p) = self.scopes[scope].parent
        {
            let id = self.lookup(p, key);
            self.scopes[scope].map.insert(key.to_string(), id);
            return id;
        }
        self.new_slot(scope, key, ValueType::Any)
    }

    /// Fixes a slot's type, or reports who fixed it differently.
    fn unify(&mut self, slot: SlotId, ty: ValueType, who: String) -> Result<(), String> {
        if ty == ValueType::Any {
            return Ok(());
        }
        match &self.slot_types[slot.0 as usize] {
            None => {
                self.slot_types[slot.0 as usize] = Some((ty, who));
                self.tree.blackboard.set_type(slot, ty);
                Ok(())
            }
            Some((t, _)) if *t == ty => Ok(()),
            Some((t, first)) => Err(format!(
                "`{{{}}}` is used as {ty} here, but as {t} by {first}",
                self.tree.blackboard.entry_name(slot)
            )),
        }
    }

    /// The main tree's declared ports are its inputs: a literal default initialises the root
    /// entry (`--set` overrides it), and the declared type fixes the entry's type.
    fn main_tree_ports(&mut self, main: &TreeDef) {
        for spec in main.ports.as_deref().unwrap_or(&[]) {
            let slot = self.new_slot(0, &spec.name, spec.ty);
            let who = format!(
                "the declaration of port `{}` of tree `{}`",
                spec.name, main.name
            );
            let _ = self.unify(slot, spec.ty, who);
            if let PortDefault::Literal(l) = &spec.default
                && let Ok(v) = Value::from_literal(l, spec.ty)
            {
                self.tree.blackboard.set_initial(slot, v);
            }
        }
    }

    fn build_node(
        &mut self,
        def: &NodeDef,
        scope: usize,
        path: String,
        parent: Option<NodeId>,
        depth: u32,
    ) -> Option<NodeId> {
        let Some(kind) = self.reg.get(&def.kind).cloned() else {
            if self.errors_full() {
                // Only counted: skip the did-you-mean search.
                self.err(
                    def,
                    &path,
                    None,
                    format!("unknown node kind `{}`", def.kind),
                    None,
                );
                return None;
            }
            let help = did_you_mean(&def.kind, self.reg.names())
                .map(|s| format!("did you mean `{s}`?"))
                .or_else(|| Some("`bt-run --list-kinds` lists every node kind".into()));
            self.err(
                def,
                &path,
                None,
                format!("unknown node kind `{}`", def.kind),
                help,
            );
            return None;
        };
        if self.tree.nodes.len() >= MAX_NODES {
            if !self.too_many_nodes {
                self.too_many_nodes = true;
                self.err(
                    def,
                    &path,
                    None,
                    format!("the tree has more than {MAX_NODES} nodes once its subtrees are instantiated"),
                    Some("a subtree used many times by subtrees used many times multiplies; share it less".into()),
                );
            }
            return None;
        }
        let id = NodeId(self.tree.nodes.len() as u32);
        let taxonomy = def
            .taxonomy
            .clone()
            .unwrap_or_else(|| kind.meta.taxonomy.clone());
        self.tree.info.push(NodeInfo {
            path: path.clone(),
            name: def.name.clone(),
            kind: kind.name.clone(),
            category: kind.category,
            description: def.description.clone(),
            taxonomy,
            control_mode: kind.meta.control_mode.clone(),
            source: def.source,
            parent,
            depth,
            children: Vec::new(),
            ports: Vec::new(),
            arm: None,
        });
        self.tree.specs.push(kind.ports.clone());
        self.tree.nodes.push(Node {
            state: NodeState::AlwaysSuccess,
            status: Status::Idle,
            first_child: 0,
            n_children: 0,
            first_port: self.tree.bindings.len() as u32,
            n_ports: kind.ports.len() as u32,
            guards: None,
            may_run: false,
            ticks: 0,
            halts: 0,
        });

        let is_subtree = matches!(kind.imp, KindImpl::Builtin(Builtin::SubTree));
        if !is_subtree && !kind.children.accepts(def.children.len()) {
            let (field, verb) = if kind.category == NodeCategory::Decorator {
                ("child", "takes")
            } else {
                ("children", "takes")
            };
            self.err(
                def,
                &path,
                Some(field),
                format!(
                    "`{}` {verb} {}, but has {}",
                    kind.name,
                    kind.children.describe(),
                    def.children.len()
                ),
                Some(match kind.category {
                    NodeCategory::Decorator => "write its child under `child:`".into(),
                    NodeCategory::Control => "list them under `children:`".into(),
                    _ => "a leaf has no children".into(),
                }),
            );
        }

        self.bind_ports(id, def, &kind, scope, is_subtree);
        self.bind_guards(id, def, scope);

        // Kind-specific state, and the children.
        let mut child_ids = Vec::with_capacity(def.children.len());
        let mut may_run;
        match &kind.imp {
            KindImpl::Builtin(Builtin::SubTree) => {
                may_run = false;
                if let Some(c) = self.instantiate_subtree(id, def, scope, &path, depth) {
                    may_run = self.tree.nodes[c.index()].may_run;
                    child_ids.push(c);
                }
                self.tree.nodes[id.index()].state = NodeState::SubTree;
            }
            KindImpl::Builtin(b) => {
                self.tree.nodes[id.index()].state = self.builtin_state(id, *b, def, scope);
                let paths = self.child_paths(def, &path);
                for (c, p) in def.children.iter().zip(paths) {
                    if let Some(cid) = self.build_node(c, scope, p, Some(id), depth + 1) {
                        child_ids.push(cid);
                    }
                }
                let any_child_runs = child_ids.iter().any(|c| self.tree.nodes[c.index()].may_run);
                may_run = match b {
                    Builtin::AlwaysSuccess
                    | Builtin::AlwaysFailure
                    | Builtin::SetBlackboard
                    | Builtin::UnsetBlackboard
                    | Builtin::WasEntryUpdated
                    | Builtin::Check
                    | Builtin::Script
                    | Builtin::ScriptCondition => false,
                    Builtin::Sleep
                    | Builtin::Repeat
                    | Builtin::RetryUntilSuccessful
                    | Builtin::KeepRunningUntilFailure
                    | Builtin::Delay
                    | Builtin::SequenceWithMemory
                    | Builtin::AsyncSequence
                    | Builtin::AsyncFallback
                    | Builtin::LoopInt
                    | Builtin::LoopBool
                    | Builtin::LoopDouble
                    | Builtin::LoopString
                    | Builtin::WaitValueUpdate => true,
                    Builtin::Scripted => match &self.tree.nodes[id.index()].state {
                        NodeState::Scripted { statuses, .. } => statuses.contains(&Status::Running),
                        _ => true,
                    },
                    _ => any_child_runs,
                };
                if matches!(b, Builtin::ReactiveSequence | Builtin::ReactiveFallback) {
                    self.warn_reactive_restarts(def, &path, &kind.name, &child_ids);
                }
            }
            KindImpl::Leaf(factory) => {
                may_run = kind.category != NodeCategory::Condition;
                let n = &self.tree.nodes[id.index()];
                let bindings = &self.tree.bindings[n.first_port as usize..];
                let cfg = LeafConfig {
                    path: &path,
                    specs: &kind.ports,
                    bindings: &bindings[..kind.ports.len().min(bindings.len())],
                    raw: &def.ports,
                };
                match factory.create(&cfg) {
                    Ok(leaf) => {
                        let idx = self.tree.leaves.len() as u32;
                        self.tree.leaves.push(leaf);
                        self.tree.nodes[id.index()].state = NodeState::Leaf { idx };
                    }
                    Err(e) => self.err(
                        def,
                        &path,
                        None,
                        format!("`{}` refused its configuration: {e}", kind.name),
                        None,
                    ),
                }
            }
        }
        let first_child = self.tree.child_ids.len() as u32;
        self.tree.child_ids.extend(&child_ids);
        let node = &mut self.tree.nodes[id.index()];
        node.first_child = first_child;
        node.n_children = child_ids.len() as u32;
        node.may_run = may_run;
        self.tree.info[id.index()].children = child_ids;
        Some(id)
    }

    /// Whether ticking this subtree from idle always starts an action leaf, whatever the
    /// blackboard says: no guard, condition or branch can decide it first. Such an earlier child
    /// of a reactive node preempts a later running child on every tick.
    fn always_starts_action(&self, id: NodeId) -> bool {
        let n = &self.tree.nodes[id.index()];
        if n.guards.is_some_and(|g| self.tree.guards[g as usize].pre) {
            return false;
        }
        if n.n_children == 0 {
            return n.may_run;
        }
        let first = self.tree.info[id.index()].children[0];
        match n.state {
            NodeState::Sequence { .. }
            | NodeState::SequenceWithMemory { .. }
            | NodeState::AsyncSequence { .. }
            | NodeState::Fallback { .. }
            | NodeState::AsyncFallback { .. }
            | NodeState::ReactiveSequence { .. }
            | NodeState::ReactiveFallback { .. }
            | NodeState::Parallel { .. }
            | NodeState::ParallelAll { .. }
            | NodeState::IfThenElse { .. }
            | NodeState::WhileDoElse
            | NodeState::TryCatch { .. }
            | NodeState::Inverter
            | NodeState::ForceSuccess
            | NodeState::ForceFailure
            | NodeState::SubTree
            | NodeState::Repeat { .. }
            | NodeState::Retry { .. }
            | NodeState::KeepRunningUntilFailure
            | NodeState::Timeout { .. } => self.always_starts_action(first),
            _ => false,
        }
    }

    /// Warns about a reactive node whose earlier child starts an action on every tick while a
    /// later child can run: the later child would be halted and restarted each tick.
    fn warn_reactive_restarts(&mut self, def: &NodeDef, path: &str, kind: &str, kids: &[NodeId]) {
        let Some(last_runner) = kids
            .iter()
            .rposition(|c| self.tree.nodes[c.index()].may_run)
        else {
            return;
        };
        let Some(eager) = kids[..last_runner]
            .iter()
            .find(|c| self.always_starts_action(**c))
        else {
            return;
        };
        let message = format!(
            "`{kind}`: `{}` starts an action on every tick, so `{}` is halted and restarted \
             each tick and can never finish",
            self.tree.info[eager.index()].path,
            self.tree.info[kids[last_runner].index()].path,
        );
        self.push_warning(BuildError {
            source: def.source,
            field: None,
            at_key: false,
            path: path.to_string(),
            message,
            help: Some(
                "put a condition in front of that action (`Fallback: [condition, action]`), \
                 guard it with `success_if`/`skip_if`, or use Sequence"
                    .into(),
            ),
            text_span: None,
        });
    }

    /// Children's paths: names (or kinds), with `#i` added where siblings would collide.
    /// Linear in the number of children (one count per distinct segment).
    fn child_paths(&mut self, def: &NodeDef, path: &str) -> Vec<String> {
        let segs: Vec<String> = def.children.iter().map(segment).collect();
        // Per segment: how many siblings have it, and the first one's index.
        let mut seen: HashMap<&str, (usize, usize)> = HashMap::with_capacity(segs.len());
        for (i, s) in segs.iter().enumerate() {
            seen.entry(s.as_str()).or_insert((0, i)).0 += 1;
        }
        let mut out = Vec::with_capacity(segs.len());
        for (i, s) in segs.iter().enumerate() {
            let (count, first) = seen[s.as_str()];
            let dup = count > 1;
            if dup
                && def.children[i].name.is_some()
                && first != i
                && def.children[first].name.is_some()
            {
                self.err(
                    &def.children[i],
                    &format!("{path}/{s}"),
                    Some("name"),
                    format!("two children of `{path}` are both named `{s}`"),
                    Some("node names must be unique among siblings, so that paths are".into()),
                );
            }
            out.push(if dup {
                format!("{path}/{s}#{i}")
            } else {
                format!("{path}/{s}")
            });
        }
        out
    }
}

fn literal_text(l: &Literal) -> String {
    match l {
        Literal::Str(s) => s.clone(),
        Literal::Int(i) => i.to_string(),
        Literal::Float(f) => f.to_string(),
        Literal::Bool(b) => b.to_string(),
        Literal::Null => "null".into(),
        Literal::List(items) => format!(
            "[{}]",
            items
                .iter()
                .map(literal_text)
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Literal::Map(m) => format!(
            "{{{}}}",
            m.iter()
                .map(|(k, v)| format!("{k}: {}", literal_text(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

#[cfg(test)]
mod tests;
