//! Pre- and post-conditions of every node (BT.CPP `tree_node.cpp`: checkPreConditions,
//! checkPostConditions, haltNode).

use super::{Exec, NodeId};
use crate::blackboard::Blackboard;
use crate::event::Level;
use crate::expr::Condition;
use crate::status::Status;

impl Exec<'_> {
    /// Evaluates guards; `Some(status)` means the node is not ticked.
    pub(super) fn check_guards(&mut self, id: NodeId, g: usize) -> Option<Status> {
        let all = self.guards;
        let guards = &all[g];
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

    /// After a tick that returned `st`: `on_success` or `on_failure`, then `post`, when the
    /// node completed. A script's runtime error stops the scripts there and fails the node with
    /// an error event (BT.CPP throws out of the tick).
    pub(super) fn post_conditions(&mut self, id: NodeId, g: usize, st: Status) -> Status {
        if !st.is_completed() {
            return st;
        }
        let all = self.guards;
        let guards = &all[g];
        let (field, first) = if st == Status::Success {
            ("on_success", &guards.on_success)
        } else {
            ("on_failure", &guards.on_failure)
        };
        for (field, script) in [(field, first), ("post", &guards.post)] {
            if let Some(script) = script
                && let Err(e) = script.run(self.bb)
            {
                return self.fail(id, &format!("`{field}` script: {e}"));
            }
        }
        st
    }

    /// After a running node was halted: its `on_halted` script. A halt cannot fail, so a
    /// runtime error is only reported.
    pub(super) fn on_halted(&mut self, id: NodeId, g: usize) {
        let all = self.guards;
        if let Some(script) = &all[g].on_halted
            && let Err(e) = script.run(self.bb)
        {
            self.log(id, Level::Error, &format!("`on_halted` script: {e}"));
        }
    }
}
