//! The flattened tree and its tick.
//!
//! Nodes live in one arena in pre-order; children are ranges of an index array. Port values are
//! bound at load. A tick whose leaves are synchronous built-ins does not allocate.

mod actions;
mod controls;
mod decorators;
mod hooks;

use controls::SeqKind;
pub(crate) use decorators::parse_else;

use crate::blackboard::Blackboard;
use crate::def::SourceRef;
use crate::event::{Event, EventKind, EventMask, EventSink, Level};
use crate::expr::{Condition, Script};
use crate::leaf::{Leaf, LeafContext};
use crate::ports::{PortBinding, PortSpec};
use crate::registry::{Builtin, NodeCategory};
use crate::status::Status;
use crate::value::Value;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::time::Duration;

/// A node's index in the tree arena (pre-order: the root is 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

impl NodeId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Descriptive data about a node, for loggers and tools.
#[derive(Debug, Clone)]
pub struct NodeInfo {
    /// Unique in the tree: names (or kinds) from the root, joined by `/`.
    pub path: String,
    pub name: Option<String>,
    pub kind: String,
    pub category: NodeCategory,
    pub description: Option<String>,
    /// Taxonomy numbers: the node's own, else its kind's.
    pub taxonomy: Vec<u32>,
    pub control_mode: Option<String>,
    pub source: SourceRef,
    pub parent: Option<NodeId>,
    pub depth: u32,
    pub children: Vec<NodeId>,
    /// Port values as bound, for display (`{key}` or the literal).
    pub ports: Vec<(String, String)>,
    /// The arm the leaf drives: the value of the port its kind declares `names_arm`, as written
    /// or defaulted (a literal, or `{key}`); `None` if the kind declares none or it is unset.
    pub arm: Option<String>,
}

/// A node's guards (checked before its tick) and post-condition scripts (run after it).
#[derive(Debug, Clone, Default)]
pub(crate) struct Guards {
    pub failure_if: Option<Condition>,
    pub success_if: Option<Condition>,
    pub skip_if: Option<Condition>,
    pub while_: Option<Condition>,
    pub on_success: Option<Script>,
    pub on_failure: Option<Script>,
    pub post: Option<Script>,
    pub on_halted: Option<Script>,
    /// Whether any guard was written (known before the conditions are resolved).
    pub pre: bool,
}

/// Per-kind run-time state.
#[derive(Debug, Clone)]
pub(crate) enum NodeState {
    Sequence {
        idx: u32,
        skipped: u32,
    },
    ReactiveSequence {
        running: Option<u32>,
    },
    SequenceWithMemory {
        idx: u32,
        skipped: u32,
    },
    AsyncSequence {
        idx: u32,
        skipped: u32,
    },
    Fallback {
        idx: u32,
        skipped: u32,
    },
    AsyncFallback {
        idx: u32,
        skipped: u32,
    },
    ReactiveFallback {
        running: Option<u32>,
    },
    Parallel {
        successes: u32,
        failures: u32,
    },
    ParallelAll {
        failures: u32,
    },
    IfThenElse {
        branch: u32,
    },
    WhileDoElse,
    Switch {
        cases: Arc<[Value]>,
        running: Option<u32>,
    },
    TryCatch {
        idx: u32,
        skipped: u32,
        in_catch: bool,
    },
    Inverter,
    ForceSuccess,
    ForceFailure,
    Repeat {
        count: i64,
    },
    Retry {
        count: i64,
    },
    KeepRunningUntilFailure,
    Timeout {
        started: Option<Duration>,
    },
    Delay {
        started: Option<Duration>,
    },
    RunOnce {
        done: Option<Status>,
    },
    /// LoopInt, LoopBool, LoopDouble, LoopString: `next` is the position in a literal queue;
    /// `running` the child is running, so no element is popped.
    Loop {
        next: u32,
        running: bool,
    },
    /// `running`: the child started, so the condition is not evaluated again until it ends.
    Precondition {
        cond: Condition,
        running: bool,
    },
    SubTree,
    AlwaysSuccess,
    AlwaysFailure,
    Sleep {
        started: Option<Duration>,
    },
    SetBlackboard,
    UnsetBlackboard,
    /// `seen`: the entry's sequence id when this node last looked (kept across runs and halts,
    /// as BT.CPP's `sequence_id_`).
    WasEntryUpdated {
        seen: u64,
    },
    /// SkipUnlessUpdated (`if_not` Skipped) and WaitValueUpdate (Running).
    EntryUpdated {
        seen: u64,
        running: bool,
        if_not: Status,
    },
    /// `Check` and `ScriptCondition`.
    Check {
        cond: Condition,
    },
    Script {
        script: Script,
    },
    Scripted {
        statuses: Arc<[Status]>,
        next: u32,
    },
    Leaf {
        idx: u32,
    },
}

