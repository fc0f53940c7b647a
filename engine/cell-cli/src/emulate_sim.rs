//! `bt-cell emulate` with the simulator behind the protocols (the emulated cell,
//! `emulated-cell`): a simulated cell file, or any cell file with `--sim`.
//!
//! Which mode a file gets:
//! - every device `sim` (e.g. `trees/cells/paper_sim.yaml`): the simulated cell (the file's
//!   `sim` section, or the paper's), served on the fixed port plan of
//!   `trees/cells/paper_emulated.yaml`;
//! - `--sim`: the real devices the file names (`bcap`, `netft`, `robotiq`, `natnet`), at the
//!   file's loopback addresses and ports, driven by the simulated cell; `sim` and `mock` devices
//!   are not served;
//! - otherwise: the scripted emulators of [`crate::emulate`].
//!
//! The `--sim` plan comes from `emulated_cell::plan::read_cell_file`, which lists every device
//! the emulators cannot serve at once (`cell_assembly::CellFile` stops at the first error).

use crate::emulate::{STOP, install_stop_handler};
use anyhow::{Context, anyhow};
use driver_sim::{SimCell, SimConfig};
use emulated_cell::plan::read_cell_file;
use emulated_cell::{EmulatedCell, ServePlan};
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// `bt-cell emulate CELL [--sim] [--seed N] [--pty] [--for S]`.
pub fn emulate(
    path: &Path,
    pty: bool,
    for_seconds: Option<f64>,
    sim: bool,
    seed: u64,
) -> anyhow::Result<ExitCode> {
    let loaded = cell_assembly::CellFile::load(path);
    match &loaded {
        Ok(cell) if cell.is_simulated() => {
            let mut plan = ServePlan::paper_emulated();
            if pty {
                plan = plan.with_ptys();
            }
            let config = cell.sim.clone().unwrap_or_else(SimConfig::paper);
            return serve(
                path,
                config,
                &plan,
                seed,
                for_seconds,
                "the ports of trees/cells/paper_emulated.yaml",
            );
        }
        Ok(_) if !sim => return crate::emulate::run(path, pty, for_seconds),
        Err(e) if !sim => {
            let m = e.to_string();
            return Err(if m.contains("`bcap`") || m.contains("`natnet`") {
                anyhow!("{m}\n(bcap and natnet devices are served by the emulated cell: add --sim)")
            } else {
                anyhow!("{m}")
            });
        }
        _ => {}
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the cell file {}", path.display()))?;
    let file = read_cell_file(&text, pty).map_err(|errors| {
        anyhow!(
            "{}: cannot emulate:\n  {}",
            path.display(),
            errors.join("\n  ")
        )
    })?;
    if file.plan.is_empty() {
        out!(
            "{}: no real device to serve (only sim and mock devices)",
            path.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let config = file
        .sim
        .or_else(|| loaded.ok().and_then(|c| c.sim))
        .unwrap_or_else(SimConfig::paper);
    serve(
        path,
        config,
        &file.plan,
        seed,
        for_seconds,
        "the file's addresses",
    )
}

fn serve(
    path: &Path,
    config: SimConfig,
    plan: &ServePlan,
    seed: u64,
    for_seconds: Option<f64>,
    where_: &str,
) -> anyhow::Result<ExitCode> {
    let sim = SimCell::new(config, seed)
        .map_err(|e| anyhow!("{}: the simulated cell: {e}", path.display()))?;
    // Installed before anything binds, so a signal during start-up still stops cleanly.
    install_stop_handler();
    let cell = match EmulatedCell::start(sim, plan) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    out!(
        "{}: the simulated cell (seed {seed}) in real time, behind the real protocols on {where_}",
        path.display()
    );
    for e in cell.endpoints() {
        out!("{e}");
    }
    let until = match for_seconds {
        Some(s) => format!("for {s} s, or until Ctrl-C or SIGTERM"),
        None => "until Ctrl-C or SIGTERM".to_string(),
    };
    let n = cell.endpoints().len();
    out!(
        "emulating {n} device{} {until}",
        if n == 1 { "" } else { "s" }
    );
    let deadline = for_seconds.map(|s| Instant::now() + Duration::from_secs_f64(s));
    let mut stalls = 0;
    while !STOP.load(Ordering::SeqCst) && deadline.is_none_or(|d| Instant::now() < d) {
        std::thread::sleep(Duration::from_millis(20));
        let s = cell.stats();
        if s.stalls > stalls {
            stalls = s.stalls;
            eprintln!(
                "warning: the simulation fell more than {} ms behind the wall clock and restarted from now ({} stall{} so far, {:.3} s skipped)",
                emulated_cell::MAX_CATCH_UP.as_millis(),
                s.stalls,
                if s.stalls == 1 { "" } else { "s" },
                s.skipped.as_secs_f64()
            );
        }
    }
    let why = if STOP.load(Ordering::SeqCst) {
        "a signal"
    } else {
        "--for"
    };
    // The simulator's truth, to judge a run's verdict against (the tree's own is not evidence).
    let truth = match cell.sim().pin_inserted() {
        Some(h) => format!("the pin is inserted in hole {h} and released"),
        None => "the pin is not inserted in a hole".to_string(),
    };
    let s = cell.stop();
    out!("truth: {truth} (simulator)");
    out!(
        "stopping the emulated cell ({why}): simulated {:.3} s in {:.3} s of wall time, {} stall{} ({:.3} s skipped), largest lag {:.1} ms",
        s.simulated.as_secs_f64(),
        s.wall.as_secs_f64(),
        s.stalls,
        if s.stalls == 1 { "" } else { "s" },
        s.skipped.as_secs_f64(),
        s.max_lag.as_secs_f64() * 1e3
    );
    out!(
        "commands: arm joint targets left {} right {} (refused {} and {}), gripper commands left {} right {} (refused {} and {})",
        s.arm_targets[0],
        s.arm_targets[1],
        s.arm_refused[0],
        s.arm_refused[1],
        s.gripper_commands[0],
        s.gripper_commands[1],
        s.gripper_refused[0],
        s.gripper_refused[1]
    );
    if let Some(r) = &s.last_arm_refusal {
        out!("last refused arm target: {r}");
    }
    Ok(ExitCode::SUCCESS)
}
