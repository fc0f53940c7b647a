//! The run loop and the end-of-run summary.

use crate::formats::Loaded;
use crate::{Cli, ClockKind, signals};
use anyhow::{Context, bail};
use bt_core::event::Fanout;
use bt_core::{EventSink, Registry, Status, TreeLibrary, Value, did_you_mean};
use bt_observe::truth::Truth;
use bt_observe::{live::LiveView, stats::StatsSink, timeline::TimelineSink, trace::TraceSink};
use std::fs::File;
use std::io::BufWriter;
use std::process::ExitCode;
use std::time::{Duration, Instant};

pub fn print_kinds(registry: &Registry) {
    for k in registry.kinds() {
        out!("{} ({}) - {}", k.name, k.category.as_str(), k.doc);
        for p in k.ports.iter() {
            let default = match &p.default {
                bt_core::PortDefault::Required => "required".to_string(),
                bt_core::PortDefault::Optional => "optional".to_string(),
                bt_core::PortDefault::Literal(l) => format!("default {l:?}"),
                bt_core::PortDefault::Key(k) => format!("default {{{k}}}"),
            };
            let accepts = p.constraints.describe();
            out!(
                "    {:<16} {:<6} {:<14} {:<22} {}{}",
                p.name,
                p.direction.as_str(),
                p.ty.name(),
                default,
                p.doc,
                if accepts.is_empty() {
                    String::new()
                } else {
                    format!(" [{accepts}]")
                }
            );
        }
    }
}

/// Applies `--set key=value` to the root blackboard.
fn apply_sets(cli: &Cli, loaded: &mut Loaded, perception_error: Option<f64>) -> anyhow::Result<()> {
    apply_sets_to(cli, &loaded.library, &mut loaded.tree, perception_error)
}

/// The keys `--set` may name: the main tree's declared inputs, or, when it declares no ports,
/// every root key it uses.
fn settable_keys<'a>(library: &'a TreeLibrary, tree: &'a bt_core::Tree) -> Vec<&'a str> {
    match library.get(&library.main).and_then(|t| t.ports.as_ref()) {
        Some(ports) => ports
            .iter()
            .filter(|p| p.direction.reads())
            .map(|p| p.name.as_str())
            .collect(),
        None => tree.blackboard().root_keys(),
    }
}

/// The main-tree input that receives the cell's declared perception error, m.
pub const PERCEPTION_ERROR_INPUT: &str = "perception_error";

/// Applies the cell's declared perception error (to a main-tree input `perception_error`, when
/// the tree has one and `--set` does not name it), then `--set key=value`, to a tree's root
/// blackboard. A key that is not an input is an error, not a warning: a misspelt key would
/// otherwise run the task with the default.
pub fn apply_sets_to(
    cli: &Cli,
    library: &TreeLibrary,
    tree: &mut bt_core::Tree,
    perception_error: Option<f64>,
) -> anyhow::Result<()> {
    let set_by_hand = cli.set.iter().any(|s| {
        s.split_once('=')
            .is_some_and(|(k, _)| k.trim() == PERCEPTION_ERROR_INPUT)
    });
    if let Some(e) = perception_error
        && !set_by_hand
        && settable_keys(library, tree).contains(&PERCEPTION_ERROR_INPUT)
    {
        tree.blackboard_mut()
            .set_root(PERCEPTION_ERROR_INPUT, Value::Float(e))
            .map_err(|x| anyhow::anyhow!("the cell's perception error: {x}"))?;
    }
    if let Some(b) = cli.baseline {
        let bb = tree.blackboard_mut();
        if bb.root_slot("strategy").is_none() {
            bail!(
                "--baseline needs a tree with a `strategy` input (trees/pin_insertion.yaml has one)"
            );
        }
        let value = match b {
            crate::Baseline::Explore => "explore",
            crate::Baseline::DirectInsert => "direct",
        };
        bb.set_root("strategy", Value::string(value))
            .map_err(|e| anyhow::anyhow!("--baseline: {e}"))?;
    }
    for s in &cli.set {
        let inputs = settable_keys(library, tree);
        let listing = if inputs.is_empty() {
            format!("the main tree `{}` has no inputs", library.main)
        } else {
            format!(
                "the inputs of the main tree `{}` are: {}",
                library.main,
                inputs.join(", ")
            )
        };
        let Some((key, text)) = s.split_once('=') else {
            bail!("--set `{s}`: expected KEY=VALUE; {listing}");
        };
        let key = key.trim();
        if key.is_empty() {
            bail!("--set `{s}`: the key is empty, expected KEY=VALUE; {listing}");
        }
        let bb = tree.blackboard();
        let Some(slot) = bb.root_slot(key).filter(|_| inputs.contains(&key)) else {
            let hint = did_you_mean(key, inputs.iter().copied())
                .map(|s| format!("did you mean `{s}`? "))
                .unwrap_or_default();
            bail!("--set {key}: not an input of the main tree; {hint}({listing})");
        };
        let ty = bb.entry_type(slot);
        let lit =
            bt_yaml::literal_from_str(text).map_err(|e| anyhow::anyhow!("--set {key}: {e}"))?;
        let value =
            Value::from_literal(&lit, ty).map_err(|e| anyhow::anyhow!("--set {key}: {e}"))?;
        let key = key.to_string();
        tree.blackboard_mut()
            .set_root(&key, value)
            .map_err(|e| anyhow::anyhow!("--set {key}: {e}"))?;
    }
    Ok(())
}

