//! The runtime: the periodic tasks of a run, and the two ways they are scheduled.
//!
//! The tasks: the force loop (every arm's force controller and the watchdogs, [`Cell::step`],
//! at the control rate), the tree (at its tick rate), and each device's I/O (the simulator's
//! physics in [`World::advance`]; a real driver's own threads).
//!
//! - **Sim clock** ([`run`], [`run_with_hooks`]): the tasks run in lockstep on the simulated
//!   clock in a fixed order (tick, then per control period: advance the world, step the cell),
//!   so a run is byte-identical per seed.
//! - **Wall clock** ([`run_realtime`], in `wall.rs`): the force loop has its own thread and
//!   deadline; the tree ticks on the caller's thread. They share the cell through its mutex,
//!   which leaves take per host callback, never across a tick, so a slow tick cannot stall the
//!   force loop.
//!
//! [`Cell::step`]: crate::Cell::step

mod stats;
mod wall;

pub use stats::LoopStats;
pub use wall::run_realtime;

use crate::cell::{SharedCell, lock_cell};
use bt_core::{EventSink, Status, Tree};
use driver_api::World;
use std::time::Duration;

/// Rates and limits of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunConfig {
    /// Control period of the cell (force controllers), default 1 ms.
    pub control_period: Duration,
    /// Tree tick period, default 10 ms (100 Hz).
    pub tick_period: Duration,
    /// Stop after this many root ticks.
    pub max_ticks: Option<u64>,
    /// Stop when this much world time has passed since the start.
    pub max_time: Option<Duration>,
    /// Wall clock: a force-loop cycle that starts later than this after its release time
    /// misses its deadline.
    pub deadline_tolerance: Duration,
    /// Wall clock: run the force loop's thread under SCHED_FIFO at this priority (1..=99), as a
    /// real cell should. `None`: normal scheduling. If the OS refuses (no privilege), the run
    /// goes on at normal priority with a warning.
    pub force_loop_priority: Option<i32>,
    /// Wall clock: more consecutive misses than this latch a protective stop on every arm. The
    /// default, 20 at 1 kHz, is a 20 ms stall: the arms hold their last setpoint meanwhile, and
    /// the RC8's own slave-mode deadline (8 ms) is the next line of defence.
    pub max_consecutive_misses: u64,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            control_period: Duration::from_millis(1),
            tick_period: Duration::from_millis(10),
            max_ticks: None,
            max_time: Some(Duration::from_secs(600)),
            deadline_tolerance: Duration::from_micros(500),
            max_consecutive_misses: 20,
            force_loop_priority: None,
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndReason {
    /// The root returned Success, Failure or Skipped.
    Finished,
    TickLimit,
    TimeLimit,
    /// A hook asked to stop (Ctrl-C).
    Stopped,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The root's last status (Running if a limit stopped it; the tree was halted then).
    pub status: Status,
    pub ticks: u64,
    /// World time at the end.
    pub time: Duration,
    pub reason: EndReason,
    /// Wall clock only: the force loop's timing.
    pub force_loop: Option<LoopStats>,
    /// Wall clock only: the tree loop's timing (a tick longer than its period is a miss).
    pub tree_loop: Option<LoopStats>,
}

/// After a Running tick: whether the run must stop, and why (a hook, the tick or time limit).
fn stop_reason(
    hooks: &mut dyn RunHooks,
    cfg: &RunConfig,
    ticks: u64,
    now: Duration,
    start: Duration,
) -> Option<EndReason> {
    if !hooks.after_tick(ticks, now) {
        Some(EndReason::Stopped)
    } else if cfg.max_ticks.is_some_and(|m| ticks >= m) {
        Some(EndReason::TickLimit)
    } else if cfg.max_time.is_some_and(|m| now.saturating_sub(start) >= m) {
        Some(EndReason::TimeLimit)
    } else {
        None
    }
}

impl RunOutcome {
    /// `--max-ticks 0`: nothing was ticked.
    fn stopped_before_start(now: Duration) -> Self {
        RunOutcome {
            status: Status::Idle,
            ticks: 0,
            time: now,
            reason: EndReason::TickLimit,
            force_loop: None,
            tree_loop: None,
        }
    }
}

/// What a caller may do between ticks: draw a live view, pace a wall-clock run, ask to stop.
pub trait RunHooks {
    /// Called after every root tick, the last one too, with the tree as that tick left it: for
    /// observers of state that events do not carry (the blackboard, the arms' signals).
    fn observe(&mut self, _tree: &Tree, _ticks: u64, _now: Duration) {}

    /// Called after every root tick that left the root running; returning `false` halts the
    /// tree and ends the run.
    fn after_tick(&mut self, _ticks: u64, _now: Duration) -> bool {
        true
    }
}

/// No hooks: run as fast as the CPU allows until the root finishes or a limit.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoHooks;

impl RunHooks for NoHooks {}

/// Runs `tree` to completion or a limit. Deterministic: time comes only from `world`.
pub fn run(
    tree: &mut Tree,
    cell: &SharedCell,
    world: &mut dyn World,
    cfg: &RunConfig,
    sink: &mut dyn EventSink,
) -> RunOutcome {
    run_with_hooks(tree, cell, world, cfg, sink, &mut NoHooks)
}

/// [`run`], with hooks called between ticks.
pub fn run_with_hooks(
    tree: &mut Tree,
    cell: &SharedCell,
    world: &mut dyn World,
    cfg: &RunConfig,
    sink: &mut dyn EventSink,
    hooks: &mut dyn RunHooks,
) -> RunOutcome {
    let start = world.now();
    let periods_per_tick =
        (cfg.tick_period.as_nanos() / cfg.control_period.as_nanos().max(1)).max(1);
    let mut ticks = 0u64;
    if cfg.max_ticks == Some(0) {
        return RunOutcome::stopped_before_start(world.now());
    }
    loop {
        let now = world.now();
        let status = tree.tick(now, sink);
        ticks += 1;
        hooks.observe(tree, ticks, now);
        // Success, Failure, or Skipped (a root whose guard skipped it): the run is over.
        if status != Status::Running {
            return RunOutcome {
                status,
                ticks,
                time: now,
                reason: EndReason::Finished,
                force_loop: None,
                tree_loop: None,
            };
        }
        if let Some(reason) = stop_reason(hooks, cfg, ticks, now, start) {
            tree.halt(now, sink);
            return RunOutcome {
                status,
                ticks,
                time: now,
                reason,
                force_loop: None,
                tree_loop: None,
            };
        }
        for _ in 0..periods_per_tick {
            world.advance(cfg.control_period);
            let t = world.now();
            lock_cell(cell).step(t);
        }
    }
}
