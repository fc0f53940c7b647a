//! `bt-run`: load, validate and run a behaviour tree (YAML, or BehaviorTree.CPP v4 XML).
//!
//! Exit codes: see [`EXIT_CODES`].

/// The exit codes, for `--help` and the README.
const EXIT_CODES: &str = "Exit codes:
  0  the root succeeded, or was skipped (its guards skipped it, so nothing failed);
     with --trials and merge: every trial succeeded by the tree's verdict and the
     simulator's truth (the `success` figure)
  1  the root failed; with --trials and merge: a trial failed or was misjudged
  2  invalid input (diagnostics on stderr)
  3  stopped before the root finished: --max-ticks (0 ticks nothing), Ctrl-C, SIGTERM or
     SIGHUP (the tree is halted and the summary printed; with --trials, of the trials done)";

/// Prints to stdout, ignoring a closed pipe (`bt-run ... | head` must not panic).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}
macro_rules! outp {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

mod formats;
mod monitor;
mod plugins;
mod record;
mod run;
mod signals;
mod sweep;
mod trials;

use anyhow::Context;
use clap::{Parser, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClockKind {
    /// Simulated time: advances by one tick period per tick, as fast as the CPU allows.
    Sim,
    /// Wall-clock time: ticks at --rate in real time.
    Wall,
}

/// The strategies a tree with a `strategy` input can be run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Baseline {
    /// The paper's force-guided exploration (the tree's default).
    Explore,
    /// Insert straight at the perceived hole position, to show why the exploration is needed.
    DirectInsert,
}

#[derive(Debug, Parser)]
#[command(
    name = "bt-run",
    version,
    about = "Load, validate and run a behaviour tree (YAML, or BehaviorTree.CPP v4 XML)",
    after_help = EXIT_CODES,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    disable_help_subcommand = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The tree file to run: YAML, or BehaviorTree.CPP v4 XML when it ends in `.xml`.
    #[arg(required_unless_present_any = ["list_kinds", "schema", "list_primitives", "cell_schema"])]
    pub tree: Option<PathBuf>,
    /// Run (or validate) this tree of the file instead of its `main:`.
    #[arg(long, value_name = "NAME")]
    pub main: Option<String>,
    /// Check the file and exit: 0 if valid, 2 with diagnostics if not. Every tree the file
    /// defines is checked (and its main tree, which may come from an include).
    #[arg(long)]
    pub validate: bool,
    /// Convert the tree file to FORMAT, write it to -o FILE, and exit. XML is BehaviorTree.CPP
    /// v4 with a TreeNodesModel for our kinds; includes are inlined.
    #[arg(long, value_enum, value_name = "FORMAT", requires = "output")]
    pub export: Option<formats::Format>,
    /// Where --export writes (`-` for stdout).
    #[arg(long, short = 'o', value_name = "FILE", requires = "export")]
    pub output: Option<PathBuf>,
    /// Write the tree as Graphviz DOT to FILE (`-` for stdout) and exit.
    #[arg(long, value_name = "FILE")]
    pub dot: Option<PathBuf>,
    /// Stop (exit 3) if the root has not finished after N ticks (0: tick nothing, exit 3).
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    pub max_ticks: u64,
    /// Tick rate in Hz.
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    pub rate: f64,
    /// Which clock the tree runs on.
    #[arg(long, value_enum, default_value_t = ClockKind::Sim)]
    pub clock: ClockKind,
    /// Set a blackboard entry of the main tree before running (repeatable); VALUE is YAML. A
    /// main-tree input `perception_error` is otherwise set from the cell's declared perception
    /// error (its `perception:` section, or a simulated tracker's error bound).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Write every event as one JSON object per line (format: docs/events.md).
    #[arg(long, value_name = "FILE.jsonl")]
    pub events: Option<PathBuf>,
    /// Serve a live view of the run to a browser: the tree, the primitives' timeline, each
    /// arm's force and position, the blackboard (docs/monitor.md). ADDR: PORT on 127.0.0.1, or
    /// HOST:PORT (0: a free port); without it 127.0.0.1:8765. Put it after the tree file, or
    /// write --monitor=ADDR.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = monitor::DEFAULT_ADDR)]
    pub monitor: Option<String>,
    /// Pace a simulated run: simulated seconds per wall-clock second (1: real time, 0.5: half
    /// speed, 0: as fast as the CPU allows). Default 1 with --monitor, else 0.
    #[arg(long, value_name = "FACTOR")]
    pub speed: Option<f64>,
    /// With --monitor: keep serving the page this many seconds after the run ends (default:
    /// until Ctrl-C).
    #[arg(long, value_name = "SECS", requires = "monitor")]
    pub linger: Option<f64>,
    /// How often --events and --monitor record each arm's force and tool position, and the
    /// blackboard when it changed, in Hz of the run's clock (0: never).
    #[arg(long, value_name = "HZ", default_value_t = 20.0)]
    pub sample_rate: f64,
    /// Write a Chrome trace-event file (open it in Perfetto): one span per node run.
    #[arg(long, value_name = "FILE.json")]
    pub trace: Option<PathBuf>,
    /// Draw the paper's time-line figure (one lane per arm, one box per primitive) as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub timeline: Option<PathBuf>,
    /// Print only errors: no banner, no live view and, for one run, no summary (the exit code
    /// is the outcome; with --trials the trials' summary is still printed).
    #[arg(long, short)]
    pub quiet: bool,
    /// Print every leaf result, also a condition re-checked with the same result every tick
    /// (by default such a run of repeats is said once, with its count).
    #[arg(long, short, conflicts_with = "quiet")]
    pub verbose: bool,
    /// Print the final blackboard after the run.
    #[arg(long)]
    pub blackboard: bool,
    /// Run the tree's `strategy` input as this baseline (same as `--set strategy=direct`).
    #[arg(long, value_enum, value_name = "STRATEGY")]
    pub baseline: Option<Baseline>,
    /// The cell to run on: which driver serves each device, and its parameters (see
    /// trees/cells/). Without it: the paper's simulated bimanual cell.
    #[arg(long, value_name = "FILE")]
    pub cell: Option<PathBuf>,
    /// Print the JSON Schema for cell files, and exit.
    #[arg(long)]
    pub cell_schema: bool,
    /// Run N independent trials (fresh perception errors each, seeds S..S+N-1) on every core,
    /// and report the success rate, task times and failure reasons.
    #[arg(long, value_name = "N")]
    pub trials: Option<u64>,
    /// The seed of the simulated cell (the first seed with --trials).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// With --trials: run only the K-th (from 1) of M contiguous slices of the seeds S..S+N-1,
    /// for a sweep over several machines (docs/sweeps.md).
    #[arg(long, value_name = "K/M", requires = "trials")]
    pub shard: Option<sweep::Shard>,
    /// With --trials: write one JSON line per trial as it finishes (seed, verdict, truth, task
    /// time, failure reason), for `bt-run merge` (docs/sweeps.md).
    #[arg(long, value_name = "FILE.jsonl", requires = "trials")]
    pub trials_out: Option<PathBuf>,
    /// Also search this directory for primitive plugins (repeatable; searched first).
    #[arg(long = "plugin-path", value_name = "DIR")]
    pub plugin_path: Vec<PathBuf>,
    /// Load this plugin library, wherever it is (repeatable).
    #[arg(long = "plugin", value_name = "FILE")]
    pub plugin: Vec<PathBuf>,
    /// Search only --plugin-path: not BT_PLUGIN_PATH, not the bt-run directory.
    #[arg(long)]
    pub no_plugin_discovery: bool,
    /// Do not use the standard primitives linked into bt-run (only plugins found or named).
    #[arg(long)]
    pub no_standard_primitives: bool,
    /// List every loaded primitive (taxonomy number, control mode, ports) and exit.
    #[arg(long)]
    pub list_primitives: bool,
    /// List every node kind with its ports, and exit.
    #[arg(long)]
    pub list_kinds: bool,
    /// Print the JSON Schema for tree files (with every loaded kind), and exit.
    #[arg(long)]
    pub schema: bool,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Replay a recorded run (`--events FILE.jsonl`) in the browser monitor, with a time
    /// slider (docs/monitor.md).
    Replay {
        /// The --events file.
        #[arg(value_name = "FILE.jsonl")]
        file: PathBuf,
        /// Where to serve the page: PORT on 127.0.0.1, or HOST:PORT; without it 127.0.0.1:8765.
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = monitor::DEFAULT_ADDR)]
        monitor: Option<String>,
        /// Keep serving this many seconds (default: until Ctrl-C).
        #[arg(long, value_name = "SECS")]
        linger: Option<f64>,
    },
    /// One summary of the trials in --trials-out files, as if one run had made them all.
    ///
    /// For the shards of a sweep (docs/sweeps.md). A malformed line, or a seed in two lines,
    /// is an error (exit 2); otherwise the exit code is that of one --trials run.
    Merge {
        /// The --trials-out files.
        #[arg(required = true, value_name = "FILE.jsonl")]
        files: Vec<PathBuf>,
    },
}