/// The devices a run drives, and the world that steps them.
pub struct Cell {
    pub shared: bt_host::SharedCell,
    pub world: Box<dyn bt_host::World>,
    /// What the summary calls it.
    pub label: String,
    /// Real devices: the run is on the wall clock, the force loop on its own thread.
    pub wall_clock: bool,
    /// Rates, deadlines and watchdog limits from the cell file.
    pub runtime: cell_assembly::RuntimeConfig,
    /// The simulator, for the ground truth of a simulated run.
    pub sim: Option<driver_sim::SimCell>,
    /// The perception error the cell file declares (m), for the tree's `perception_error`.
    pub perception_error: Option<f64>,
}

impl Cell {
    pub fn new(cli: &Cli) -> anyhow::Result<Cell> {
        Self::new_seeded(cli, cli.seed)
    }

    /// The cell of one run or trial: `--cell FILE`, or the paper's simulated cell. The seed draws
    /// the simulator's perception errors and noise.
    pub fn new_seeded(cli: &Cli, seed: u64) -> anyhow::Result<Cell> {
        let file = cell_file(cli)?;
        let built = file.build(seed).map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(Cell {
            shared: built.shared,
            world: built.world,
            label: built.label,
            wall_clock: built.wall_clock,
            runtime: built.runtime,
            sim: built.sim,
            perception_error: file.declared_perception().map(|p| p.position_error),
        })
    }

    pub fn describe(cli: &Cli) -> String {
        cell_file(cli)
            .map(|f| f.name)
            .unwrap_or_else(|e| e.to_string())
    }
}

pub fn cell_file(cli: &Cli) -> anyhow::Result<cell_assembly::CellFile> {
    match &cli.cell {
        Some(p) => cell_assembly::CellFile::load(p).map_err(|e| anyhow::anyhow!("{e}")),
        None => Ok(cell_assembly::CellFile::paper()),
    }
}

/// The slowest tick rate: one tick every 10^6 control periods (1000 s, 0.001 Hz). Without a
/// bound, `--rate 1e-20` passes the whole-periods test and its period overflows a `Duration`.
const MAX_PERIODS_PER_TICK: f64 = 1e6;

/// Checks `--rate`: the tree ticks every whole number of 1 ms control periods.
pub fn check_rate(rate: f64) -> anyhow::Result<()> {
    let periods = 1000.0 / rate;
    if !(rate.is_finite() && rate > 0.0 && rate <= 1000.0)
        || periods > MAX_PERIODS_PER_TICK
        || (periods - periods.round()).abs() > 1e-9
    {
        bail!(
            "--rate {rate}: the tree ticks every whole number N of 1 ms control periods, so the rate must be 1000/N Hz with N from 1 to 1000000, i.e. 0.001 to 1000 Hz (1000, 500, 250, 200, 125, 100, 50, 20, 10, ...)"
        );
    }
    Ok(())
}

