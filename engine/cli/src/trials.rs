//! `--trials N --seed S`: N independent runs of one tree, each on a fresh cell seeded `S + i`
//! (fresh perception errors in the simulator), spread over the machine's cores. The statistics
//! and the summary's figures are `bt_observe::trials`.

use crate::run::{Cell, apply_sets_to, run_guarded};
use crate::sweep::{Shard, TrialsOut};
use crate::{Cli, plugins, signals};
use bt_core::{Event, EventKind, EventMask, EventSink, Level, Status, TreeLibrary};
use bt_observe::trials::{Tally, TrialResult};
use bt_observe::truth::Truth;
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Remembers the first error message and the first failing leaf.
#[derive(Default)]
struct ReasonSink {
    first_error: Option<String>,
    failed_leaf: Option<String>,
    leaves: Vec<bool>,
}

impl EventSink for ReasonSink {
    fn on_event(&mut self, e: &Event<'_>) {
        match e.kind {
            EventKind::Log {
                level: Level::Error,
                message,
            } if self.first_error.is_none() => {
                self.first_error = Some(format!("{}: {message}", e.path));
            }
            EventKind::Tick(Status::Failure)
                if self.failed_leaf.is_none()
                    && self.leaves.get(e.node.index()).copied().unwrap_or(false) =>
            {
                self.failed_leaf = Some(format!("{} failed", e.path));
            }
            _ => {}
        }
    }

    fn mask(&self) -> EventMask {
        EventMask {
            enter: false,
            status: false,
            halt: false,
            ..EventMask::ALL
        }
    }
}

/// Stops a trial between ticks when a signal came.
struct StopOnSignal;

impl bt_host::RunHooks for StopOnSignal {
    fn after_tick(&mut self, _ticks: u64, _now: Duration) -> bool {
        !signals::stop_requested()
    }
}

/// One trial; `None` when a signal stopped it before it finished (it is abandoned, not counted).
fn one_trial(cli: &Cli, library: &TreeLibrary, seed: u64) -> anyhow::Result<Option<TrialResult>> {
    let mut cell = Cell::new_seeded(cli, seed)?;
    let (registry, _) = plugins::registry(cli, Some(cell.shared.clone()))?;
    let mut tree = bt_core::build(&registry, library)
        .map_err(|e| anyhow::anyhow!("the tree no longer builds: {}", e[0]))?
        .tree;
    apply_sets_to(cli, library, &mut tree, cell.perception_error)?;
    let mut sink = ReasonSink {
        leaves: tree.nodes().map(|(_, i)| i.children.is_empty()).collect(),
        ..ReasonSink::default()
    };
    let mut config = bt_host::RunConfig {
        control_period: Duration::from_millis(1),
        tick_period: Duration::from_secs_f64(1.0 / cli.rate),
        max_ticks: Some(cli.max_ticks),
        max_time: None,
        ..bt_host::RunConfig::default()
    };
    cell.runtime.apply(&mut config);
    let out = run_guarded(
        false,
        &mut tree,
        &cell.shared,
        cell.world.as_mut(),
        &config,
        &mut sink,
        &mut StopOnSignal,
    );
    if out.reason == bt_host::EndReason::Stopped {
        return Ok(None);
    }
    let reason = match out.status {
        Status::Success => None,
        _ if out.reason != bt_host::EndReason::Finished => {
            Some(format!("did not finish within {} ticks", out.ticks))
        }
        _ => sink
            .first_error
            .or(sink.failed_leaf)
            .or_else(|| Some("the root failed".into())),
    };
    let truth = cell.sim.as_ref().map(Truth::of);
    Ok(Some(TrialResult {
        seed,
        status: out.status,
        time_s: out.time.as_secs_f64(),
        reason,
        truth,
    }))
}

/// What the workers share: the running totals and the `--trials-out` file, under one lock so
/// that lines are written whole and in the order they are counted.
struct Folded {
    tally: Tally,
    out: Option<TrialsOut>,
}

