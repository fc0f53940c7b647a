//! The shape of most primitives, BehaviorTree.CPP's `StatefulActionNode`: `start` on the first
//! tick, `poll` on the following ones, and a `stop` that undoes what `start` began. [`tick`] and
//! [`halt`] do the bookkeeping, so that every primitive ends the same way: a failure stops what
//! was started and is reported as `NAME: why`; success runs `finish`; a halt runs `stop`.

use crate::Status;
use crate::primitive::PrimitiveContext;

pub trait StatefulAction {
    /// What a run remembers between ticks.
    type Run;
    /// The primitive's name in its failure messages.
    const NAME: &'static str;
    /// Reads the ports and starts the action. An error here means nothing was started.
    fn start(ctx: &mut PrimitiveContext<'_>) -> Result<Self::Run, String>;
    /// Advances the action: `Ok(Running)`, `Ok(Success)`, or `Err(why it failed)`.
    fn poll(ctx: &mut PrimitiveContext<'_>, run: &mut Self::Run) -> Result<Status, String>;
    /// After success (e.g. hand the arm back to position control). Default: nothing.
    fn finish(_ctx: &mut PrimitiveContext<'_>, _run: &Self::Run) {}
    /// After a failure or on halt: stop what `start` began (the motion, the fingers, the force
    /// task), leaving the device safe.
    fn stop(ctx: &mut PrimitiveContext<'_>, run: &Self::Run);
}

/// One tick of the action kept in `run`.
pub fn tick<A: StatefulAction>(run: &mut Option<A::Run>, ctx: &mut PrimitiveContext<'_>) -> Status {
    let fail = |ctx: &PrimitiveContext<'_>, msg: &str| {
        ctx.error(&format!("{}: {msg}", A::NAME));
        Status::Failure
    };
    let Some(r) = run else {
        return match A::start(ctx) {
            Ok(r) => {
                *run = Some(r);
                Status::Running
            }
            // Nothing was started, so nothing is stopped (another leaf's task on the same
            // device is left alone).
            Err(msg) => fail(ctx, &msg),
        };
    };
    match A::poll(ctx, r) {
        Ok(Status::Running) => Status::Running,
        Ok(Status::Success) => {
            A::finish(ctx, r);
            *run = None;
            Status::Success
        }
        Ok(st) => {
            A::stop(ctx, r);
            *run = None;
            st
        }
        Err(msg) => {
            A::stop(ctx, r);
            *run = None;
            fail(ctx, &msg)
        }
    }
}

/// Halts a running action: `stop` runs, so the device is left safe.
pub fn halt<A: StatefulAction>(run: &mut Option<A::Run>, ctx: &mut PrimitiveContext<'_>) {
    if let Some(r) = run.take() {
        A::stop(ctx, &r);
        ctx.debug("halted: the action was stopped");
    }
}
