//! `--trials N --seed S`: N independent runs of one tree, each on a fresh cell seeded `S + i`
//! (fresh perception errors in the simulator), spread over the machine's cores.

use crate::run::{Cell, apply_sets_to};
use crate::{Cli, plugins};
use bt_core::{Event, EventKind, EventMask, EventSink, Level, Status, TreeLibrary};
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// What one trial produced.
#[derive(Debug, Clone)]
pub struct TrialResult {
    pub seed: u64,
    pub status: Status,
    pub time: Duration,
    /// Why it failed: the first error a node reported, or the leaf that failed.
    pub reason: Option<String>,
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

fn one_trial(cli: &Cli, library: &TreeLibrary, seed: u64) -> anyhow::Result<TrialResult> {
    let mut cell = Cell::new_seeded(cli, seed)?;
    let (registry, _) = plugins::registry(cli, Some(cell.shared.clone()))?;
    let mut tree = bt_core::build(&registry, library)
        .map_err(|e| anyhow::anyhow!("the tree no longer builds: {}", e[0]))?
        .tree;
    apply_sets_to(cli, &mut tree)?;
    let mut sink = ReasonSink {
        leaves: tree.nodes().map(|(_, i)| i.children.is_empty()).collect(),
        ..ReasonSink::default()
    };
    let config = bt_host::RunConfig {
        control_period: Duration::from_millis(1),
        tick_period: Duration::from_secs_f64(1.0 / cli.rate),
        max_ticks: Some(cli.max_ticks),
        max_time: None,
    };
    let out = bt_host::run(
        &mut tree,
        &cell.shared,
        cell.world.as_mut(),
        &config,
        &mut sink,
    );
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
    Ok(TrialResult {
        seed,
        status: out.status,
        time: out.time,
        reason,
    })
}

/// The Wilson score interval for a binomial proportion (95 %).
pub fn wilson_95(successes: usize, n: usize) -> (f64, f64) {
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

pub fn run_trials(cli: &Cli, library: &TreeLibrary, n: usize) -> anyhow::Result<ExitCode> {
    let workers = std::thread::available_parallelism()
        .map_or(2, |p| p.get())
        .min(n.max(1));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<TrialResult>> = Mutex::new(Vec::with_capacity(n));
    let failures: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let bar = if cli.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(n as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} trials  {elapsed_precise} (eta {eta})  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let wall = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= n {
                        break;
                    }
                    match one_trial(cli, library, cli.seed + i as u64) {
                        Ok(r) => {
                            let mut all = results.lock().unwrap_or_else(|p| p.into_inner());
                            all.push(r);
                            let ok = all.iter().filter(|r| r.status == Status::Success).count();
                            bar.set_message(format!("{ok}/{} succeeded", all.len()));
                        }
                        Err(e) => failures
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .push(format!("{e:#}")),
                    }
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let wall = wall.elapsed();
    let errors = failures.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(e) = errors.first() {
        anyhow::bail!("a trial could not run: {e}");
    }
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    results.sort_by_key(|r| r.seed);
    let ok: Vec<&TrialResult> = results
        .iter()
        .filter(|r| r.status == Status::Success)
        .collect();
    let (lo, hi) = wilson_95(ok.len(), results.len());
    let mut times: Vec<f64> = ok.iter().map(|r| r.time.as_secs_f64()).collect();
    times.sort_by(f64::total_cmp);
    let sim_total: f64 = results.iter().map(|r| r.time.as_secs_f64()).sum();

    out!();
    out!(
        "trials     {} (seeds {}..{}), {} workers",
        results.len(),
        cli.seed,
        cli.seed + n as u64 - 1,
        workers
    );
    out!("cell       {}", Cell::describe(cli));
    if let Some(b) = cli.baseline {
        use clap::ValueEnum as _;
        let name = b
            .to_possible_value()
            .map(|v| v.get_name().to_string())
            .unwrap_or_default();
        out!("baseline   {name}");
    }
    out!(
        "success    {}/{} = {:.1}% (95% CI {:.1}-{:.1}%, Wilson)",
        ok.len(),
        results.len(),
        100.0 * ok.len() as f64 / results.len().max(1) as f64,
        100.0 * lo,
        100.0 * hi
    );
    if !times.is_empty() {
        out!(
            "task time  median {:.2} s, p10 {:.2} s, p90 {:.2} s, min {:.2} s, max {:.2} s (successful trials)",
            percentile(&times, 0.5),
            percentile(&times, 0.1),
            percentile(&times, 0.9),
            times[0],
            times[times.len() - 1]
        );
    }
    out!(
        "wall time  {:.2} s for {:.0} s simulated ({:.0}x real time over {workers} workers)",
        wall.as_secs_f64(),
        sim_total,
        sim_total / wall.as_secs_f64().max(1e-9)
    );
    let mut groups: BTreeMap<String, (usize, u64, String)> = BTreeMap::new();
    for r in results.iter().filter(|r| r.status != Status::Success) {
        let reason = r.reason.clone().unwrap_or_default();
        let g = groups
            .entry(reason_group(&reason))
            .or_insert((0, r.seed, reason));
        g.0 += 1;
    }
    if !groups.is_empty() {
        let mut g: Vec<_> = groups.into_values().collect();
        g.sort_by_key(|x| std::cmp::Reverse(x.0));
        out!("failure reasons (count, first seed, example):");
        for (count, seed, example) in g.iter().take(10) {
            out!("  {count:>5}  seed {seed}  {example}");
        }
    }
    Ok(if ok.len() == results.len() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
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
    fn reasons_group_without_their_numbers() {
        assert_eq!(
            reason_group("jammed at 1.25 mm"),
            reason_group("jammed at 3.5 mm")
        );
        assert_ne!(reason_group("jammed"), reason_group("no contact"));
    }
}
