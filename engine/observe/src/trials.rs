//! The statistics of many trials (`bt-run --trials`, `bt-run merge`): running totals in
//! bounded memory, the Wilson interval, the task-time distribution, failures grouped by reason
//! and misverdicts by seed, and the summary's text. Running the trials is the caller's job.

use crate::truth::Truth;
use bt_core::Status;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One line of summary text into `$s` (writing to a `String` cannot fail).
macro_rules! w {
    ($s:ident, $($arg:tt)*) => {{
        let _ = writeln!($s, $($arg)*);
    }};
}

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

    pub fn is_empty(&self) -> bool {
        self.count == 0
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

    /// The figures of a summary, one line each: success (both agree), the tree's verdict, the
    /// truth, the misverdicts with their seeds, and the task times. `&mut`: the exact task times
    /// are sorted for their percentiles.
    pub fn figures_text(&mut self) -> String {
        let mut s = String::new();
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
        w!(
            s,
            "success    {} ({}, Wilson): {judged_by}",
            rate(k, n),
            ci(k, n)
        );
        if self.truth_judged > 0 {
            let (k, n) = (self.tree_successes, self.completed);
            w!(
                s,
                "verdict    {} by the tree's own verdict ({})",
                rate(k, n),
                ci(k, n)
            );
            let (k, n) = (self.truth_successes, self.truth_judged);
            w!(
                s,
                "truth      {} with the pin inserted and released (the simulator's ground truth; {})",
                rate(k, n),
                ci(k, n)
            );
            if self.misverdicts == 0 {
                w!(
                    s,
                    "misverdicts 0: the tree's verdict agrees with the truth in every trial"
                );
            } else {
                w!(
                    s,
                    "misverdicts {}: the tree's verdict and the truth disagree (by seed):",
                    self.misverdicts
                );
                for r in self.first_misverdicts.values() {
                    let tree = match &r.reason {
                        Some(why) if !r.tree_succeeded() => format!("{} ({why})", r.status),
                        _ => r.status.to_string(),
                    };
                    let truth = r.truth.as_ref().map(|t| t.describe("")).unwrap_or_default();
                    w!(
                        s,
                        "  seed {}  the tree: {tree}; the simulator: {truth}",
                        r.seed
                    );
                }
                let more = self.misverdicts - self.first_misverdicts.len() as u64;
                if more > 0 {
                    w!(s, "  and {more} more");
                }
            }
        }
        if !self.times.is_empty() {
            w!(
                s,
                "task time  median {:.2} s, p10 {:.2} s, p90 {:.2} s, min {:.2} s, max {:.2} s (successful trials)",
                self.times.percentile(0.5),
                self.times.percentile(0.1),
                self.times.percentile(0.9),
                self.times.min(),
                self.times.max()
            );
        }
        s
    }

    /// The failures grouped by reason, most frequent first (the first ten groups); empty when
    /// there were none.
    pub fn failures_text(&self) -> String {
        let mut s = String::new();
        if self.groups.is_empty() {
            return s;
        }
        let mut g: Vec<&Group> = self.groups.values().collect();
        g.sort_by_key(|x| (std::cmp::Reverse(x.count), x.seed));
        w!(s, "failure reasons (count, first seed, example):");
        for x in g.iter().take(10) {
            w!(s, "  {:>5}  seed {}  {}", x.count, x.seed, x.example);
        }
        if self.other_failures > 0 {
            w!(
                s,
                "  {:>5}  with reasons beyond the first {MAX_GROUPS} kinds",
                self.other_failures
            );
        }
        s
    }

    /// Whether every trial counted is a success (a sweep's exit code).
    pub fn all_succeeded(&self) -> bool {
        self.successes == self.completed
    }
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

    /// The 95 % Wilson interval at values with closed forms: 0/n is 0 to z²/(n + z²), n/n is
    /// n/(n + z²) to 1, and n/2 of n is 1/2 ± z/(2√(n + z²)).
    #[test]
    fn wilson_interval_matches_known_values() {
        for (k, n, lo, hi) in [
            (0, 10, 0.0, 0.2775),
            (5, 10, 0.2366, 0.7634),
            (20, 20, 0.8389, 1.0),
            (1, 1, 0.2065, 1.0),
        ] {
            let (l, h) = wilson_95(k, n);
            assert!(
                (l - lo).abs() < 1e-4 && (h - hi).abs() < 1e-4,
                "{k}/{n}: {l} {h}"
            );
        }
        assert_eq!(wilson_95(0, 0), (0.0, 1.0));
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
