//! `--trials N --seed S`: N independent runs of one tree, each on a fresh cell seeded `S + i`
//! (fresh perception errors in the simulator), spread over the machine's cores.

use crate::run::{Cell, apply_sets_to, run_guarded};
use crate::sweep::{Shard, TrialsOut};
use crate::{Cli, plugins, signals};
use bt_core::{Event, EventKind, EventMask, EventSink, Level, Status, TreeLibrary};
use bt_observe::truth::Truth;
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// What one trial produced.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    pub seed: u64,
    /// The tree's verdict: the root's status when the trial ended.
    pub status: Status,
    /// Task time: the simulated time at the end of the trial, in seconds.
    pub time_s: f64,
    /// Why the tree failed: the first error a node reported, or the leaf that failed.
    pub reason: Option<String>,
    /// The simulator's ground truth at the end; `None` when the cell has no simulator to ask.
    pub truth: Option<Truth>,
}

impl TrialResult {
    pub fn tree_succeeded(&self) -> bool {
        self.status == Status::Success
    }

    /// The headline verdict: the tree and the ground truth both say success (on the tree's word
    /// alone when no simulator judged the trial).
    pub fn succeeded(&self) -> bool {
        self.tree_succeeded() && self.truth.as_ref().is_none_or(Truth::succeeded)
    }

    /// The tree's verdict and the simulator's truth disagree.
    pub fn misverdict(&self) -> bool {
        self.truth
            .as_ref()
            .is_some_and(|t| t.succeeded() != self.tree_succeeded())
    }

    /// Why the trial is not a success, for the failure groups.
    fn failure_reason(&self) -> String {
        match &self.reason {
            _ if self.tree_succeeded() => MISVERDICT_REASON.to_string(),
            Some(r) => r.clone(),
            None => String::new(),
        }
    }
}

/// The failure reason of a trial the tree called a success and the simulator did not.
const MISVERDICT_REASON: &str =
    "misverdict: the tree reported success, but the pin is not inserted and released (simulator)";
/// Misverdicts listed with their seed (the smallest seeds); the rest are counted.
pub const MISVERDICTS_LISTED: usize = 20;

/// Successful trials' task times kept exactly up to this many, then in [`TimeDist`]'s bins.
const EXACT_TIMES: usize = 100_000;
/// Distinct failure-reason groups kept; later new groups are only counted.
const MAX_GROUPS: usize = 1_000;

/// The task-time distribution in bounded memory: the exact times while there are at most
/// [`EXACT_TIMES`] (so the usual runs print exact percentiles), then a fixed-bin histogram with
/// log-spaced bins 0.1 % wide from 1 ms to about 10^9 s (27,650 counters, 0.05 % error). Not a
/// reservoir: the bins do not depend on the order the workers finish in, so a run is repeatable.
#[derive(Debug, Default)]
pub struct TimeDist {
    exact: Vec<f64>,
    bins: Vec<u64>,
    count: u64,
    min: f64,
    max: f64,
}

const BIN_LO: f64 = 1e-3;
const BIN_RATIO: f64 = 1.001;
const BINS: usize = 27_650;

impl TimeDist {
    pub fn add(&mut self, t: f64) {
        if self.count == 0 {
            (self.min, self.max) = (t, t);
        }
        self.count += 1;
        self.min = self.min.min(t);
        self.max = self.max.max(t);
        if self.bins.is_empty() {
            if self.exact.len() < EXACT_TIMES {
                self.exact.push(t);
                return;
            }
            self.bins = vec![0; BINS];
            for x in std::mem::take(&mut self.exact) {
                self.bins[Self::bin(x)] += 1;
            }
        }
        self.bins[Self::bin(t)] += 1;
    }

    /// Bin 0 holds everything below 1 ms, the last one everything above the range.
    fn bin(t: f64) -> usize {
        if t.is_nan() || t < BIN_LO {
            return 0;
        }
        let i = ((t / BIN_LO).ln() / BIN_RATIO.ln()).floor() + 1.0;
        if i >= (BINS - 1) as f64 {
            BINS - 1
        } else {
            i as usize
        }
    }