pub fn run_trials(cli: &Cli, library: &TreeLibrary, n: u64) -> anyhow::Result<ExitCode> {
    let shard = cli.shard.unwrap_or(Shard::WHOLE);
    let seeds = shard.seeds(cli.seed, n);
    let count = seeds.count;
    let out = match &cli.trials_out {
        Some(p) => Some(TrialsOut::create(p, cli)?),
        None => None,
    };
    let workers = std::thread::available_parallelism()
        .map_or(2, |p| p.get())
        .min(usize::try_from(count).unwrap_or(usize::MAX));
    // Trials are handed out one at a time and folded into running totals as they finish, so
    // memory does not grow with N.
    let next = AtomicU64::new(0);
    let folded = Mutex::new(Folded {
        tally: Tally::default(),
        out,
    });
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let abort = AtomicBool::new(false);
    let abandoned = AtomicU64::new(0);
    let fail = |e: String| {
        // One trial that cannot run (or be recorded) means none can: stop the others.
        abort.store(true, Ordering::SeqCst);
        failure
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get_or_insert(e);
    };
    let bar = if cli.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(count)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} trials  {elapsed_precise} (eta {eta})  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // From here on a signal stops the trials (each halts its tree) instead of killing bt-run.
    signals::install();
    let wall = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                while !signals::stop_requested() && !abort.load(Ordering::SeqCst) {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= count {
                        break;
                    }
                    match one_trial(cli, library, seeds.first + i) {
                        Ok(Some(r)) => {
                            let mut f = folded.lock().unwrap_or_else(|p| p.into_inner());
                            if let Some(out) = f.out.as_mut()
                                && let Err(e) = out.write(&r)
                            {
                                fail(format!("{e:#}"));
                                break;
                            }
                            f.tally.add(r);
                            let t = &f.tally;
                            bar.set_message(format!("{}/{} succeeded", t.successes, t.completed));
                        }
                        Ok(None) => {
                            abandoned.fetch_add(1, Ordering::SeqCst);
                            break;
                        }
                        Err(e) => {
                            fail(format!("a trial could not run: {e:#}"));
                            break;
                        }
                    }
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let wall = wall.elapsed();
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        anyhow::bail!("{e}");
    }
    let Folded { tally: mut t, out } = folded.into_inner().unwrap_or_else(|p| p.into_inner());
    let stopped = t.completed < count;
    let of_shard = if shard == Shard::WHOLE {
        String::new()
    } else {
        format!(
            ", shard {shard} of seeds {}",
            Shard::WHOLE.seeds(cli.seed, n)
        )
    };

    out!();
    if stopped {
        out!(
            "trials     {} of {count} completed (from seed {}{of_shard}), {workers} workers",
            t.completed,
            seeds.first
        );
        out!(
            "stopped    by {}; {} running trial(s) abandoned, the rest not started",
            signals::STOPPED_BY,
            abandoned.load(Ordering::SeqCst)
        );
    } else {
        out!("trials     {count} (seeds {seeds}{of_shard}), {workers} workers");
    }
    out!("cell       {}", Cell::describe(cli));
    if let Some(b) = cli.baseline {
        use clap::ValueEnum as _;
        let name = b
            .to_possible_value()
            .map(|v| v.get_name().to_string())
            .unwrap_or_default();
        out!("baseline   {name}");
    }
    outp!("{}", t.figures_text());
    out!(
        "wall time  {:.2} s for {:.0} s simulated ({:.0}x real time over {workers} workers)",
        wall.as_secs_f64(),
        t.sim_total,
        t.sim_total / wall.as_secs_f64().max(1e-9)
    );
    if let Some(out) = out {
        out!(
            "written    {} ({} lines, one per trial)",
            out.path().display(),
            t.completed
        );
    }
    outp!("{}", t.failures_text());
    Ok(if stopped {
        ExitCode::from(3)
    } else {
        exit_code(&t)
    })
}

/// The exit code of a finished sweep: 0 when every trial is a success.
pub fn exit_code(t: &Tally) -> ExitCode {
    if t.all_succeeded() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
