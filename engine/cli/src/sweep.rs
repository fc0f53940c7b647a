//! Sweeps larger than one machine: `--shard K/M` (one slice of the seeds), `--trials-out`
//! (one JSON line per trial, as it finishes) and `bt-run merge` (one summary from many files).
//! The format and worked examples: docs/sweeps.md.

use crate::Cli;
use anyhow::{Context, bail};
use bt_core::Status;
use bt_observe::trials::{Tally, TrialResult};
use bt_observe::truth::Truth;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::str::FromStr;

/// `--shard K/M`: the K-th (from 1) of M contiguous slices of the seed range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// No `--shard`: every seed.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// This slice of the `n` seeds from `first`: contiguous, sizes differing by at most one,
    /// the earlier slices the smaller. Every seed is in exactly one slice; a slice is empty
    /// only when there are more slices than seeds.
    pub fn seeds(self, first: u64, n: u64) -> Seeds {
        let offset = |k: u64| (u128::from(n) * u128::from(k) / u128::from(self.count)) as u64;
        let (lo, hi) = (offset(self.index - 1), offset(self.index));
        Seeds {
            // Saturating: `lo` is `n` only for an empty slice, and S+N-1 is checked to fit.
            first: first.saturating_add(lo),
            count: hi - lo,
        }
    }
}

/// `count` seeds from `first` (the exclusive end S+N may not fit a u64; the last seed does).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Seeds {
    pub first: u64,
    pub count: u64,
}

impl fmt::Display for Seeds {
    /// "3..7"; "3" for one seed; "none" for none.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.count {
            0 => f.write_str("none"),
            n => f.write_str(&seed_range(self.first, self.first + (n - 1))),
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let (k, m) = s
            .split_once('/')
            .ok_or("expected K/M, e.g. 2/8 for the second of 8 slices")?;
        let number = |x: &str, what: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| format!("{what} `{x}` is not a whole number (expected K/M, e.g. 2/8)"))
        };
        let (index, count) = (number(k, "K")?, number(m, "M")?);
        if count == 0 {
            return Err("M, the number of slices, must be at least 1".into());
        }
        if index == 0 {
            return Err(format!(
                "K counts from 1 (1/{count} to {count}/{count}); a Kubernetes JOB_COMPLETION_INDEX counts from 0, so pass index+1"
            ));
        }
        if index > count {
            return Err(format!(
                "K is {index}, past M: slices go 1/{count} to {count}/{count}"
            ));
        }
        Ok(Shard { index, count })
    }
}

/// One line of a `--trials-out` file. Field order is part of the format (docs/sweeps.md).
#[derive(Debug, Serialize, Deserialize)]
struct TrialRecord {
    seed: u64,
    /// The tree's verdict: the root's status at the end (`running` when it did not finish).
    verdict: String,
    /// The simulator's ground truth, `null` without a simulator.
    #[serde(default)]
    truth: Option<Truth>,
    time_s: f64,
    #[serde(default)]
    reason: Option<String>,
    /// The cell's name, and the options that decide a trial's outcome given its seed: lines
    /// with different ones are not from one sweep.
    #[serde(default)]
    cell: String,
    #[serde(default)]
    sweep: String,
}