impl NodeState {
    pub(crate) fn initial(b: Builtin) -> NodeState {
        use Builtin as B;
        match b {
            B::Sequence => NodeState::Sequence { idx: 0, skipped: 0 },
            B::ReactiveSequence => NodeState::ReactiveSequence { running: None },
            B::SequenceWithMemory => NodeState::SequenceWithMemory { idx: 0, skipped: 0 },
            B::AsyncSequence => NodeState::AsyncSequence { idx: 0, skipped: 0 },
            B::Fallback => NodeState::Fallback { idx: 0, skipped: 0 },
            B::AsyncFallback => NodeState::AsyncFallback { idx: 0, skipped: 0 },
            B::LoopInt | B::LoopBool | B::LoopDouble | B::LoopString => NodeState::Loop {
                next: 0,
                running: false,
            },
            B::Precondition => NodeState::Precondition {
                cond: Condition::always_true(),
                running: false,
            },
            B::ReactiveFallback => NodeState::ReactiveFallback { running: None },
            B::Parallel => NodeState::Parallel {
                successes: 0,
                failures: 0,
            },
            B::ParallelAll => NodeState::ParallelAll { failures: 0 },
            B::IfThenElse => NodeState::IfThenElse { branch: 0 },
            B::WhileDoElse => NodeState::WhileDoElse,
            B::Switch => NodeState::Switch {
                cases: Arc::from(Vec::new()),
                running: None,
            },
            B::TryCatch => NodeState::TryCatch {
                idx: 0,
                skipped: 0,
                in_catch: false,
            },
            B::Inverter => NodeState::Inverter,
            B::ForceSuccess => NodeState::ForceSuccess,
            B::ForceFailure => NodeState::ForceFailure,
            B::Repeat => NodeState::Repeat { count: 0 },
            B::RetryUntilSuccessful => NodeState::Retry { count: 0 },
            B::KeepRunningUntilFailure => NodeState::KeepRunningUntilFailure,
            B::Timeout => NodeState::Timeout { started: None },
            B::Delay => NodeState::Delay { started: None },
            B::RunOnce => NodeState::RunOnce { done: None },
            B::SubTree => NodeState::SubTree,
            B::AlwaysSuccess => NodeState::AlwaysSuccess,
            B::AlwaysFailure => NodeState::AlwaysFailure,
            B::Sleep => NodeState::Sleep { started: None },
            B::SetBlackboard => NodeState::SetBlackboard,
            B::UnsetBlackboard => NodeState::UnsetBlackboard,
            B::WasEntryUpdated => NodeState::WasEntryUpdated { seen: 0 },
            B::SkipUnlessUpdated | B::WaitValueUpdate => NodeState::EntryUpdated {
                seen: 0,
                running: false,
                if_not: if b == B::WaitValueUpdate {
                    Status::Running
                } else {
                    Status::Skipped
                },
            },
            B::Check | B::ScriptCondition => NodeState::Check {
                cond: Condition::always_true(),
            },
            B::Script => NodeState::Script {
                script: Script::empty(),
            },
            B::Scripted => NodeState::Scripted {
                statuses: Arc::from(vec![Status::Success]),
                next: 0,
            },
        }
    }
}

#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub state: NodeState,
    pub status: Status,
    pub first_child: u32,
    pub n_children: u32,
    pub first_port: u32,
    pub n_ports: u32,
    pub guards: Option<u32>,
    /// Whether this subtree can ever return Running (a condition-only subtree cannot).
    pub may_run: bool,
    pub ticks: u64,
    pub halts: u64,
}

/// Tick and halt counts of one node since load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NodeCounters {
    pub ticks: u64,
    pub halts: u64,
}