/// Between ticks: stop on a signal, pace the run (the wall clock, or `--speed`), sample the arms'
/// signals for the trace and the recordings.
struct Hooks {
    /// Simulated seconds per wall-clock second to keep to (None: as fast as the CPU allows).
    pace: Option<f64>,
    wall_start: Instant,
    world_start: Duration,
    /// With `--trace`: the cell to sample, and the samples (time, role, signals).
    sample: Option<bt_host::SharedCell>,
    samples: Vec<(Duration, String, bt_host::ArmSignals)>,
    /// With `--trace` on the wall clock: the force loop's missed deadlines, per tick.
    misses: Vec<(Duration, u64)>,
    wall_clock: bool,
    /// `--events` and `--monitor`, and the cell they sample.
    recordings: crate::record::Recordings,
    cell: bt_host::SharedCell,
}

impl bt_host::RunHooks for Hooks {
    fn observe(&mut self, tree: &bt_core::Tree, ticks: u64, now: Duration) {
        self.recordings.observe(tree, &self.cell, ticks, now, false);
    }

    fn after_tick(&mut self, _ticks: u64, now: Duration) -> bool {
        if let Some(cell) = &self.sample {
            let mut c = bt_host::lock_cell(cell);
            for role in c.roles() {
                if let Ok(s) = c.signals(&role) {
                    self.samples.push((now, role, s));
                }
            }
            if self.wall_clock {
                self.misses.push((now, c.deadline_misses()));
            }
        }
        if let Some(speed) = self.pace {
            let due = now.saturating_sub(self.world_start).div_f64(speed);
            // In slices, so that a signal during a long tick period is answered at once.
            loop {
                let elapsed = self.wall_start.elapsed();
                if due <= elapsed || signals::stop_requested() {
                    break;
                }
                std::thread::sleep((due - elapsed).min(Duration::from_millis(20)));
            }
        }
        !signals::stop_requested()
    }
}

/// `bt_host::run_with_hooks` (sim clock) or `bt_host::run_realtime` (a cell with real
/// devices), except that a run that must not tick is not started, so nothing moves.
pub fn run_guarded(
    wall_clock: bool,
    tree: &mut bt_core::Tree,
    cell: &bt_host::SharedCell,
    world: &mut dyn bt_host::World,
    config: &bt_host::RunConfig,
    sink: &mut dyn EventSink,
    hooks: &mut dyn bt_host::RunHooks,
) -> bt_host::RunOutcome {
    // A signal that came while the cell and the tree were being built, or `--max-ticks 0`.
    let refuse = if signals::stop_requested() {
        Some(bt_host::EndReason::Stopped)
    } else if config.max_ticks == Some(0) {
        Some(bt_host::EndReason::TickLimit)
    } else {
        None
    };
    if let Some(reason) = refuse {
        return bt_host::RunOutcome {
            status: Status::Idle,
            ticks: 0,
            time: world.now(),
            reason,
            force_loop: None,
            tree_loop: None,
        };
    }
    if wall_clock {
        bt_host::run_realtime(tree, cell, world, config, sink, hooks)
    } else {
        bt_host::run_with_hooks(tree, cell, world, config, sink, hooks)
    }
}

