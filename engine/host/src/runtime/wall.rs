//! The wall-clock runtime: the force loop on its own thread with absolute deadlines, the tree
//! on the caller's thread at its own rate.
//!
//! **The tree never blocks the force loop.** The only thing the two threads share is the cell's
//! mutex, and it is held for one host call at a time (a leaf's callback, one control step),
//! never across a plugin's tick. A leaf that computes for 5 ms holds no lock meanwhile.

use super::stats::LoopStats;
use super::{EndReason, RunConfig, RunHooks, RunOutcome};
use crate::cell::{SharedCell, lock_cell};
use bt_core::{EventSink, Status, Tree};
use driver_api::{Clock, World};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How long before a deadline the loop stops sleeping and spins: the kernel's sleep overshoots
/// by tens of microseconds, which would eat the whole tolerance.
const SPIN: Duration = Duration::from_micros(150);

/// Waits until `clock` reads `deadline`: sleep, then spin the last [`SPIN`].
fn wait_until(clock: &dyn Clock, deadline: Duration) {
    loop {
        let now = clock.now();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > SPIN {
            std::thread::sleep(left - SPIN);
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Runs `tree` on a cell of real (or wall-clock mock) devices until the root finishes or a
/// limit. `world` steps the cell's mock devices, if any, and is called from the force thread.
pub fn run_realtime(
    tree: &mut Tree,
    cell: &SharedCell,
    world: &mut dyn World,
    cfg: &RunConfig,
    sink: &mut dyn EventSink,
    hooks: &mut dyn RunHooks,
) -> RunOutcome {
    let clock = lock_cell(cell).clock();
    if cfg.max_ticks == Some(0) {
        return RunOutcome::stopped_before_start(clock.now());
    }
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let force = std::thread::Builder::new()
            .name("force-loop".into())
            .spawn_scoped(scope, || force_loop(cell, world, cfg, &stop));
        let (status, ticks, time, reason, tree_stats) =
            tree_loop(tree, cell, clock.as_ref(), cfg, sink, hooks);
        stop.store(true, Ordering::SeqCst);
        let force_stats = match force {
            Ok(h) => h.join().ok(),
            Err(e) => {
                tracing::error!(target: "bt_host", "cannot start the force loop: {e}");
                None
            }
        };
        RunOutcome {
            status,
            ticks,
            time,
            reason,
            force_loop: force_stats,
            tree_loop: Some(tree_stats),
        }
    })
}

type TreeLoopEnd = (Status, u64, Duration, EndReason, LoopStats);

fn tree_loop(
    tree: &mut Tree,
    cell: &SharedCell,
    clock: &dyn Clock,
    cfg: &RunConfig,
    sink: &mut dyn EventSink,
    hooks: &mut dyn RunHooks,
) -> TreeLoopEnd {
    let start = clock.now();
    let mut stats = LoopStats::new(cfg.tick_period);
    let mut next = start;
    let mut last_start: Option<Duration> = None;
    let mut ticks = 0u64;
    let mut consecutive = 0u64;
    loop {
        wait_until(clock, next);
        let now = clock.now();
        if let Some(prev) = last_start {
            stats.record_gap(now - prev);
        }
        last_start = Some(now);
        stats.cycles += 1;
        if now.saturating_sub(next) > cfg.tick_period {
            // The previous tick overran its period (a slow leaf): the tree runs late, the force
            // loop does not.
            stats.missed += 1;
            consecutive += 1;
            stats.max_consecutive_missed = stats.max_consecutive_missed.max(consecutive);
        } else {
            consecutive = 0;
        }
        let status = tree.tick(now, sink);
        ticks += 1;
        hooks.observe(tree, ticks, now);
        if status != Status::Running {
            return (status, ticks, now, EndReason::Finished, stats);
        }
        if let Some(reason) = super::stop_reason(hooks, cfg, ticks, now, start) {
            tree.halt(clock.now(), sink);
            // Whatever the tree's halt did, nothing moves after a stop.
            let mut c = lock_cell(cell);
            for role in c.roles() {
                if c.force_active(&role) {
                    c.make_safe(&role);
                }
            }
            return (status, ticks, now, reason, stats);
        }
        next += cfg.tick_period;
        if clock.now() > next + cfg.tick_period {
            // More than a period behind: tick now instead of catching up in a burst.
            next = clock.now();
        }
    }
}

fn force_loop(
    cell: &SharedCell,
    world: &mut dyn World,
    cfg: &RunConfig,
    stop: &AtomicBool,
) -> LoopStats {
    if let Some(priority) = cfg.force_loop_priority
        && let Err(e) = set_realtime_priority(priority)
    {
        tracing::warn!(target: "bt_host", "force loop: cannot use SCHED_FIFO {priority}: {e}; running at normal priority");
    }
    let clock = lock_cell(cell).clock();
    let period = cfg.control_period;
    let mut stats = LoopStats::new(period);
    let mut next = clock.now();
    let mut last_start: Option<Duration> = None;
    let mut consecutive = 0u64;
    let mut latched = false;
    while !stop.load(Ordering::Relaxed) {
        wait_until(clock.as_ref(), next);
        let now = clock.now();
        if let Some(prev) = last_start {
            stats.record_gap(now - prev);
        }
        last_start = Some(now);
        stats.cycles += 1;
        let late = now.saturating_sub(next) > cfg.deadline_tolerance;
        let mut missed_now = u64::from(late);
        next += period;
        let behind = clock.now().saturating_sub(next);
        if behind > 10 * period {
            // A stall (a slow device, or the process descheduled): the periods it covered are
            // missed too; resume from now rather than run them back to back.
            missed_now += (behind.as_nanos() / period.as_nanos().max(1)) as u64;
            next = clock.now();
        }
        if missed_now > 0 {
            stats.missed += missed_now;
            consecutive += missed_now;
            stats.max_consecutive_missed = stats.max_consecutive_missed.max(consecutive);
        } else {
            consecutive = 0;
        }
        world.advance(period);
        // Timed on the monotonic clock, not the injected one: these are diagnostics of this
        // thread (what makes a cycle late), whatever clock the cell runs on.
        let asked = std::time::Instant::now();
        let mut c = lock_cell(cell);
        let locked = std::time::Instant::now();
        stats.lock_wait.record(locked - asked);
        c.count_deadline_misses(missed_now);
        if consecutive > cfg.max_consecutive_misses && !latched {
            latched = true;
            c.latch_all(&format!(
                "the force loop missed {consecutive} consecutive deadlines ({} µs tolerance at {} µs)",
                cfg.deadline_tolerance.as_micros(),
                period.as_micros()
            ));
        }
        c.step(now);
        drop(c);
        stats.work.record(locked.elapsed());
    }
    stats
}

/// Puts the calling thread under SCHED_FIFO at `priority`.
#[cfg(unix)]
fn set_realtime_priority(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `pthread_self()` is the calling thread, and `param` is a valid, initialised
    // `sched_param` that outlives the call.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::from_raw_os_error(rc))
    }
}

#[cfg(not(unix))]
fn set_realtime_priority(_priority: i32) -> std::io::Result<()> {
    Err(std::io::Error::other(
        "real-time priority is only supported on unix",
    ))
}
