//! The flattened tree and its tick.
//!
//! Nodes live in one arena in pre-order; children are ranges of an index array. Port values are
//! bound at load. A tick whose leaves are synchronous built-ins does not allocate.

use crate::blackboard::Blackboard;
use crate::def::SourceRef;
use crate::event::{Event, EventKind, EventMask, EventSink, Level};
use crate::expr::Condition;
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
}

#[derive(Debug, Clone)]
pub(crate) struct Guards {
    pub failure_if: Option<Condition>,
    pub success_if: Option<Condition>,
    pub skip_if: Option<Condition>,
    pub while_: Option<Condition>,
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
    Fallback {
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
    SubTree,
    AlwaysSuccess,
    AlwaysFailure,
    Sleep {
        started: Option<Duration>,
    },
    SetBlackboard,
    Check {
        cond: Condition,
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
            B::Fallback => NodeState::Fallback { idx: 0, skipped: 0 },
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
            B::Check => NodeState::Check {
                cond: Condition {
                    negate: false,
                    lhs: crate::expr::Operand::Const(Value::Bool(true)),
                    rhs: None,
                    text: "true".into(),
                },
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

    /// Halts the whole tree (for a stop request, or the end of `--max-ticks`).
    pub fn halt(&mut self, now: Duration, sink: &mut dyn EventSink) {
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
        if let Some(g) = self.nodes[id.index()].guards
            && let Some(st) = self.check_guards(id, g as usize)
        {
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

    /// Evaluates guards; `Some(status)` means the node is not ticked.
    fn check_guards(&mut self, id: NodeId, g: usize) -> Option<Status> {
        let guards = &self.guards[g];
        let idle = !self.nodes[id.index()].status.is_active();
        let eval = |c: &Option<Condition>, bb: &Blackboard| c.as_ref().map(|c| c.evaluate(bb));
        if idle {
            for (cond, st) in [
                (&guards.failure_if, Status::Failure),
                (&guards.success_if, Status::Success),
                (&guards.skip_if, Status::Skipped),
            ] {
                match eval(cond, self.bb) {
                    Some(Ok(true)) => return Some(st),
                    Some(Ok(false)) | None => {}
                    Some(Err(e)) => return Some(self.fail(id, &format!("guard: {e}"))),
                }
            }
        }
        // As BT.CPP's checkPreConditions: a node still holding Success or Failure (a
        // WhileDoElse condition, re-ticked before its parent resets it) is ticked unguarded.
        if self.nodes[id.index()].status.is_completed() {
            return None;
        }
        match eval(&guards.while_, self.bb) {
            Some(Ok(false)) => {
                if self.nodes[id.index()].status == Status::Running {
                    self.halt_child(id);
                }
                Some(Status::Skipped)
            }
            Some(Err(e)) => {
                if self.nodes[id.index()].status == Status::Running {
                    self.halt_child(id);
                }
                Some(self.fail(id, &format!("while guard: {e}")))
            }
            _ => None,
        }
    }

    fn dispatch(&mut self, id: NodeId) -> Status {
        match &self.nodes[id.index()].state {
            NodeState::Sequence { .. } => self.sequence(id, false),
            NodeState::SequenceWithMemory { .. } => self.sequence(id, true),
            NodeState::Fallback { .. } => self.fallback(id),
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
            NodeState::KeepRunningUntilFailure => {
                let c = self.child(id, 0);
                let st = self.tick(c);
                match st {
                    Status::Success => {
                        self.reset(c);
                        Status::Running
                    }
                    Status::Failure => {
                        self.reset(c);
                        Status::Failure
                    }
                    s => s,
                }
            }
            NodeState::Timeout { .. } => self.timeout(id),
            NodeState::Delay { .. } => self.delay(id),
            NodeState::RunOnce { .. } => self.run_once(id),
            NodeState::AlwaysSuccess => Status::Success,
            NodeState::AlwaysFailure => Status::Failure,
            NodeState::Sleep { started } => {
                let started = started.unwrap_or(self.now);
                let msec = match self.int_port(id, 0) {
                    Ok(m) => m,
                    Err(e) => return self.fail(id, &e),
                };
                if self.now.saturating_sub(started) >= Duration::from_millis(msec.max(0) as u64) {
                    self.nodes[id.index()].state = NodeState::Sleep { started: None };
                    Status::Success
                } else {
                    self.nodes[id.index()].state = NodeState::Sleep {
                        started: Some(started),
                    };
                    Status::Running
                }
            }
            NodeState::SetBlackboard => {
                let value = match self.read_port(id, 1) {
                    Ok(v) => v.clone(),
                    Err(e) => return self.fail(id, &e),
                };
                if let PortBinding::Entry(slot) = *self.binding(id, 0)
                    && let Err(e) = self.bb.write(slot, value)
                {
                    return self.fail(id, &e.to_string());
                }
                Status::Success
            }
            NodeState::Check { cond } => match cond.evaluate(self.bb) {
                Ok(true) => Status::Success,
                Ok(false) => Status::Failure,
                Err(e) => self.fail(id, &e),
            },
            NodeState::Scripted { statuses, next } => {
                let i = (*next as usize).min(statuses.len() - 1);
                let st = statuses[i];
                let next = (*next + 1).min(statuses.len() as u32 - 1);
                if let NodeState::Scripted { next: n, .. } = &mut self.nodes[id.index()].state {
                    *n = next;
                }
                st
            }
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
    }

    /// Clears a node's per-run state (indices, counters, timers); RunOnce keeps what it
    /// remembers.
    fn reset_state(&mut self, id: NodeId) {
        match &mut self.nodes[id.index()].state {
            NodeState::Sequence { idx, skipped }
            | NodeState::SequenceWithMemory { idx, skipped }
            | NodeState::Fallback { idx, skipped } => {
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

    fn sequence(&mut self, id: NodeId, memory: bool) -> Status {
        let (mut idx, mut skipped) = match self.nodes[id.index()].state {
            NodeState::Sequence { idx, skipped }
            | NodeState::SequenceWithMemory { idx, skipped } => (idx, skipped),
            _ => unreachable!("sequence state"),
        };
        if !self.nodes[id.index()].status.is_active() {
            skipped = 0;
        }
        let n = self.n_children(id);
        let save = |ex: &mut Self, idx: u32, skipped: u32| {
            ex.nodes[id.index()].state = if memory {
                NodeState::SequenceWithMemory { idx, skipped }
            } else {
                NodeState::Sequence { idx, skipped }
            };
        };
        while idx < n {
            let c = self.child(id, idx);
            let prev = self.nodes[c.index()].status;
            match self.tick(c) {
                Status::Running => {
                    save(self, idx, skipped);
                    return Status::Running;
                }
                Status::Failure => {
                    if memory {
                        // Keep the position: earlier children stay done.
                        self.halt_children_from(id, idx);
                    } else {
                        self.reset_children(id);
                        idx = 0;
                    }
                    save(self, idx, skipped);
                    return Status::Failure;
                }
                Status::Success => {
                    idx += 1;
                    // SequenceWithMemory yields after a synchronous success (BT.CPP 4.10).
                    if memory && prev == Status::Idle && idx < n {
                        save(self, idx, skipped);
                        return Status::Running;
                    }
                }
                Status::Skipped => {
                    idx += 1;
                    skipped += 1;
                }
                Status::Idle => unreachable!("tick never returns idle"),
            }
        }
        self.reset_children(id);
        save(self, 0, 0);
        if skipped == n {
            Status::Skipped
        } else {
            Status::Success
        }
    }

    fn fallback(&mut self, id: NodeId) -> Status {
        let NodeState::Fallback {
            mut idx,
            mut skipped,
        } = self.nodes[id.index()].state
        else {
            unreachable!("fallback state")
        };
        if !self.nodes[id.index()].status.is_active() {
            skipped = 0;
        }
        let n = self.n_children(id);
        while idx < n {
            let c = self.child(id, idx);
            match self.tick(c) {
                Status::Running => {
                    self.nodes[id.index()].state = NodeState::Fallback { idx, skipped };
                    return Status::Running;
                }
                Status::Success => {
                    self.reset_children(id);
                    self.nodes[id.index()].state = NodeState::Fallback { idx: 0, skipped: 0 };
                    return Status::Success;
                }
                Status::Failure => idx += 1,
                Status::Skipped => {
                    idx += 1;
                    skipped += 1;
                }
                Status::Idle => unreachable!("tick never returns idle"),
            }
        }
        self.reset_children(id);
        self.nodes[id.index()].state = NodeState::Fallback { idx: 0, skipped: 0 };
        if skipped == n {
            Status::Skipped
        } else {
            Status::Failure
        }
    }

    /// ReactiveSequence (`seq`) and ReactiveFallback.
    fn reactive(&mut self, id: NodeId, seq: bool) -> Status {
        let mut running = match self.nodes[id.index()].state {
            NodeState::ReactiveSequence { running } | NodeState::ReactiveFallback { running } => {
                running
            }
            _ => unreachable!("reactive state"),
        };
        if self.nodes[id.index()].status == Status::Idle {
            running = None;
        }
        let save = |ex: &mut Self, running: Option<u32>| {
            ex.nodes[id.index()].state = if seq {
                NodeState::ReactiveSequence { running }
            } else {
                NodeState::ReactiveFallback { running }
            };
        };
        let n = self.n_children(id);
        let mut all_skipped = true;
        for i in 0..n {
            let c = self.child(id, i);
            // The fix for BT.CPP #1031, done lazily: while another child is ticked, the running
            // child waits on the preempt stack. It is halted only if an action leaf starts from
            // idle somewhere below (`Exec::tick`), or if this child returns Running (below). A
            // condition, a Fallback that succeeds through its condition, and a guarded action
            // that does not start leave it running.
            let waiting = match running {
                Some(r) if r != i => {
                    let rc = self.child(id, r);
                    self.preempt.push(rc);
                    Some(self.preempt.len())
                }
                _ => None,
            };
            let st = self.tick(c);
            if let Some(depth) = waiting {
                if self.preempt.len() >= depth {
                    // Not preempted: take our entry back off the stack.
                    self.preempt.truncate(depth - 1);
                } else {
                    running = None;
                }
            } else if running == Some(i) && st != Status::Running {
                running = None;
            }
            all_skipped &= st == Status::Skipped;
            match (st, seq) {
                (Status::Running, _) => {
                    for j in 0..n {
                        if j != i {
                            let o = self.child(id, j);
                            self.halt_child(o);
                        }
                    }
                    save(self, Some(i));
                    return Status::Running;
                }
                (Status::Failure, true) | (Status::Success, false) => {
                    self.reset_children(id);
                    save(self, None);
                    return st;
                }
                (Status::Skipped, _) => self.halt_child(c),
                _ => {}
            }
        }
        self.reset_children(id);
        save(self, None);
        if all_skipped {
            Status::Skipped
        } else if seq {
            Status::Success
        } else {
            Status::Failure
        }
    }

    fn threshold(raw: i64, n: u32) -> u32 {
        if raw < 0 {
            (n as i64 + raw + 1).max(0) as u32
        } else {
            raw as u32
        }
    }

    fn parallel(&mut self, id: NodeId) -> Status {
        let NodeState::Parallel {
            mut successes,
            mut failures,
        } = self.nodes[id.index()].state
        else {
            unreachable!("parallel state")
        };
        let n = self.n_children(id);
        let (sraw, fraw) = match (self.int_port(id, 0), self.int_port(id, 1)) {
            (Ok(s), Ok(f)) => (s, f),
            (Err(e), _) | (_, Err(e)) => return self.fail_halting(id, &e),
        };
        let (need_s, need_f) = (Self::threshold(sraw, n), Self::threshold(fraw, n));
        if need_s > n || need_f > n {
            return self.fail_halting(
                id,
                &format!("thresholds (success {sraw}, failure {fraw}) exceed the {n} children"),
            );
        }
        let mut skipped = 0;
        for i in 0..n {
            let c = self.child(id, i);
            if !self.nodes[c.index()].status.is_completed() {
                match self.tick(c) {
                    Status::Skipped => skipped += 1,
                    Status::Success => successes += 1,
                    Status::Failure => failures += 1,
                    _ => {}
                }
            }
            // Checked after every child: the node can finish mid-loop (BT.CPP semantics).
            let done = if successes >= need_s || (sraw < 0 && successes + skipped >= need_s) {
                Some(Status::Success)
            } else if n - failures < need_s || failures == need_f {
                Some(Status::Failure)
            } else {
                None
            };
            if let Some(st) = done {
                self.reset_children(id);
                self.nodes[id.index()].state = NodeState::Parallel {
                    successes: 0,
                    failures: 0,
                };
                return st;
            }
        }
        self.nodes[id.index()].state = NodeState::Parallel {
            successes,
            failures,
        };
        if skipped == n {
            Status::Skipped
        } else {
            Status::Running
        }
    }

    fn parallel_all(&mut self, id: NodeId) -> Status {
        let NodeState::ParallelAll { mut failures } = self.nodes[id.index()].state else {
            unreachable!("parallel_all state")
        };
        let n = self.n_children(id);
        let max_f = match self.int_port(id, 0) {
            Ok(m) => Self::threshold(m, n),
            Err(e) => return self.fail_halting(id, &e),
        };
        let mut skipped = 0;
        let mut completed = 0;
        for i in 0..n {
            let c = self.child(id, i);
            if self.nodes[c.index()].status.is_completed() {
                completed += 1;
                continue;
            }
            match self.tick(c) {
                Status::Success => completed += 1,
                Status::Failure => {
                    completed += 1;
                    failures += 1;
                }
                Status::Skipped => skipped += 1,
                _ => {}
            }
        }
        if skipped == n {
            self.nodes[id.index()].state = NodeState::ParallelAll { failures: 0 };
            return Status::Skipped;
        }
        if skipped + completed >= n {
            self.reset_children(id);
            self.nodes[id.index()].state = NodeState::ParallelAll { failures: 0 };
            return if failures >= max_f {
                Status::Failure
            } else {
                Status::Success
            };
        }
        self.nodes[id.index()].state = NodeState::ParallelAll { failures };
        Status::Running
    }

    fn if_then_else(&mut self, id: NodeId) -> Status {
        let NodeState::IfThenElse { mut branch } = self.nodes[id.index()].state else {
            unreachable!("if state")
        };
        let n = self.n_children(id);
        if branch == 0 {
            let cond = self.child(id, 0);
            match self.tick(cond) {
                Status::Running => return Status::Running,
                Status::Success => branch = 1,
                Status::Failure if n == 3 => branch = 2,
                st => {
                    // Failure with no else-branch, or a skipped condition.
                    self.reset_children(id);
                    return st;
                }
            }
        }
        let b = self.child(id, branch);
        let st = self.tick(b);
        if st == Status::Running {
            self.nodes[id.index()].state = NodeState::IfThenElse { branch };
            return Status::Running;
        }
        self.reset_children(id);
        self.nodes[id.index()].state = NodeState::IfThenElse { branch: 0 };
        st
    }

    fn while_do_else(&mut self, id: NodeId) -> Status {
        let n = self.n_children(id);
        let cond = self.child(id, 0);
        let st = match self.tick(cond) {
            Status::Running => return Status::Running,
            Status::Success => {
                if n == 3 {
                    let e = self.child(id, 2);
                    self.halt_child(e);
                }
                let d = self.child(id, 1);
                self.tick(d)
            }
            Status::Failure if n == 3 => {
                let d = self.child(id, 1);
                self.halt_child(d);
                let e = self.child(id, 2);
                self.tick(e)
            }
            st => st,
        };
        if st != Status::Running {
            self.reset_children(id);
        }
        st
    }

    fn switch(&mut self, id: NodeId) -> Status {
        let NodeState::Switch { cases, running } = &self.nodes[id.index()].state else {
            unreachable!("switch state")
        };
        let running = *running;
        let n_cases = cases.len() as u32;
        // A missing variable selects the default, as in BT.CPP.
        let matched = match self.read_port(id, 0) {
            Ok(v) => cases
                .iter()
                .position(|c| c.loosely_equals(v))
                .map_or(n_cases, |i| i as u32),
            Err(_) => n_cases,
        };
        if let Some(r) = running
            && r != matched
        {
            let rc = self.child(id, r);
            self.halt_child(rc);
        }
        let c = self.child(id, matched);
        let st = self.tick(c);
        let running = match st {
            Status::Running => Some(matched),
            Status::Skipped => None,
            _ => {
                self.reset_children(id);
                None
            }
        };
        if let NodeState::Switch { running: r, .. } = &mut self.nodes[id.index()].state {
            *r = running;
        }
        st
    }

    fn try_catch(&mut self, id: NodeId) -> Status {
        let NodeState::TryCatch {
            mut idx,
            mut skipped,
            mut in_catch,
        } = self.nodes[id.index()].state
        else {
            unreachable!("try state")
        };
        if !self.nodes[id.index()].status.is_active() {
            idx = 0;
            skipped = 0;
            in_catch = false;
        }
        let n = self.n_children(id);
        let catch = self.child(id, n - 1);
        let save = |ex: &mut Self, idx, skipped, in_catch| {
            ex.nodes[id.index()].state = NodeState::TryCatch {
                idx,
                skipped,
                in_catch,
            };
        };
        if !in_catch {
            while idx < n - 1 {
                let c = self.child(id, idx);
                match self.tick(c) {
                    Status::Running => {
                        save(self, idx, skipped, false);
                        return Status::Running;
                    }
                    Status::Failure => {
                        self.reset_children(id);
                        in_catch = true;
                        break;
                    }
                    Status::Success => idx += 1,
                    Status::Skipped => {
                        idx += 1;
                        skipped += 1;
                    }
                    Status::Idle => unreachable!("tick never returns idle"),
                }
            }
            if !in_catch {
                self.reset_children(id);
                save(self, 0, 0, false);
                return if skipped == n - 1 {
                    Status::Skipped
                } else {
                    Status::Success
                };
            }
        }
        // The catch child runs in the same tick as the failure; the node fails once it ends.
        if self.tick(catch) == Status::Running {
            save(self, 0, 0, true);
            return Status::Running;
        }
        self.reset_children(id);
        save(self, 0, 0, false);
        Status::Failure
    }

    /// TryCatch's halt: with `catch_on_halt`, the catch child runs synchronously first.
    fn try_catch_halt(&mut self, id: NodeId) {
        let in_catch = matches!(
            self.nodes[id.index()].state,
            NodeState::TryCatch { in_catch: true, .. }
        );
        let catch_on_halt = self.bool_port(id, 0).unwrap_or(false);
        if catch_on_halt && !in_catch {
            let n = self.n_children(id);
            for i in 0..n - 1 {
                let c = self.child(id, i);
                self.halt_child(c);
            }
            let catch = self.child(id, n - 1);
            self.tick(catch);
        }
        self.nodes[id.index()].state = NodeState::TryCatch {
            idx: 0,
            skipped: 0,
            in_catch: false,
        };
        self.halt(id);
    }

    /// A plain decorator: tick the child, map its status, reset it once it finished.
    fn decorate(&mut self, id: NodeId, map: fn(Status) -> Status) -> Status {
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
        }
        map(st)
    }

    fn repeat(&mut self, id: NodeId) -> Status {
        let NodeState::Repeat { mut count } = self.nodes[id.index()].state else {
            unreachable!("repeat state")
        };
        let cycles = match self.int_port(id, 0) {
            Ok(c) => c,
            Err(e) => return self.fail_halting(id, &e),
        };
        let c = self.child(id, 0);
        let mut do_loop = count < cycles || cycles == -1;
        while do_loop {
            let prev = self.nodes[c.index()].status;
            match self.tick(c) {
                Status::Success => {
                    count += 1;
                    do_loop = count < cycles || cycles == -1;
                    self.reset(c);
                    // Yield after a synchronous success, so each cycle is one tick.
                    if prev == Status::Idle && do_loop {
                        self.nodes[id.index()].state = NodeState::Repeat { count };
                        return Status::Running;
                    }
                }
                Status::Failure => {
                    self.reset(c);
                    self.nodes[id.index()].state = NodeState::Repeat { count: 0 };
                    return Status::Failure;
                }
                Status::Running => {
                    self.nodes[id.index()].state = NodeState::Repeat { count };
                    return Status::Running;
                }
                Status::Skipped => {
                    self.nodes[id.index()].state = NodeState::Repeat { count };
                    return Status::Skipped;
                }
                Status::Idle => unreachable!("tick never returns idle"),
            }
        }
        self.nodes[id.index()].state = NodeState::Repeat { count: 0 };
        Status::Success
    }

    fn retry(&mut self, id: NodeId) -> Status {
        let NodeState::Retry { mut count } = self.nodes[id.index()].state else {
            unreachable!("retry state")
        };
        let mut attempts = match self.int_port(id, 0) {
            Ok(c) => c,
            Err(e) => return self.fail_halting(id, &e),
        };
        let c = self.child(id, 0);
        let mut do_loop = count < attempts || attempts == -1;
        while do_loop {
            let prev = self.nodes[c.index()].status;
            match self.tick(c) {
                Status::Success => {
                    self.reset(c);
                    self.nodes[id.index()].state = NodeState::Retry { count: 0 };
                    return Status::Success;
                }
                Status::Failure => {
                    count += 1;
                    // Re-read, in case a child changed it (as BT.CPP does).
                    attempts = self.int_port(id, 0).unwrap_or(attempts);
                    do_loop = count < attempts || attempts == -1;
                    self.reset(c);
                    // A child that failed synchronously yields; one that failed after running
                    // is re-ticked in this same tick (BT.CPP 4.10, verified).
                    if prev == Status::Idle && do_loop {
                        self.nodes[id.index()].state = NodeState::Retry { count };
                        return Status::Running;
                    }
                }
                Status::Running => {
                    self.nodes[id.index()].state = NodeState::Retry { count };
                    return Status::Running;
                }
                Status::Skipped => {
                    self.reset(c);
                    self.nodes[id.index()].state = NodeState::Retry { count };
                    return Status::Skipped;
                }
                Status::Idle => unreachable!("tick never returns idle"),
            }
        }
        self.nodes[id.index()].state = NodeState::Retry { count: 0 };
        Status::Failure
    }

    fn timeout(&mut self, id: NodeId) -> Status {
        let NodeState::Timeout { started } = self.nodes[id.index()].state else {
            unreachable!("timeout state")
        };
        let msec = match self.int_port(id, 0) {
            Ok(m) => m.max(0) as u64,
            Err(e) => return self.fail_halting(id, &e),
        };
        let c = self.child(id, 0);
        if let Some(t0) = started
            && self.now.saturating_sub(t0) >= Duration::from_millis(msec)
        {
            self.halt_child(c);
            self.nodes[id.index()].state = NodeState::Timeout { started: None };
            self.log(id, Level::Warn, "timed out; the child was halted");
            return Status::Failure;
        }
        let st = self.tick(c);
        if st == Status::Running {
            self.nodes[id.index()].state = NodeState::Timeout {
                started: Some(started.unwrap_or(self.now)),
            };
        } else {
            if st.is_completed() {
                self.reset(c);
            }
            self.nodes[id.index()].state = NodeState::Timeout { started: None };
        }
        st
    }

    fn delay(&mut self, id: NodeId) -> Status {
        let NodeState::Delay { started } = self.nodes[id.index()].state else {
            unreachable!("delay state")
        };
        let msec = match self.int_port(id, 0) {
            Ok(m) => m.max(0) as u64,
            Err(e) => return self.fail_halting(id, &e),
        };
        let t0 = started.unwrap_or(self.now);
        if self.now.saturating_sub(t0) < Duration::from_millis(msec) {
            self.nodes[id.index()].state = NodeState::Delay { started: Some(t0) };
            return Status::Running;
        }
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st == Status::Running {
            self.nodes[id.index()].state = NodeState::Delay { started: Some(t0) };
        } else {
            if st.is_completed() {
                self.reset(c);
            }
            self.nodes[id.index()].state = NodeState::Delay { started: None };
        }
        st
    }

    fn run_once(&mut self, id: NodeId) -> Status {
        let NodeState::RunOnce { done } = self.nodes[id.index()].state else {
            unreachable!("run_once state")
        };
        if let Some(st) = done {
            return match self.bool_port(id, 0) {
                Ok(true) => Status::Skipped,
                Ok(false) => st,
                Err(e) => self.fail(id, &e),
            };
        }
        let c = self.child(id, 0);
        let st = self.tick(c);
        if st.is_completed() {
            self.reset(c);
            self.nodes[id.index()].state = NodeState::RunOnce { done: Some(st) };
        }
        st
    }
}