pub fn run(cli: &Cli, mut loaded: Loaded, mut cell: Cell) -> anyhow::Result<ExitCode> {
    if let Err(e) = apply_sets(cli, &mut loaded, cell.perception_error) {
        eprintln!("error: {e:#}");
        return Ok(ExitCode::from(2));
    }
    let period = Duration::from_secs_f64(1.0 / cli.rate);
    let events_file = match &cli.events {
        Some(p) => Some(File::create(p).with_context(|| format!("cannot create {}", p.display()))?),
        None => None,
    };
    let trace_file = match &cli.trace {
        Some(p) => Some(File::create(p).with_context(|| format!("cannot create {}", p.display()))?),
        None => None,
    };
    // From here on a signal halts the tree instead of killing the process.
    signals::install();
    if !cli.quiet {
        eprintln!("cell: {}", cell.label);
    }

    let tree = &mut loaded.tree;
    let mut recordings = crate::record::Recordings::new(cli.sample_rate);
    if let Some(f) = events_file {
        recordings.add(Box::new(BufWriter::new(f)), bt_core::EventMask::ALL, tree);
    }
    let monitor = match &cli.monitor {
        Some(addr) => {
            let feed = bt_monitor::Feed::new();
            recordings.add(
                Box::new(bt_monitor::FeedWriter::new(feed.clone())),
                crate::record::MONITOR_EVENTS,
                tree,
            );
            let title = format!(
                "{} on {}",
                cli.tree
                    .as_ref()
                    .map_or("tree".into(), |p| p.display().to_string()),
                cell.label
            );
            let m = crate::monitor::start(addr, feed.clone(), bt_monitor::Mode::Live, &title)?;
            Some((m, feed))
        }
        None => None,
    };
    // A monitored simulated run goes at real time unless told otherwise, so a person can watch.
    let pace = if cell.wall_clock {
        // Real devices: the realtime loop keeps the tick rate itself.
        None
    } else if cli.clock == ClockKind::Wall {
        Some(1.0)
    } else {
        cli.speed
            .or(monitor.as_ref().map(|_| 1.0))
            .filter(|&s| s > 0.0)
    };
    let mut live = LiveView::new(tree, cli.quiet, cli.verbose, crate::stderr_colour());
    let mut stats = StatsSink::new(tree);
    let mut trace = cli.trace.as_ref().map(|_| TraceSink::new(tree));
    let mut timeline = TimelineSink::new(tree);
    let wall_start = Instant::now();
    let mut config = bt_host::RunConfig {
        control_period: Duration::from_millis(1),
        tick_period: period,
        max_ticks: Some(cli.max_ticks),
        max_time: None,
        ..bt_host::RunConfig::default()
    };
    cell.runtime.apply(&mut config);
    let event_sinks = recordings.event_sinks();
    let mut hooks = Hooks {
        pace,
        wall_start,
        world_start: cell.world.now(),
        sample: cli.trace.as_ref().map(|_| cell.shared.clone()),
        samples: Vec::new(),
        misses: Vec::new(),
        wall_clock: cell.wall_clock,
        recordings,
        cell: cell.shared.clone(),
    };
    let result = {
        let mut event_sinks = event_sinks;
        let mut sinks: Vec<&mut dyn EventSink> = vec![&mut live, &mut stats, &mut timeline];
        for e in event_sinks.iter_mut() {
            sinks.push(e);
        }
        if let Some(t) = trace.as_mut() {
            sinks.push(t);
        }
        run_guarded(
            cell.wall_clock,
            tree,
            &cell.shared,
            cell.world.as_mut(),
            &config,
            &mut Fanout(sinks),
            &mut hooks,
        )
    };
    live.finish();
    let wall = wall_start.elapsed();
    let now = result.time;
    let ticks = result.ticks;
    let outcome = (result.reason == bt_host::EndReason::Finished).then_some(result.status);
    let stopped_by = match result.reason {
        bt_host::EndReason::Finished => None,
        bt_host::EndReason::TickLimit => Some("--max-ticks"),
        bt_host::EndReason::TimeLimit => Some("the time limit"),
        bt_host::EndReason::Stopped => Some(signals::STOPPED_BY),
    };

    let truth = cell.sim.as_ref().map(Truth::of);
    hooks
        .recordings
        .observe(tree, &cell.shared, ticks, now, true);
    let written = hooks.recordings.finish(ticks, now, truth.as_ref());
    if let Some((_, feed)) = &monitor {
        feed.finish();
    }
    written.context("writing the events file")?;
    if let Some(t) = trace.as_mut() {
        for (time, n) in &hooks.misses {
            t.counter(
                "force loop missed deadlines",
                *time,
                &[("missed", *n as f64)],
            );
        }
        // The force profile under the primitives, as Perfetto counters.
        for (time, role, s) in &hooks.samples {
            t.counter(
                &format!("{role} force (N, base frame)"),
                *time,
                &[("fx", s.force.x), ("fy", s.force.y), ("fz", s.force.z)],
            );
            t.counter(
                &format!("{role} tool position (mm, base frame)"),
                *time,
                &[
                    ("x", s.position.x * 1e3),
                    ("y", s.position.y * 1e3),
                    ("z", s.position.z * 1e3),
                ],
            );
            t.counter(
                &format!("{role} contact"),
                *time,
                &[
                    ("in contact", f64::from(u8::from(s.in_contact))),
                    ("force control", f64::from(u8::from(s.force_control))),
                ],
            );
        }
    }
    if let (Some(t), Some(f)) = (trace, trace_file) {
        serde_json::to_writer(BufWriter::new(f), &t.into_json())
            .context("writing the trace file")?;
    }

    if let Some(p) = &cli.timeline {
        std::fs::write(p, timeline.svg())
            .with_context(|| format!("cannot write {}", p.display()))?;
    }

    // The summary; `-q` keeps stdout for the errors (and `--blackboard`): the exit code is the
    // outcome, and a porter diffing `--events` files gets nothing else.
    if !cli.quiet {
        // The summary.
        if !timeline.runs.is_empty() {
            out!();
            out!("primitives (the paper's Table II):");
            outp!("{}", timeline.table());
        }
        let label = match (outcome, stopped_by) {
            (Some(s), _) => s.as_str().to_string(),
            (None, Some(why)) => format!("stopped by {why} before the root finished"),
            (None, None) => "stopped".into(),
        };
        out!();
        out!("outcome    {label}");
        if let Some(t) = &truth {
            // The tree's verdict is its own; the simulator knows where the pin is.
            out!("truth      {}", t.describe(" (simulator)"));
        }
        out!("cell       {}", cell.label);
        for (role, why) in bt_host::lock_cell(&cell.shared).protective_stops() {
            out!("protective stop on `{role}`: {why}");
        }
        if let Some(s) = &result.force_loop {
            out!("force loop {}", s.summary());
        }
        if cell.wall_clock {
            // How old the data was when used: the drivers stamp each datagram, frame and setpoint
            // on arrival.
            let c = bt_host::lock_cell(&cell.shared);
            let l = c.latency();
            if l.ft_to_control.count() > 0 {
                out!(
                    "latency    F/T datagram → force loop: {}",
                    l.ft_to_control.summary_ms()
                );
            }
            if l.tracker_to_tree.count() > 0 {
                out!(
                    "latency    tracker frame → tree: {}",
                    l.tracker_to_tree.summary_ms()
                );
            }
            for (role, h) in c.stream_latencies() {
                if h.count() > 0 {
                    out!("latency    setpoint → slvMove ({role}): {}", h.summary_ms());
                }
            }
        }
        if let Some(s) = &result.tree_loop {
            out!("tree loop  {}", s.summary());
        }
        out!("ticks      {ticks} at {} Hz", cli.rate);
        if cell.wall_clock {
            out!("run time   {:.3} s (wall clock)", now.as_secs_f64());
        } else {
            out!("sim time   {:.3} s", now.as_secs_f64());
        }
        let rtf = if wall.as_secs_f64() > 0.0 {
            now.as_secs_f64() / wall.as_secs_f64()
        } else {
            f64::INFINITY
        };
        out!(
            "wall time  {:.3} s ({rtf:.0}x real time)",
            wall.as_secs_f64()
        );
        let (by_run, by_cpu) = stats.slowest(tree, 5);
        if !by_run.is_empty() {
            out!("longest-running leaves (clock time):");
            for (p, d, runs) in by_run {
                out!(
                    "  {:>9.3} s  {p} ({runs} run{})",
                    d.as_secs_f64(),
                    if runs == 1 { "" } else { "s" }
                );
            }
        }
        if !by_cpu.is_empty() {
            out!("most wall time per tick:");
            for (p, d, n) in by_cpu {
                out!("  {:>9.2} µs  {p} ({n} ticks)", d.as_secs_f64() * 1e6);
            }
        }
    }
    if cli.quiet {
        // A protective stop is an error of the run, whatever the verbosity.
        for (role, why) in bt_host::lock_cell(&cell.shared).protective_stops() {
            out!("protective stop on `{role}`: {why}");
        }
    }
    if !stats.errors.is_empty() {
        out!("errors:");
        for (p, m) in &stats.errors {
            out!("  {p}: {m}");
        }
    }
    if cli.blackboard {
        out!("blackboard:");
        for (name, ty, v) in tree.blackboard().entries() {
            match v {
                Some(v) => out!("  {name} ({ty}) = {v}"),
                None => out!("  {name} ({ty}) unset"),
            }
        }
    }
    if let Some((m, _)) = monitor {
        crate::monitor::linger(m, cli.linger);
    }
    Ok(match outcome {
        // A skipped root did what its guard asked: nothing.
        Some(Status::Success | Status::Skipped) => ExitCode::SUCCESS,
        Some(_) => ExitCode::from(1),
        None => ExitCode::from(3),
    })
}