/// A loaded, validated tree, ready to tick.
pub struct Tree {
    pub(crate) nodes: Vec<Node>,
    pub(crate) child_ids: Vec<NodeId>,
    pub(crate) bindings: Vec<PortBinding>,
    pub(crate) specs: Vec<Arc<[PortSpec]>>,
    pub(crate) leaves: Vec<Box<dyn Leaf>>,
    pub(crate) guards: Vec<Guards>,
    pub(crate) blackboard: Blackboard,
    pub(crate) info: Vec<NodeInfo>,
    pub(crate) tick_count: u64,
    pub(crate) last_now: Duration,
    /// Running children of reactive nodes that must be halted if an action starts elsewhere
    /// (the #1031 fix). Reserved at load to the number of reactive nodes, so it never allocates.
    pub(crate) preempt: Vec<NodeId>,
}

impl std::fmt::Debug for Tree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tree")
            .field("nodes", &self.nodes.len())
            .field("tick_count", &self.tick_count)
            .finish()
    }
}

impl Tree {
    pub const ROOT: NodeId = NodeId(0);

    /// Ticks the root exactly once at clock reading `now`, and returns its status.
    ///
    /// When the root finishes, it is reset, so the next tick starts the tree again.
    pub fn tick(&mut self, now: Duration, sink: &mut dyn EventSink) -> Status {
        self.tick_count += 1;
        self.last_now = now;
        let mut ex = self.exec(now, sink);
        let status = ex.tick(Tree::ROOT);
        if status.is_completed() {
            ex.reset(Tree::ROOT);
        }
        status
    }

    /// Halts the whole tree (for a stop request, or the end of `--max-ticks`). The halt is a
    /// pass of its own: its events carry the next tick number, not the last tick's, so a log
    /// tells the stop's halts from what the last tick did.
    pub fn halt(&mut self, now: Duration, sink: &mut dyn EventSink) {
        self.tick_count += 1;
        let mut ex = self.exec(now, sink);
        ex.halt_child(Tree::ROOT);
    }

    fn exec<'t>(&'t mut self, now: Duration, sink: &'t mut dyn EventSink) -> Exec<'t> {
        let mask = sink.mask();
        Exec {
            nodes: &mut self.nodes,
            child_ids: &self.child_ids,
            bindings: &self.bindings,
            specs: &self.specs,
            leaves: &mut self.leaves,
            guards: &self.guards,
            bb: &mut self.blackboard,
            info: &self.info,
            preempt: &mut self.preempt,
            sink,
            mask,
            now,
            tick: self.tick_count,
        }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn info(&self, id: NodeId) -> &NodeInfo {
        &self.info[id.index()]
    }

    pub fn nodes(&self) -> impl Iterator<Item = (NodeId, &NodeInfo)> {
        self.info
            .iter()
            .enumerate()
            .map(|(i, n)| (NodeId(i as u32), n))
    }

    pub fn find(&self, path: &str) -> Option<NodeId> {
        self.info
            .iter()
            .position(|n| n.path == path)
            .map(|i| NodeId(i as u32))
    }

    pub fn status(&self, id: NodeId) -> Status {
        self.nodes[id.index()].status
    }

    pub fn counters(&self, id: NodeId) -> NodeCounters {
        let n = &self.nodes[id.index()];
        NodeCounters {
            ticks: n.ticks,
            halts: n.halts,
        }
    }

    pub fn tick_count(&self) -> u64 {
        self.tick_count
    }

    pub fn blackboard(&self) -> &Blackboard {
        &self.blackboard
    }

    pub fn blackboard_mut(&mut self) -> &mut Blackboard {
        &mut self.blackboard
    }
}

/// The borrowed pieces of a tree during one tick.
struct Exec<'t> {
    nodes: &'t mut [Node],
    child_ids: &'t [NodeId],
    bindings: &'t [PortBinding],
    specs: &'t [Arc<[PortSpec]>],
    leaves: &'t mut [Box<dyn Leaf>],
    guards: &'t [Guards],
    bb: &'t mut Blackboard,
    info: &'t [NodeInfo],
    preempt: &'t mut Vec<NodeId>,
    sink: &'t mut dyn EventSink,
    mask: EventMask,
    now: Duration,
    tick: u64,
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> &str {
    if let Some(s) = p.downcast_ref::<&str>() {
        s
    } else if let Some(s) = p.downcast_ref::<String>() {
        s
    } else {
        "(no message)"
    }
}

impl Exec<'_> {
    #[inline]
    fn emit(&mut self, id: NodeId, kind: EventKind<'_>) {
        self.sink.on_event(&Event {
            tick: self.tick,
            time: self.now,
            node: id,
            path: &self.info[id.index()].path,
            kind,
        });
    }