    /// The geometric middle of a bin.
    fn bin_value(i: usize) -> f64 {
        if i == 0 {
            return 0.0;
        }
        BIN_LO * BIN_RATIO.powf(i as f64 - 0.5)
    }

    pub fn len(&self) -> u64 {
        self.count
    }

    pub fn min(&self) -> f64 {
        self.min
    }

    pub fn max(&self) -> f64 {
        self.max
    }

    /// The nearest-rank percentile (rank round((n - 1) q)); NaN when empty.
    pub fn percentile(&mut self, q: f64) -> f64 {
        if self.count == 0 {
            return f64::NAN;
        }
        if self.bins.is_empty() {
            self.exact.sort_by(f64::total_cmp);
            return percentile(&self.exact, q);
        }
        let rank = ((self.count - 1) as f64 * q).round() as u64;
        let mut seen = 0u64;
        for (i, c) in self.bins.iter().enumerate() {
            seen += c;
            if seen > rank {
                return Self::bin_value(i).clamp(self.min, self.max);
            }
        }
        self.max
    }
}

/// One group of failures with the same reason once numbers are stripped.
#[derive(Debug)]
struct Group {
    count: u64,
    /// The smallest seed in the group and its reason, whatever order the trials finished in.
    seed: u64,
    example: String,
}

/// The running totals of a `--trials` run or a merge: memory does not grow with the number of
/// trials.
#[derive(Debug, Default)]
pub struct Tally {
    pub completed: u64,
    /// Successes by both the tree's verdict and the simulator's truth: the headline figure, and
    /// the one the exit code uses.
    pub successes: u64,
    /// Successes by the tree's own verdict.
    pub tree_successes: u64,
    /// Trials the simulator judged a success (the pin inserted and released), of those it could
    /// judge.
    pub truth_successes: u64,
    pub truth_judged: u64,
    /// Trials where the tree's verdict and the truth disagree; the first of them by seed.
    pub misverdicts: u64,
    first_misverdicts: BTreeMap<u64, TrialResult>,
    pub sim_total: f64,
    /// Task times of the successful trials (headline successes).
    pub times: TimeDist,
    groups: BTreeMap<String, Group>,
    /// Failures whose group came after [`MAX_GROUPS`] others.
    other_failures: u64,
}

impl Tally {
    pub fn add(&mut self, r: TrialResult) {
        self.completed += 1;
        self.sim_total += r.time_s;
        self.tree_successes += u64::from(r.tree_succeeded());
        if let Some(t) = &r.truth {
            self.truth_judged += 1;
            self.truth_successes += u64::from(t.succeeded());
        }
        let succeeded = r.succeeded();
        if succeeded {
            self.successes += 1;
            self.times.add(r.time_s);
        } else {
            self.add_failure(&r);
        }
        if r.misverdict() {
            self.misverdicts += 1;
            // Keep the smallest seeds, so the list does not depend on the finishing order.
            let full = self.first_misverdicts.len() >= MISVERDICTS_LISTED;
            if !full
                || self
                    .first_misverdicts
                    .last_key_value()
                    .is_some_and(|(&s, _)| r.seed < s)
            {
                self.first_misverdicts.insert(r.seed, r);
                if full {
                    self.first_misverdicts.pop_last();
                }
            }
        }
    }

    fn add_failure(&mut self, r: &TrialResult) {
        let reason = r.failure_reason();
        let key = reason_group(&reason);
        let full = self.groups.len() >= MAX_GROUPS;
        match self.groups.get_mut(&key) {
            Some(g) => {
                g.count += 1;
                if r.seed < g.seed {
                    (g.seed, g.example) = (r.seed, reason);
                }
            }
            None if !full => {
                self.groups.insert(
                    key,
                    Group {
                        count: 1,
                        seed: r.seed,
                        example: reason,
                    },
                );
            }
            None => self.other_failures += 1,
        }
    }