/// The options that decide what a trial does, as a command line: the identity of a sweep. Not
/// `--seed`, `--trials`, `--shard` or `--trials-out`, which only say which trials and where.
pub fn sweep_label(cli: &Cli) -> String {
    let mut words = vec![
        cli.tree
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
    ];
    let mut opt = |flag: &str, value: String| {
        words.push(flag.to_string());
        words.push(value);
    };
    if let Some(m) = &cli.main {
        opt("--main", m.clone());
    }
    if let Some(c) = &cli.cell {
        opt("--cell", c.display().to_string());
    }
    if let Some(b) = cli.baseline {
        use clap::ValueEnum as _;
        let name = b.to_possible_value().map(|v| v.get_name().to_string());
        opt("--baseline", name.unwrap_or_default());
    }
    for s in &cli.set {
        opt("--set", s.clone());
    }
    opt("--rate", cli.rate.to_string());
    opt("--max-ticks", cli.max_ticks.to_string());
    for p in &cli.plugin_path {
        opt("--plugin-path", p.display().to_string());
    }
    for p in &cli.plugin {
        opt("--plugin", p.display().to_string());
    }
    if cli.no_plugin_discovery {
        words.push("--no-plugin-discovery".into());
    }
    if cli.no_standard_primitives {
        words.push("--no-standard-primitives".into());
    }
    words
        .iter()
        .map(|w| shell_word(w))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A word as a POSIX shell reads it back.
fn shell_word(w: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_./=:,+-@%".contains(c);
    if !w.is_empty() && w.chars().all(plain) {
        w.to_string()
    } else {
        format!("'{}'", w.replace('\'', r"'\''"))
    }
}

/// `--trials-out FILE.jsonl`: one line per trial, written as it is counted. Each line is one
/// `write` of the whole line to an unbuffered file, so a job killed at any moment leaves only
/// whole lines (the kernel has them; no fsync: a power cut may lose the last ones).
pub struct TrialsOut {
    file: File,
    path: PathBuf,
    cell: String,
    sweep: String,
    line: Vec<u8>,
}

impl TrialsOut {
    pub fn create(path: &Path, cli: &Cli) -> anyhow::Result<TrialsOut> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        Ok(TrialsOut {
            file,
            path: path.to_path_buf(),
            cell: crate::run::Cell::describe(cli),
            sweep: sweep_label(cli),
            line: Vec::new(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn write(&mut self, r: &TrialResult) -> anyhow::Result<()> {
        let record = TrialRecord {
            seed: r.seed,
            verdict: r.status.as_str().to_string(),
            truth: r.truth.clone(),
            time_s: r.time_s,
            reason: r.reason.clone(),
            cell: self.cell.clone(),
            sweep: self.sweep.clone(),
        };
        self.line.clear();
        serde_json::to_writer(&mut self.line, &record)?;
        self.line.push(b'\n');
        self.file
            .write_all(&self.line)
            .with_context(|| format!("writing {}", self.path.display()))
    }
}

/// The seeds seen, as disjoint inclusive ranges: a shard's seeds arrive nearly in order, so a
/// merge of contiguous shards holds a handful of ranges, not one entry per trial.
#[derive(Debug, Default)]
struct SeedSet {
    ranges: BTreeMap<u64, u64>,
}

impl SeedSet {
    /// Adds `seed`; false if it was already there.
    fn insert(&mut self, seed: u64) -> bool {
        let before = self
            .ranges
            .range(..=seed)
            .next_back()
            .map(|(&a, &b)| (a, b));
        if before.is_some_and(|(_, end)| end >= seed) {
            return false;
        }
        let after = seed
            .checked_add(1)
            .and_then(|next| self.ranges.get(&next).map(|&end| (next, end)));
        let start = match before {
            Some((start, end)) if end.checked_add(1) == Some(seed) => start,
            _ => seed,
        };
        let end = match after {
            Some((next, end)) => {
                self.ranges.remove(&next);
                end
            }
            None => seed,
        };
        self.ranges.insert(start, end);
        true
    }

    fn bounds(&self) -> Option<(u64, u64)> {
        Some((
            *self.ranges.first_key_value()?.0,
            *self.ranges.last_key_value()?.1,
        ))
    }

    /// The gaps between the lowest and the highest seed, as inclusive ranges.
    fn gaps(&self) -> impl Iterator<Item = (u64, u64)> + '_ {
        self.ranges
            .iter()
            .zip(self.ranges.iter().skip(1))
            .map(|((_, &end), (&next, _))| (end + 1, next - 1))
    }
}

fn seed_range(a: u64, b: u64) -> String {
    if a == b {
        a.to_string()
    } else {
        format!("{a}..{b}")
    }
}

/// Distinct (sweep, cell) pairs remembered for the warning; more are only counted.
const MAX_SWEEPS: usize = 10;
/// Duplicate seeds named in the error.
const DUPLICATES_LISTED: usize = 20;
/// Gaps listed in the summary.
const GAPS_LISTED: usize = 10;

/// Where a (sweep, cell) pair was first seen, and how many lines had it.
struct SweepSeen {
    first: String,
    lines: u64,
}

/// `bt-run merge FILE...`: the summary of one run over every trial in the files. A malformed
/// line is an error at its file and line; a seed in two lines is an error naming it (the
/// figures would count it twice: a shard merged twice, or shards of different sweeps).
pub fn merge(files: &[PathBuf]) -> anyhow::Result<ExitCode> {
    let mut named = BTreeMap::new();
    for f in files {
        let key = std::fs::canonicalize(f).unwrap_or_else(|_| f.clone());
        if let Some(before) = named.insert(key, f) {
            let also = if before == f {
                String::new()
            } else {
                format!(" (as {} and {})", before.display(), f.display())
            };
            bail!(
                "{} is named twice{also}: its trials would count twice",
                f.display()
            );
        }
    }
    let mut tally = Tally::default();
    let mut seeds = SeedSet::default();
    let mut duplicates: Vec<(u64, String)> = Vec::new();
    let mut duplicate_count = 0u64;
    let mut sweeps: BTreeMap<(String, String), SweepSeen> = BTreeMap::new();
    let mut other_sweeps = 0u64;
    for path in files {
        let file = File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        let mut reader = BufReader::new(file);
        let mut buf = Vec::new();
        for line_no in 1u64.. {
            buf.clear();
            let n = reader
                .read_until(b'\n', &mut buf)
                .with_context(|| format!("{}:{line_no}: cannot read", path.display()))?;
            if n == 0 {
                break;
            }
            let at = format!("{}:{line_no}", path.display());
            let cut_short = buf.last() != Some(&b'\n');
            let record = parse_record(&buf).map_err(|e| {
                let hint = if cut_short {
                    " (the file's last line has no newline: was it cut short? run that shard again)"
                } else {
                    ""
                };
                anyhow::anyhow!("{at}{e}{hint}")
            })?;
            let Some(record) = record else { continue };
            if !seeds.insert(record.seed) {
                duplicate_count += 1;
                if duplicates.len() < DUPLICATES_LISTED {
                    duplicates.push((record.seed, at.clone()));
                }
                continue;
            }
            let key = (record.sweep.clone(), record.cell.clone());
            let full = sweeps.len() >= MAX_SWEEPS;
            match sweeps.get_mut(&key) {
                Some(s) => s.lines += 1,
                None if !full => {
                    sweeps.insert(
                        key,
                        SweepSeen {
                            first: at,
                            lines: 1,
                        },
                    );
                }
                None => other_sweeps += 1,
            }
            tally.add(record.into_result()?);
        }
    }
    if duplicate_count > 0 {
        let list: Vec<String> = duplicates
            .iter()
            .map(|(s, at)| format!("seed {s} again at {at}"))
            .collect();
        let more = duplicate_count - duplicates.len() as u64;
        bail!(
            "{duplicate_count} trial(s) repeat a seed already read, so the figures would count them twice: {}{}. Merge each shard's file once, and only shards of one sweep (the same --trials N --seed S and M)",
            list.join(", "),
            if more > 0 {
                format!(", and {more} more")
            } else {
                String::new()
            }
        );
    }
    let Some((lo, hi)) = seeds.bounds() else {
        bail!("no trials in {} file(s)", files.len());
    };

    if sweeps.len() + usize::from(other_sweeps > 0) > 1 {
        eprintln!("warning: the files hold trials of different sweeps; they are counted as one:");
        for ((sweep, cell), s) in &sweeps {
            eprintln!(
                "  {} trial(s) like {}: `{sweep}` on {cell}",
                s.lines, s.first
            );
        }
        if other_sweeps > 0 {
            eprintln!("  {other_sweeps} trial(s) of yet other sweeps");
        }
    }
    out!();
    out!(
        "trials     {} (seeds {}) from {} file(s)",
        tally.completed,
        seed_range(lo, hi),
        files.len()
    );
    let missing: u64 = seeds.gaps().map(|(a, b)| b - a + 1).sum();
    if missing > 0 {
        let gaps: Vec<String> = seeds
            .gaps()
            .take(GAPS_LISTED)
            .map(|(a, b)| seed_range(a, b))
            .collect();
        let more = seeds.gaps().count().saturating_sub(GAPS_LISTED);
        out!(
            "missing    {missing} seed(s) between {lo} and {hi}: {}{}",
            gaps.join(", "),
            if more > 0 {
                format!(" and {more} more gaps")
            } else {
                String::new()
            }
        );
    }
    match sweeps.len() {
        1 if other_sweeps == 0 => {
            let (sweep, cell) = sweeps.keys().next().cloned().unwrap_or_default();
            out!("sweep      {sweep}");
            out!("cell       {cell}");
        }
        _ => out!("sweep      several (see the warning)"),
    }
    outp!("{}", tally.figures_text());
    out!(
        "sim time   {:.0} s simulated in all (the wall time is each run's own)",
        tally.sim_total
    );
    outp!("{}", tally.failures_text());
    Ok(crate::trials::exit_code(&tally))
}

/// A line's record; `None` for a blank line. The error starts with `:col: ` or `: `, to follow
/// the file and line.
fn parse_record(bytes: &[u8]) -> Result<Option<TrialRecord>, String> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        format!(
            ":{}: not UTF-8 text (a trial record is one JSON object per line)",
            e.valid_up_to() + 1
        )
    })?;
    let text = text.trim_end_matches(['\n', '\r']);
    if text.trim().is_empty() {
        return Ok(None);
    }
    let record: TrialRecord = serde_json::from_str(text).map_err(|e| {
        let message = e.to_string();
        // serde_json ends its message with the position; ours comes first.
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let message = message.strip_suffix(&suffix).unwrap_or(&message);
        format!(":{}: not a trial record: {message}", e.column())
    })?;
    if Status::parse(&record.verdict).is_none_or(|s| s.as_str() != record.verdict) {
        return Err(format!(
            ": not a trial record: verdict `{}` is not one of idle, running, success, failure, skipped",
            record.verdict
        ));
    }
    if !(record.time_s.is_finite() && record.time_s >= 0.0) {
        return Err(format!(
            ": not a trial record: time_s {} is not a time in seconds",
            record.time_s
        ));
    }
    Ok(Some(record))
}