    fn log(&mut self, id: NodeId, level: Level, message: &str) {
        if self.mask.log || level == Level::Error {
            self.emit(id, EventKind::Log { level, message });
        }
    }

    #[inline]
    fn child(&self, id: NodeId, i: u32) -> NodeId {
        let n = &self.nodes[id.index()];
        self.child_ids[(n.first_child + i) as usize]
    }

    #[inline]
    fn n_children(&self, id: NodeId) -> u32 {
        self.nodes[id.index()].n_children
    }

    #[inline]
    fn set_status(&mut self, id: NodeId, to: Status) {
        let from = self.nodes[id.index()].status;
        if from != to {
            self.nodes[id.index()].status = to;
            if self.mask.status {
                self.emit(id, EventKind::Status { from, to });
            }
        }
    }

    fn binding(&self, id: NodeId, port: u32) -> &PortBinding {
        &self.bindings[(self.nodes[id.index()].first_port + port) as usize]
    }

    fn read_port(&self, id: NodeId, port: u32) -> Result<&Value, String> {
        let name = || self.specs[id.index()][port as usize].name.clone();
        match self.binding(id, port) {
            PortBinding::Literal(v) => Ok(v),
            PortBinding::Entry(slot) => self
                .bb
                .read(*slot)
                .map_err(|e| format!("port `{}`: {e}", name())),
            PortBinding::Unset => Err(format!("port `{}` is not set", name())),
        }
    }

    fn int_port(&self, id: NodeId, port: u32) -> Result<i64, String> {
        let v = self.read_port(id, port)?;
        v.as_i64().ok_or_else(|| {
            format!(
                "port `{}` must hold an int, not `{v}`",
                self.specs[id.index()][port as usize].name
            )
        })
    }

    fn bool_port(&self, id: NodeId, port: u32) -> Result<bool, String> {
        let v = self.read_port(id, port)?;
        v.as_bool().ok_or_else(|| {
            format!(
                "port `{}` must hold a bool, not `{v}`",
                self.specs[id.index()][port as usize].name
            )
        })
    }

    /// Reports a run-time error on a node and returns Failure.
    fn fail(&mut self, id: NodeId, message: &str) -> Status {
        self.log(id, Level::Error, message);
        Status::Failure
    }

    /// Ticks one node: guards, then the kind's behaviour, then status bookkeeping.
    fn tick(&mut self, id: NodeId) -> Status {
        let guards = self.nodes[id.index()].guards.map(|g| g as usize);
        if let Some(g) = guards
            && let Some(st) = self.check_guards(id, g)
        {
            // As BT.CPP's executeTick: a status a guard decides runs the post-conditions too.
            let st = self.post_conditions(id, g, st);
            if self.mask.tick {
                self.emit(id, EventKind::Tick(st));
            }
            if st != Status::Skipped {
                self.set_status(id, st);
            }
            return st;
        }
        if !self.preempt.is_empty() && self.starts_action(id) {
            self.preempt_running();
        }
        if self.mask.enter {
            self.emit(id, EventKind::Enter);
        }
        self.nodes[id.index()].ticks += 1;
        let mut st = self.dispatch(id);
        if st == Status::Idle {
            st = self.fail(id, "node returned idle, which is not a valid tick result");
        }
        if let Some(g) = guards {
            st = self.post_conditions(id, g, st);
        }
        if self.mask.tick {
            self.emit(id, EventKind::Tick(st));
        }
        // A skipped node is never left in Skipped: it goes back to Idle.
        self.set_status(
            id,
            if st == Status::Skipped {
                Status::Idle
            } else {
                st
            },
        );
        st
    }

    /// Whether ticking this node now starts an action: an action leaf (not a condition, not a
    /// synchronous-only built-in) that is idle. Guards have already been passed.
    fn starts_action(&self, id: NodeId) -> bool {
        let n = &self.nodes[id.index()];
        n.n_children == 0
            && n.may_run
            && n.status == Status::Idle
            && !matches!(n.state, NodeState::SubTree)
    }

