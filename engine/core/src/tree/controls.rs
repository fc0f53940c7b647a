//! Control nodes: Sequence, Fallback and their reactive, memory and async forms, Parallel,
//! ParallelAll, IfThenElse, WhileDoElse, Switch, TryCatch (BT.CPP's `controls/`).

use super::{Exec, NodeId, NodeState};

/// Which of BT.CPP's three sequences.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum SeqKind {
    Plain,
    /// SequenceWithMemory: yields, and a failure keeps the index.
    Memory,
    /// AsyncSequence: yields, and a failure restarts at child 0.
    Async,
}
use crate::status::Status;

impl Exec<'_> {
    /// Sequence, SequenceWithMemory and AsyncSequence (BT.CPP `sequence_node.cpp`,
    /// `sequence_with_memory_node.cpp`).
    pub(super) fn sequence(&mut self, id: NodeId, kind: SeqKind) -> Status {
        let (mut idx, mut skipped) = match self.nodes[id.index()].state {
            NodeState::Sequence { idx, skipped }
            | NodeState::SequenceWithMemory { idx, skipped }
            | NodeState::AsyncSequence { idx, skipped } => (idx, skipped),
            _ => unreachable!("sequence state"),
        };
        if !self.nodes[id.index()].status.is_active() {
            skipped = 0;
        }
        let n = self.n_children(id);
        let memory = kind == SeqKind::Memory;
        let save = |ex: &mut Self, idx: u32, skipped: u32| {
            ex.nodes[id.index()].state = match kind {
                SeqKind::Plain => NodeState::Sequence { idx, skipped },
                SeqKind::Memory => NodeState::SequenceWithMemory { idx, skipped },
                SeqKind::Async => NodeState::AsyncSequence { idx, skipped },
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
                    // SequenceWithMemory and AsyncSequence yield after a synchronous success
                    // (BT.CPP 4.10).
                    if kind != SeqKind::Plain && prev == Status::Idle && idx < n {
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

    /// Fallback and AsyncFallback (`asynch`: yields after a synchronous failure but the last,
    /// BT.CPP `fallback_node.cpp`).
    pub(super) fn fallback(&mut self, id: NodeId, asynch: bool) -> Status {
        let (mut idx, mut skipped) = match self.nodes[id.index()].state {
            NodeState::Fallback { idx, skipped } | NodeState::AsyncFallback { idx, skipped } => {
                (idx, skipped)
            }
            _ => unreachable!("fallback state"),
        };
        if !self.nodes[id.index()].status.is_active() {
            skipped = 0;
        }
        let save = |ex: &mut Self, idx: u32, skipped: u32| {
            ex.nodes[id.index()].state = if asynch {
                NodeState::AsyncFallback { idx, skipped }
            } else {
                NodeState::Fallback { idx, skipped }
            };
        };
        let n = self.n_children(id);
        while idx < n {
            let c = self.child(id, idx);
            let prev = self.nodes[c.index()].status;
            match self.tick(c) {
                Status::Running => {
                    save(self, idx, skipped);
                    return Status::Running;
                }
                Status::Success => {
                    self.reset_children(id);
                    save(self, 0, 0);
                    return Status::Success;
                }
                Status::Failure => {
                    idx += 1;
                    if asynch && prev == Status::Idle && idx < n {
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
            Status::Failure
        }
    }

    /// ReactiveSequence (`seq`) and ReactiveFallback.
    pub(super) fn reactive(&mut self, id: NodeId, seq: bool) -> Status {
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

    pub(super) fn threshold(raw: i64, n: u32) -> u32 {
        if raw < 0 {
            (n as i64 + raw + 1).max(0) as u32
        } else {
            raw as u32
        }
    }

    pub(super) fn parallel(&mut self, id: NodeId) -> Status {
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

    pub(super) fn parallel_all(&mut self, id: NodeId) -> Status {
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

    pub(super) fn if_then_else(&mut self, id: NodeId) -> Status {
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

    pub(super) fn while_do_else(&mut self, id: NodeId) -> Status {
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

    pub(super) fn switch(&mut self, id: NodeId) -> Status {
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

    pub(super) fn try_catch(&mut self, id: NodeId) -> Status {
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
    pub(super) fn try_catch_halt(&mut self, id: NodeId) {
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
}