impl TrialRecord {
    fn into_result(self) -> anyhow::Result<TrialResult> {
        let status = Status::parse(&self.verdict).context("checked by parse_record")?;
        Ok(TrialResult {
            seed: self.seed,
            status,
            time_s: self.time_s,
            reason: self.reason,
            truth: self.truth,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_seeds_contiguously() {
        for n in [1u64, 2, 5, 6, 7, 100, 101] {
            for m in 1..=n.min(9) {
                let mut next = 10;
                for k in 1..=m {
                    let s = Shard { index: k, count: m }.seeds(10, n);
                    assert_eq!(s.first, next, "n {n} shard {k}/{m}");
                    assert!(s.count > 0, "n {n} shard {k}/{m} is empty");
                    assert!(s.count.abs_diff(n / m) <= 1);
                    next = s.first + s.count;
                }
                assert_eq!(next, 10 + n, "n {n} m {m}");
            }
        }
        // The last seed may be u64::MAX: no overflow.
        let s = Shard { index: 3, count: 3 }.seeds(u64::MAX - 5, 6);
        assert_eq!((s.first, s.count), (u64::MAX - 1, 2));
        assert_eq!(s.to_string(), format!("{}..{}", u64::MAX - 1, u64::MAX));
        assert_eq!(Shard::WHOLE.seeds(7, 1).to_string(), "7");
    }

    #[test]
    fn shard_parses_k_of_m_and_explains_what_is_wrong() {
        assert_eq!("2/8".parse(), Ok(Shard { index: 2, count: 8 }));
        for (bad, why) in [
            ("0/3", "K counts from 1"),
            ("4/3", "past M"),
            ("1/0", "at least 1"),
            ("3", "expected K/M"),
            ("a/3", "K `a` is not a whole number"),
            ("1/-2", "M `-2` is not a whole number"),
        ] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn seed_set_finds_repeats_and_gaps_in_few_ranges() {
        let mut s = SeedSet::default();
        for seed in [5, 3, 4, 9, 1, 10, 2] {
            assert!(s.insert(seed), "{seed}");
        }
        assert!(!s.insert(4) && !s.insert(10) && !s.insert(1));
        assert_eq!(s.ranges.len(), 2);
        assert_eq!(s.bounds(), Some((1, 10)));
        assert_eq!(s.gaps().collect::<Vec<_>>(), vec![(6, 8)]);
        assert!(s.insert(u64::MAX) && !s.insert(u64::MAX));
    }

    #[test]
    fn malformed_records_name_the_column_and_the_field() {
        let good = br#"{"seed":1,"verdict":"success","truth":null,"time_s":2.5,"reason":null}"#;
        assert!(parse_record(good).unwrap().is_some());
        assert!(parse_record(b"  \r\n").unwrap().is_none());
        for (bad, want) in [
            (
                &br#"{"seed":1,"verdict":"success""#[..],
                ":29: not a trial record: EOF",
            ),
            (
                br#"{"verdict":"success","time_s":1}"#,
                "missing field `seed`",
            ),
            (
                br#"{"seed":-1,"verdict":"success","time_s":1}"#,
                ":10: not a trial record",
            ),
            (
                br#"{"seed":1,"verdict":"great","time_s":1}"#,
                "verdict `great`",
            ),
            (
                br#"{"seed":1,"verdict":"success","time_s":-1}"#,
                "time_s -1",
            ),
            (b"\xff", ":1: not UTF-8"),
        ] {
            let e = parse_record(bad).map(|_| ()).unwrap_err();
            assert!(e.contains(want), "{}: {e}", String::from_utf8_lossy(bad));
            assert!(!e.contains(" at line "), "{e}");
        }
    }

    #[test]
    fn shell_words_quote_what_a_shell_would_split() {
        assert_eq!(shell_word("trees/a.yaml"), "trees/a.yaml");
        assert_eq!(shell_word("aim=[0, 1]"), "'aim=[0, 1]'");
        assert_eq!(shell_word("it's"), r"'it'\''s'");
        assert_eq!(shell_word(""), "''");
    }
}