    /// An action is about to start: halt every reactive node's running child that is waiting
    /// to be preempted, innermost first. Popping before halting keeps a halt that ticks (a
    /// TryCatch `catch_on_halt`) from halting the same child twice.
    fn preempt_running(&mut self) {
        while let Some(r) = self.preempt.pop() {
            self.halt_child(r);
        }
    }

    fn dispatch(&mut self, id: NodeId) -> Status {
        match &self.nodes[id.index()].state {
            NodeState::Sequence { .. } => self.sequence(id, SeqKind::Plain),
            NodeState::SequenceWithMemory { .. } => self.sequence(id, SeqKind::Memory),
            NodeState::AsyncSequence { .. } => self.sequence(id, SeqKind::Async),
            NodeState::Fallback { .. } => self.fallback(id, false),
            NodeState::AsyncFallback { .. } => self.fallback(id, true),
            NodeState::Precondition { .. } => self.precondition(id),
            NodeState::Loop { .. } => self.loop_queue(id),
            NodeState::EntryUpdated { .. } => self.entry_updated(id),
            NodeState::ReactiveSequence { .. } => self.reactive(id, true),
            NodeState::ReactiveFallback { .. } => self.reactive(id, false),
            NodeState::Parallel { .. } => self.parallel(id),
            NodeState::ParallelAll { .. } => self.parallel_all(id),
            NodeState::IfThenElse { .. } => self.if_then_else(id),
            NodeState::WhileDoElse => self.while_do_else(id),
            NodeState::Switch { .. } => self.switch(id),
            NodeState::TryCatch { .. } => self.try_catch(id),
            NodeState::Inverter => self.decorate(id, |s| match s {
                Status::Success => Status::Failure,
                Status::Failure => Status::Success,
                s => s,
            }),
            NodeState::ForceSuccess => self.decorate(id, |s| match s {
                Status::Failure => Status::Success,
                s => s,
            }),
            NodeState::ForceFailure => self.decorate(id, |s| match s {
                Status::Success => Status::Failure,
                s => s,
            }),
            NodeState::SubTree => self.decorate(id, |s| s),
            NodeState::Repeat { .. } => self.repeat(id),
            NodeState::Retry { .. } => self.retry(id),
            NodeState::KeepRunningUntilFailure => self.keep_running(id),
            NodeState::Timeout { .. } => self.timeout(id),
            NodeState::Delay { .. } => self.delay(id),
            NodeState::RunOnce { .. } => self.run_once(id),
            NodeState::AlwaysSuccess => Status::Success,
            NodeState::AlwaysFailure => Status::Failure,
            NodeState::Sleep { .. } => self.sleep(id),
            NodeState::SetBlackboard => self.set_blackboard(id),
            NodeState::UnsetBlackboard => self.unset_blackboard(id),
            NodeState::WasEntryUpdated { .. } => self.was_entry_updated(id),
            NodeState::Scripted { .. } => self.scripted(id),
            NodeState::Check { cond } => match cond.evaluate(self.bb) {
                Ok(true) => Status::Success,
                Ok(false) => Status::Failure,
                Err(e) => self.fail(id, &e),
            },
            NodeState::Script { script } => match script.run(self.bb) {
                Ok(()) => Status::Success,
                Err(e) => self.fail(id, &e),
            },
            NodeState::Leaf { idx } => {
                let idx = *idx as usize;
                self.call_leaf(id, idx, false)
            }
        }
    }

    /// Runs a leaf's tick (or halt), turning a panic into Failure plus an error event.
    fn call_leaf(&mut self, id: NodeId, idx: usize, halt: bool) -> Status {
        let n = &self.nodes[id.index()];
        let ports = n.first_port as usize..(n.first_port + n.n_ports) as usize;
        let mut ctx = LeafContext {
            now: self.now,
            tick: self.tick,
            node: id,
            path: &self.info[id.index()].path,
            specs: &self.specs[id.index()],
            bindings: &self.bindings[ports],
            blackboard: self.bb,
            sink: self.sink,
            log_enabled: self.mask.log,
        };
        let leaf = &mut self.leaves[idx];
        let result = catch_unwind(AssertUnwindSafe(|| {
            if halt {
                leaf.halt(&mut ctx);
                Status::Idle
            } else {
                leaf.tick(&mut ctx)
            }
        }));
        let Err(p) = result else {
            return result.unwrap_or(Status::Failure);
        };
        let mut msg = format!(
            "leaf panicked during {}: {}",
            if halt { "halt" } else { "tick" },
            panic_message(&*p)
        );
        // A leaf that panicked mid-tick may have started something: ask it to stop, once.
        if !halt && catch_unwind(AssertUnwindSafe(|| leaf.halt(&mut ctx))).is_err() {
            msg.push_str("; its halt panicked too");
        }
        self.fail(id, &msg)
    }