/// Whether to colour stderr: only on a terminal, and never with `NO_COLOR` set to anything
/// non-empty (no-color.org). tracing-subscriber colours by default, even into a pipe.
pub fn stderr_colour() -> bool {
    use std::io::IsTerminal as _;
    colour_wanted(
        std::io::stderr().is_terminal(),
        std::env::var_os("NO_COLOR"),
    )
}

fn colour_wanted(terminal: bool, no_color: Option<std::ffi::OsString>) -> bool {
    terminal && no_color.is_none_or(|v| v.is_empty())
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("BT_LOG")
                // Primitives' logs are events too: the live view shows them, so tracing does not
                // repeat them unless asked (`BT_LOG=bt_plugin=debug`).
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn,bt_plugin=off")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(stderr_colour())
        .init();
    let cli = Cli::parse();
    match real_main(&cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn real_main(cli: &Cli) -> anyhow::Result<ExitCode> {
    match &cli.command {
        Some(Command::Merge { files }) => return sweep::merge(files),
        Some(Command::Replay {
            file,
            monitor: addr,
            linger,
        }) => {
            let addr = addr.as_deref().unwrap_or(monitor::DEFAULT_ADDR);
            return monitor::replay(file, addr, *linger);
        }
        None => {}
    }
    monitor::check_number("--speed", cli.speed)?;
    monitor::check_number("--linger", cli.linger)?;
    if !(cli.sample_rate.is_finite() && cli.sample_rate >= 0.0) {
        anyhow::bail!(
            "--sample-rate {}: expected a rate in Hz of at least 0",
            cli.sample_rate
        );
    }
    if cli.speed.is_some() && cli.clock == ClockKind::Wall {
        anyhow::bail!("--speed paces the simulated clock; --clock wall runs in real time already");
    }
    if let Some(a) = &cli.monitor {
        monitor::parse_addr(a)?;
    }
    if cli.cell_schema {
        outp!("{}", cell_assembly::cell_schema_text());
        return Ok(ExitCode::SUCCESS);
    }
    // The cell exists before the kinds are registered: primitives reach devices through it.
    // Only a run connects to devices: listing, validating and drawing only check the cell file,
    // so `--validate` works away from the cell; trials build a fresh cell per trial.
    let connects = !(cli.validate
        || cli.dot.is_some()
        || cli.export.is_some()
        || cli.list_primitives
        || cli.list_kinds
        || cli.schema
        || cli.trials.is_some());
    let cell = if connects {
        Some(run::Cell::new(cli)?)
    } else {
        let file = run::cell_file(cli)?;
        if cli.trials.is_some() && !file.is_simulated() {
            anyhow::bail!(
                "--trials needs a simulated cell; `{}` has real or mock devices",
                file.name
            );
        }
        None
    };
    let (registry, plugins) = plugins::registry(cli, cell.as_ref().map(|c| c.shared.clone()))?;
    if cli.list_primitives {
        plugins::print_primitives(&plugins);
        return Ok(ExitCode::SUCCESS);
    }
    if cli.list_kinds {
        run::print_kinds(&registry);
        return Ok(ExitCode::SUCCESS);
    }
    if cli.schema {
        outp!("{}", bt_yaml::schema::tree_schema_text(&registry));
        return Ok(ExitCode::SUCCESS);
    }
    let path = cli.tree.as_ref().context("no tree file given")?;
    if let Some(to) = cli.export {
        return formats::export(cli, path, to, &registry);
    }
    run::check_rate(cli.rate)?;
    if let Some(n) = cli.trials
        && cli.seed.checked_add(n.saturating_sub(1)).is_none()
    {
        anyhow::bail!(
            "--seed {} with --trials {n} runs past the largest seed ({}): the last seed is S+N-1",
            cli.seed,
            u64::MAX
        );
    }
    if let (Some(n), Some(shard)) = (cli.trials, cli.shard)
        && shard.count > n
    {
        anyhow::bail!(
            "--shard {shard} with --trials {n}: more slices than trials would leave slices empty; use at most {n} slices"
        );
    }
    if cli.trials.is_some() {
        for (set, flag) in [
            (cli.events.is_some(), "--events"),
            (cli.trace.is_some(), "--trace"),
            (cli.timeline.is_some(), "--timeline"),
            (cli.clock == ClockKind::Wall, "--clock wall"),
            (cli.monitor.is_some(), "--monitor"),
        ] {
            if set {
                anyhow::bail!("{flag} records one run; it cannot be combined with --trials");
            }
        }
    }
    if cli.validate && cli.main.is_none() && cli.dot.is_none() {
        return Ok(match formats::validate(path, &registry) {
            Ok(trees) => {
                let list: Vec<String> = trees
                    .iter()
                    .map(|(n, k)| format!("`{n}` ({k} nodes)"))
                    .collect();
                eprintln!("{}: valid: {}", path.display(), list.join(", "));
                ExitCode::SUCCESS
            }
            Err(diags) => {
                eprint!("{}", bt_yaml::render(&diags));
                ExitCode::from(2)
            }
        });
    }
    let mut loaded = match formats::load(path, &registry, cli.main.as_deref()) {
        Ok(l) => l,
        Err(diags) => {
            eprint!("{}", bt_yaml::render(&diags));
            return Ok(ExitCode::from(2));
        }
    };
    if !loaded.warnings.is_empty() {
        eprint!("{}", bt_yaml::render(&loaded.warnings));
    }
    if let Some(dot) = &cli.dot {
        let text = bt_yaml::dot::tree_to_dot(&loaded.tree);
        if dot.as_os_str() == "-" {
            out!("{text}");
        } else {
            std::fs::write(dot, text).with_context(|| format!("cannot write {}", dot.display()))?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    if cli.validate {
        eprintln!(
            "{}: valid ({} nodes, main tree `{}`)",
            path.display(),
            loaded.tree.len(),
            loaded.library.main
        );
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(n) = cli.trials {
        if n == 0 {
            anyhow::bail!("--trials must be at least 1");
        }
        // Once here, so that a bad --set is reported before any trial starts.
        let declared = run::cell_file(cli)?
            .declared_perception()
            .map(|p| p.position_error);
        if let Err(e) = run::apply_sets_to(cli, &loaded.library, &mut loaded.tree, declared) {
            eprintln!("error: {e:#}");
            return Ok(ExitCode::from(2));
        }
        return trials::run_trials(cli, &loaded.library, n);
    }
    let cell = cell.context("the cell is built for a run")?;
    run::run(cli, loaded, cell)
}

#[cfg(test)]
mod tests {
    use super::colour_wanted;

    #[test]
    fn colour_only_on_a_terminal_without_no_color() {
        assert!(colour_wanted(true, None));
        assert!(colour_wanted(true, Some("".into())));
        assert!(!colour_wanted(true, Some("1".into())));
        assert!(!colour_wanted(true, Some("false".into())));
        assert!(!colour_wanted(false, None));
    }
}