    /// The figures of a summary: success (both agree), the tree's verdict, the truth, the
    /// misverdicts with their seeds, and the task times.
    pub fn print_figures(&mut self) {
        let rate = |k: u64, n: u64| format!("{k}/{n} = {:.1}%", 100.0 * k as f64 / n.max(1) as f64);
        let ci = |k: u64, n: u64| {
            let (lo, hi) = wilson_95(k, n);
            format!("95% CI {:.1}-{:.1}%", 100.0 * lo, 100.0 * hi)
        };
        let judged_by = if self.truth_judged == 0 {
            "by the tree's verdict alone: no simulator judged these trials".to_string()
        } else if self.truth_judged < self.completed {
            format!(
                "the tree and the ground truth both say success; {} trial(s) without ground truth count on the tree's verdict",
                self.completed - self.truth_judged
            )
        } else {
            "the tree and the ground truth both say success".to_string()
        };
        let (k, n) = (self.successes, self.completed);
        out!(
            "success    {} ({}, Wilson): {judged_by}",
            rate(k, n),
            ci(k, n)
        );
        if self.truth_judged > 0 {
            let (k, n) = (self.tree_successes, self.completed);
            out!(
                "verdict    {} by the tree's own verdict ({})",
                rate(k, n),
                ci(k, n)
            );
            let (k, n) = (self.truth_successes, self.truth_judged);
            out!(
                "truth      {} with the pin inserted and released (the simulator's ground truth; {})",
                rate(k, n),
                ci(k, n)
            );
            if self.misverdicts == 0 {
                out!("misverdicts 0: the tree's verdict agrees with the truth in every trial");
            } else {
                out!(
                    "misverdicts {}: the tree's verdict and the truth disagree (by seed):",
                    self.misverdicts
                );
                for r in self.first_misverdicts.values() {
                    let tree = match &r.reason {
                        Some(why) if !r.tree_succeeded() => format!("{} ({why})", r.status),
                        _ => r.status.to_string(),
                    };
                    let truth = r.truth.as_ref().map(|t| t.describe("")).unwrap_or_default();
                    out!(
                        "  seed {}  the tree: {tree}; the simulator: {truth}",
                        r.seed
                    );
                }
                let more = self.misverdicts - self.first_misverdicts.len() as u64;
                if more > 0 {
                    out!("  and {more} more");
                }
            }
        }
        if self.times.len() > 0 {
            out!(
                "task time  median {:.2} s, p10 {:.2} s, p90 {:.2} s, min {:.2} s, max {:.2} s (successful trials)",
                self.times.percentile(0.5),
                self.times.percentile(0.1),
                self.times.percentile(0.9),
                self.times.min(),
                self.times.max()
            );
        }
    }

    /// The failures grouped by reason, most frequent first.
    pub fn print_failures(&mut self) {
        if self.groups.is_empty() {
            return;
        }
        let mut g: Vec<_> = std::mem::take(&mut self.groups).into_values().collect();
        g.sort_by_key(|x| (std::cmp::Reverse(x.count), x.seed));
        out!("failure reasons (count, first seed, example):");
        for x in g.iter().take(10) {
            out!("  {:>5}  seed {}  {}", x.count, x.seed, x.example);
        }
        if self.other_failures > 0 {
            out!(
                "  {:>5}  with reasons beyond the first {MAX_GROUPS} kinds",
                self.other_failures
            );
        }
    }

    /// The exit code of a finished sweep: 0 when every trial is a success.
    pub fn exit_code(&self) -> ExitCode {
        if self.successes == self.completed {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        }
    }
}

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

