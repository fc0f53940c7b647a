//! From definitions to a flat, type-checked [`Tree`].
//!
//! Every user mistake found here is a [`BuildError`] naming the node's path and its source, and
//! saying what would be valid. The build collects as many errors as it can in one pass.

mod bind;
mod scripts;
mod state;
mod subtree;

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

/// The most errors (and, separately, warnings) a build reports; past it, the rest are counted
/// and summed up in one last message, so a file with 400,000 mistakes is refused quickly.
pub const MAX_ERRORS: usize = 50;

/// A mistake in a tree definition.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildError {
    /// The node (or tree) definition the error is about.
    pub source: SourceRef,
    /// The port or field of that node, when the error is about one.
    pub field: Option<String>,
    /// The error is about the field's name (a misspelt port), not its value: locate its key.
    pub at_key: bool,
    /// The node's path in the tree being built (empty for tree-level errors).
    pub path: String,
    pub message: String,
    /// What would be valid, or "did you mean".
    pub help: Option<String>,
    /// The bytes of the field's text (a script) the error is about, for a precise caret.
    pub text_span: Option<std::ops::Range<usize>>,
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if !self.path.is_empty() {
            write!(f, "{}: ", self.path)?;
        }
        f.write_str(&self.message)?;
        if let Some(h) = &self.help {
            write!(f, " ({h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for BuildError {}

/// A built tree plus the things worth telling the author that are not errors.
#[derive(Debug)]
pub struct BuildOutput {
    pub tree: Tree,
    pub warnings: Vec<BuildError>,
}

/// Suggests the closest candidate for a misspelt name.
pub fn did_you_mean<'c>(
    word: &str,
    candidates: impl IntoIterator<Item = &'c str>,
) -> Option<String> {
    let lower = word.to_ascii_lowercase();
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        if c.to_ascii_lowercase() == lower {
            return Some(c.to_string());
        }
        let score = strsim::normalized_damerau_levenshtein(&lower, &c.to_ascii_lowercase());
        let prefix = c.to_ascii_lowercase().starts_with(&lower) && lower.len() >= 3;
        let score = if prefix { score.max(0.75) } else { score };
        if score >= 0.6 && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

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
    fn err(
        &mut self,
        def: &NodeDef,
        path: &str,
        field: Option<&str>,
        message: String,
        help: Option<String>,
    ) {
        self.push_error(BuildError {
            source: def.source,
            field: field.map(str::to_string),
            at_key: false,
            path: path.to_string(),
            message,
            help,
            text_span: None,
        });
    }

    /// An error about a field's name (a misspelt port): located at its key.
    fn err_key(&mut self, def: &NodeDef, path: &str, field: &str, message: String, help: String) {
        self.push_error(BuildError {
            source: def.source,
            field: Some(field.to_string()),
            at_key: true,
            path: path.to_string(),
            message,
            help: Some(help),
            text_span: None,
        });
    }

    /// Whether [`MAX_ERRORS`] errors are already reported (later ones are only counted).
    fn errors_full(&self) -> bool {
        self.errors.len() >= MAX_ERRORS
    }

    fn push_error(&mut self, e: BuildError) {
        if self.errors_full() {
            self.more_errors.0 += 1;
            self.more_errors.1.get_or_insert(e);
        } else {
            self.errors.push(e);
        }
    }

    fn push_warning(&mut self, w: BuildError) {
        if self.warnings.len() >= MAX_ERRORS {
            self.more_warnings.0 += 1;
            self.more_warnings.1.get_or_insert(w);
        } else {
            self.warnings.push(w);
        }
    }

    /// Appends the "N more" summaries, located at the first message left out.
    fn summarise_overflow(&mut self) {
        for (list, (n, first), what) in [
            (
                &mut self.errors,
                std::mem::take(&mut self.more_errors),
                "error",
            ),
            (
                &mut self.warnings,
                std::mem::take(&mut self.more_warnings),
                "warning",
            ),
        ] {
            if let Some(first) = first {
                list.push(BuildError {
                    source: first.source,
                    field: first.field,
                    at_key: false,
                    path: first.path,
                    message: format!(
                        "{n} more {what}{} not shown (the first {MAX_ERRORS} are listed; the next one is here)",
                        if n == 1 { "" } else { "s" }
                    ),
                    help: Some(format!("fix these and load again; the first left out was: {}", first.message)),
                    text_span: None,
                });
            }
        }
    }

    fn node_err(&mut self, id: NodeId, field: Option<&str>, message: String, help: Option<String>) {
        let info = &self.tree.info[id.index()];
        let e = BuildError {
            source: info.source,
            field: field.map(str::to_string),
            at_key: false,
            path: info.path.clone(),
            message,
            help,
            text_span: None,
        };
        self.push_error(e);
    }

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
                    | Builtin::Check
                    | Builtin::Script
                    | Builtin::ScriptCondition => false,
                    Builtin::Sleep
                    | Builtin::Repeat
                    | Builtin::RetryUntilSuccessful
                    | Builtin::KeepRunningUntilFailure
                    | Builtin::Delay
                    | Builtin::SequenceWithMemory => true,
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
        if n.guards.is_some() {
            return false;
        }
        if n.n_children == 0 {
            return n.may_run;
        }
        let first = self.tree.info[id.index()].children[0];
        match n.state {
            NodeState::Sequence { .. }
            | NodeState::SequenceWithMemory { .. }
            | NodeState::Fallback { .. }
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
mod tests {
    use super::*;
    use crate::def::{NodeDef, TreeDef, TreeLibrary};

    fn lib(root: NodeDef) -> TreeLibrary {
        TreeLibrary {
            trees: vec![TreeDef {
                name: "Main".into(),
                ports: None,
                root,
                source: SourceRef::default(),
            }],
            main: "Main".into(),
            enums: Vec::new(),
        }
    }

    /// Sibling paths were computed with a count over all siblings per child (quadratic: a flat
    /// list of 400k leaves took minutes). 99,999 unnamed siblings share one segment.
    #[test]
    fn a_flat_list_of_many_leaves_builds_in_linear_time() {
        let n = MAX_NODES - 1;
        let root = NodeDef::new("Sequence").children((0..n).map(|_| NodeDef::new("AlwaysSuccess")));
        let reg = Registry::with_builtins();
        let t = std::time::Instant::now();
        let out = build(&reg, &lib(root)).expect("builds");
        assert_eq!(out.tree.len(), MAX_NODES);
        assert_eq!(
            out.tree.info[n].path,
            format!("Sequence/AlwaysSuccess#{}", n - 1)
        );
        // Quadratic, this is ~10^10 string comparisons: far beyond the bound even optimised.
        assert!(t.elapsed().as_secs() < 20, "took {:?}", t.elapsed());
    }

    /// A leaf with constrained ports that reads `speed` and fails with the read's error.
    fn constrained_registry() -> Registry {
        use crate::leaf::{Leaf, LeafContext};
        use crate::ports::{PortConstraints, PortSpec};
        struct Reader;
        impl Leaf for Reader {
            fn tick(&mut self, ctx: &mut LeafContext<'_>) -> Status {
                match ctx.input_f64("speed") {
                    Ok(_) => Status::Success,
                    Err(e) => {
                        ctx.error(&e.to_string());
                        Status::Failure
                    }
                }
            }
        }
        let mut reg = Registry::with_builtins();
        reg.register_leaf(
            crate::registry::LeafKindDecl {
                name: "Move".into(),
                category: NodeCategory::Action,
                ports: vec![
                    PortSpec::input("speed", ValueType::FLOAT)
                        .default(Literal::Float(0.002))
                        .constraints(PortConstraints::default().positive().max(0.01)),
                    PortSpec::input("arm", ValueType::STRING)
                        .default(Literal::Str("left".into()))
                        .constraints(PortConstraints::default().one_of(&["left", "right"])),
                    PortSpec::input("axis", ValueType::VEC3)
                        .optional()
                        .constraints(PortConstraints::default().non_zero()),
                ],
                doc: String::new(),
                meta: Default::default(),
            },
            Arc::new(|_: &LeafConfig<'_>| Ok(Box::new(Reader) as Box<dyn crate::leaf::Leaf>)),
        )
        .unwrap();
        reg
    }

    #[test]
    fn literals_outside_their_constraints_are_load_errors_at_the_value() {
        let reg = constrained_registry();
        let f = |x: f64| Literal::Float(x);
        let root = NodeDef::new("Sequence").children([
            NodeDef::new("Move").named("a").port("speed", f(1e308)),
            NodeDef::new("Move")
                .named("b")
                .port("arm", Literal::Str("middle".into())),
            NodeDef::new("Move")
                .named("c")
                .port("axis", Literal::List(vec![f(0.0), f(0.0), f(0.0)])),
            NodeDef::new("Move").named("d").port("speed", f(0.005)),
        ]);
        let errs = build(&reg, &lib(root)).unwrap_err();
        assert_eq!(errs.len(), 3, "{errs:?}");
        let at = |i: usize| {
            (
                errs[i].path.as_str(),
                errs[i].field.as_deref(),
                errs[i].at_key,
            )
        };
        assert_eq!(at(0), ("Sequence/a", Some("speed"), false));
        assert_eq!(
            errs[0].message,
            "port `speed` (float) must be in (0, 0.01], found 1e308"
        );
        assert_eq!(at(1), ("Sequence/b", Some("arm"), false));
        assert!(
            errs[1]
                .message
                .contains("must be one of `left`, `right`, found `middle`"),
            "{errs:?}"
        );
        assert_eq!(at(2), ("Sequence/c", Some("axis"), false));
        assert!(
            errs[2].message.contains("must be a non-zero vector"),
            "{errs:?}"
        );
    }

    #[test]
    fn a_blackboard_value_outside_the_constraints_fails_the_read_naming_port_and_constraint() {
        let reg = constrained_registry();
        let root = NodeDef::new("Move").port("speed", Literal::Str("{v}".into()));
        let mut out = build(&reg, &lib(root)).expect("builds").tree;
        out.blackboard_mut()
            .set_root("v", Value::Float(0.5))
            .unwrap();
        let mut rec = crate::event::Recorder::default();
        assert_eq!(out.tick(Duration::ZERO, &mut rec), Status::Failure);
        let logs: Vec<String> = rec
            .events
            .iter()
            .filter_map(|e| match &e.kind {
                crate::event::RecordedKind::Log { message, .. } => Some(message.clone()),
                _ => None,
            })
            .collect();
        assert_eq!(
            logs,
            ["port `speed` must be in (0, 0.01], found 0.5 (read from blackboard entry `v`)"]
        );
        out.blackboard_mut()
            .set_root("v", Value::Float(0.01))
            .unwrap();
        assert_eq!(out.tick(Duration::ZERO, &mut rec), Status::Success);
    }

    #[test]
    fn a_default_outside_the_constraints_is_refused_at_registration() {
        use crate::ports::{PortConstraints, PortSpec};
        let mut reg = Registry::with_builtins();
        let r = reg.register_leaf(
            crate::registry::LeafKindDecl {
                name: "Bad".into(),
                category: NodeCategory::Action,
                ports: vec![
                    PortSpec::input("speed", ValueType::FLOAT)
                        .default(Literal::Float(-1.0))
                        .constraints(PortConstraints::default().positive()),
                ],
                doc: String::new(),
                meta: Default::default(),
            },
            Arc::new(|_: &LeafConfig<'_>| Err::<Box<dyn crate::leaf::Leaf>, _>("unused".into())),
        );
        let e = r.unwrap_err().to_string();
        assert!(e.contains("its default must be > 0, found -1"), "{e}");
    }

    #[test]
    fn duplicate_sibling_names_are_still_found() {
        let root = NodeDef::new("Sequence").children([
            NodeDef::new("AlwaysSuccess").named("a"),
            NodeDef::new("AlwaysFailure").named("b"),
            NodeDef::new("AlwaysFailure").named("a"),
        ]);
        let errs = build(&Registry::with_builtins(), &lib(root)).unwrap_err();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].message.contains("both named `a`"), "{errs:?}");
        assert_eq!(errs[0].path, "Sequence/a");
    }

    #[test]
    fn errors_stop_after_max_errors_and_say_how_many_more() {
        let n = 400;
        let root = NodeDef::new("Sequence")
            .children((0..n).map(|i| NodeDef::new("AlwaysSucess").named(&format!("l{i}"))));
        let errs = build(&Registry::with_builtins(), &lib(root)).unwrap_err();
        assert_eq!(errs.len(), MAX_ERRORS + 1, "{errs:?}");
        assert!(
            errs[0]
                .help
                .as_deref()
                .unwrap_or("")
                .contains("AlwaysSuccess")
        );
        let last = &errs[MAX_ERRORS];
        assert!(
            last.message
                .starts_with(&format!("{} more errors not shown", n - MAX_ERRORS)),
            "{last:?}"
        );
        assert_eq!(last.path, format!("Sequence/l{MAX_ERRORS}"));
    }
}