    /// Halts a running node (children first), then leaves it Idle.
    fn halt(&mut self, id: NodeId) {
        let n = self.n_children(id);
        for i in 0..n {
            let c = self.child(id, i);
            self.halt_child(c);
        }
        self.nodes[id.index()].halts += 1;
        self.reset_state(id);
        if let NodeState::Leaf { idx } = self.nodes[id.index()].state {
            self.call_leaf(id, idx as usize, true);
        }
        if self.mask.halt {
            self.emit(id, EventKind::Halt);
        }
        self.set_status(id, Status::Idle);
        if let Some(g) = self.nodes[id.index()].guards {
            self.on_halted(id, g as usize);
        }
    }

    /// Clears a node's per-run state (indices, counters, timers); RunOnce keeps what it
    /// remembers.
    fn reset_state(&mut self, id: NodeId) {
        match &mut self.nodes[id.index()].state {
            NodeState::Sequence { idx, skipped }
            | NodeState::SequenceWithMemory { idx, skipped }
            | NodeState::AsyncSequence { idx, skipped }
            | NodeState::Fallback { idx, skipped }
            | NodeState::AsyncFallback { idx, skipped } => {
                *idx = 0;
                *skipped = 0;
            }
            NodeState::ReactiveSequence { running }
            | NodeState::ReactiveFallback { running }
            | NodeState::Switch { running, .. } => *running = None,
            NodeState::Parallel {
                successes,
                failures,
            } => {
                *successes = 0;
                *failures = 0;
            }
            NodeState::ParallelAll { failures } => *failures = 0,
            NodeState::IfThenElse { branch } => *branch = 0,
            NodeState::Precondition { running, .. } => *running = false,
            NodeState::EntryUpdated { running, .. } => *running = false,
            NodeState::Loop { next, running } => {
                *next = 0;
                *running = false;
            }
            NodeState::TryCatch { .. } => {}
            NodeState::Repeat { count } | NodeState::Retry { count } => *count = 0,
            NodeState::Timeout { started }
            | NodeState::Delay { started }
            | NodeState::Sleep { started } => *started = None,
            _ => {}
        }
    }

    /// A control node or decorator that cannot go on (a port it reads is unset or invalid):
    /// its running children are halted first, so that nothing keeps running unpolled, then it
    /// fails with an error event.
    fn fail_halting(&mut self, id: NodeId, message: &str) -> Status {
        self.reset_children(id);
        self.reset_state(id);
        self.fail(id, message)
    }

    /// BT.CPP's haltChild: halt it if running, then reset it to Idle.
    fn halt_child(&mut self, c: NodeId) {
        match self.nodes[c.index()].status {
            Status::Running => {
                if let NodeState::TryCatch { .. } = self.nodes[c.index()].state {
                    self.try_catch_halt(c);
                } else {
                    self.halt(c);
                }
            }
            Status::Idle => {}
            _ => self.reset(c),
        }
    }

    /// Resets a finished node to Idle.
    fn reset(&mut self, id: NodeId) {
        if let NodeState::Leaf { idx } = self.nodes[id.index()].state {
            let leaf = &mut self.leaves[idx as usize];
            // A panicking reset is reported but does not stop the tree.
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| leaf.reset())) {
                let msg = format!("leaf panicked during reset: {}", panic_message(&*p));
                self.log(id, Level::Error, &msg);
            }
        }
        self.set_status(id, Status::Idle);
    }

    fn reset_children(&mut self, id: NodeId) {
        for i in 0..self.n_children(id) {
            let c = self.child(id, i);
            self.halt_child(c);
        }
    }

    fn halt_children_from(&mut self, id: NodeId, from: u32) {
        for i in from..self.n_children(id) {
            let c = self.child(id, i);
            self.halt_child(c);
        }
    }
}