/// The Wilson score interval for a binomial proportion (95 %).
pub fn wilson_95(successes: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (z, n_f) = (1.959_963_984_540_054_f64, n as f64);
    let p = successes as f64 / n_f;
    let denom = 1.0 + z * z / n_f;
    let centre = (p + z * z / (2.0 * n_f)) / denom;
    let half = z * ((p * (1.0 - p) / n_f) + z * z / (4.0 * n_f * n_f)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let idx = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[idx.min(sorted.len() - 1)]
}

/// Strips numbers from a reason so that "jammed at 1.3 mm" and "jammed at 1.7 mm" group.
fn reason_group(r: &str) -> String {
    let mut out = String::with_capacity(r.len());
    let mut in_num = false;
    for c in r.chars() {
        if c.is_ascii_digit() || (in_num && c == '.') {
            if !in_num {
                out.push('#');
            }
            in_num = true;
        } else {
            in_num = false;
            out.push(c);
        }
    }
    out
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
    t.print_figures();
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
    t.print_failures();
    Ok(if stopped {
        ExitCode::from(3)
    } else {
        t.exit_code()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_brackets_the_rate() {
        let (lo, hi) = wilson_95(990, 1000);
        assert!(
            lo > 0.98 && lo < 0.99 && hi > 0.99 && hi < 0.996,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_95(0, 10);
        assert_eq!(lo, 0.0);
        assert!(hi > 0.25 && hi < 0.35, "{hi}");
    }

    #[test]
    fn task_times_are_exact_then_binned_in_bounded_memory() {
        let mut d = TimeDist::default();
        for i in 0..1001 {
            d.add(20.0 + f64::from(i) / 100.0);
        }
        assert_eq!(d.percentile(0.5), 25.0);
        assert!(d.bins.is_empty());
        // Past the exact limit the memory stops growing, and percentiles stay within 0.1 %.
        let mut d = TimeDist::default();
        let n = 3 * EXACT_TIMES as u64;
        for i in 0..n {
            d.add(20.0 + 10.0 * (i % 1001) as f64 / 1000.0);
        }
        assert_eq!(d.len(), n);
        assert!(d.exact.is_empty() && d.exact.capacity() == 0);
        assert_eq!(d.bins.len(), BINS);
        for (q, want) in [(0.5, 25.0), (0.1, 21.0), (0.9, 29.0)] {
            let got = d.percentile(q);
            assert!((got - want).abs() / want < 1e-3, "p{q}: {got} vs {want}");
        }
        assert_eq!((d.min(), d.max()), (20.0, 30.0));
        // Out of range: zero and huge times land in the end bins, not out of bounds.
        d.add(0.0);
        d.add(1e300);
        d.add(f64::NAN);
        assert_eq!(d.bins.len(), BINS);
    }

    #[test]
    fn failure_groups_are_bounded_and_keep_the_smallest_seed() {
        let mut t = Tally::default();
        let fail = |seed, reason: &str| TrialResult {
            seed,
            status: Status::Failure,
            time_s: 1.0,
            reason: Some(reason.into()),
            truth: None,
        };
        t.add(fail(9, "jammed at 2 mm"));
        t.add(fail(4, "jammed at 1 mm"));
        let g = &t.groups[&reason_group("jammed at 1 mm")];
        assert_eq!(
            (g.count, g.seed, g.example.as_str()),
            (2, 4, "jammed at 1 mm")
        );
        for i in 0..2 * MAX_GROUPS {
            // Letters, not digits: each is a group of its own.
            let word: String = format!("{i:x}")
                .chars()
                .filter_map(|c| c.to_digit(16))
                .map(|d| char::from(b'g' + d as u8))
                .collect();
            t.add(fail(100, &format!("reason {word}")));
        }
        assert_eq!(t.groups.len(), MAX_GROUPS);
        assert_eq!(t.completed, 2 + 2 * MAX_GROUPS as u64);
        assert_eq!(t.other_failures, MAX_GROUPS as u64 + 1);
    }

    #[test]
    fn reasons_group_without_their_numbers() {
        assert_eq!(
            reason_group("jammed at 1.25 mm"),
            reason_group("jammed at 3.5 mm")
        );
        assert_ne!(reason_group("jammed"), reason_group("no contact"));
    }
}
