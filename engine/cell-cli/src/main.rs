//! `bt-cell`: check a cell file against its devices (`probe`), stand in for its real devices
//! on loopback (`emulate`), plan an arm's identification trajectory (`identify plan`), or
//! optimise the arms' base distance (`workspace`).
//!
//! Exit codes: see [`PROBE_EXIT_CODES`] and [`EMULATE_HELP`] (also shown by `--help`).

/// Prints to stdout, ignoring a closed pipe (`bt-cell probe ... | head` must not panic).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod devices;
mod emulate;
mod emulate_sim;
mod identify;
mod identify_run;
mod identify_wall;
mod probe;
mod workspace;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

const PROBE_EXIT_CODES: &str = "Exit codes:
  0  every real device answered (or the cell has none)
  1  a real device did not answer (each one is named, with the error)
  2  invalid input: the cell file (file:line:col) or an option";

const EMULATE_HELP: &str = "Three modes, by the cell file:
  every device `sim` (trees/cells/paper_sim.yaml)
           the emulated cell: the simulated cell (the file's `sim` section, else the paper's;
           --seed) run in real time and served over the real protocols on 127.0.0.1, on the
           ports of trees/cells/paper_emulated.yaml (point a cell's real drivers at them with
           that file)
  --sim    the same, on the real devices the file names (bcap, netft, robotiq, natnet) at its
           loopback addresses and ports: `bt-cell emulate trees/cells/paper_emulated.yaml --sim`;
           its sim and mock devices are not served
  neither  scripted emulators for the file's netft and robotiq devices (below)

The emulated cell serves, driven by the simulation (docs/cells.md, \"The emulated cell\"):
  bcap     an RC8 per arm (b-CAP over TCP): slvMove joint targets (slave mode) drive the
           simulated arm through its servo (velocity and acceleration limits, 15 ms lag); the
           joints reported are the simulated arm's
  netft    a Net F/T per arm (RDT at 1 kHz, READCALINFO, netftapi2.xml): the simulated
           sensor's reading (the tool's weight, contact, noise, offset)
  robotiq  a 2F-85 per arm (Modbus RTU over TCP, or a pty with --pty): action requests drive
           the simulated gripper (width, speed, force); gPO and gOBJ are its width and object
           detection
  natnet   Motive (NatNet 4.1, unicast, 120 Hz): the simulated tracker's pin and stick (its
           error, 50 Hz), in Motive's y-up frame
  The simulation advances on the wall clock in 1 ms periods on its own thread; more than 100 ms
  behind, it restarts from now (a warning says so). At the end a line gives the simulated and
  the wall time, the stalls and the commands taken.

What the scripted emulators play:
  netft    an ATI Net F/T box (RDT at 1 kHz, READCALINFO, netftapi2.xml with serial number
           EMULATED-<ROLE>): a constant wrench, the weight of the tool after the sensor
           (devices.<role>.tool.mass, else 0.9 kg) along +z of the sensor (its z axis points to
           the tool hanging below it), plus uniform noise of +/-0.05 N and +/-0.002 N*m drawn
           anew every 10 ms; the cell's given calibration, else 1000000 counts per N and per N*m
  robotiq  a Robotiq 2F-85 (Modbus RTU over TCP, or over a pty with --pty) on the cell's slave
           id: open fingers, nothing between them, activates in 50 ms when asked

Only loopback addresses (127.0.0.0/8, ::1, localhost) are served: any other is refused before
a socket is opened.

Exit codes:
  0  stopped by Ctrl-C, SIGTERM, SIGHUP or --for
  1  an emulator could not start (a port in use, a port below 1024 without privilege, ...)
  2  invalid input: the cell file, an address that is not loopback, a serial device without
     --pty, or an option";

#[derive(Debug, Parser)]
#[command(
    name = "bt-cell",
    version,
    about = "Check a cell file against its devices, emulate its devices on loopback, or plan an identification trajectory"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Connect to every real device of the cell and print what it is and how fast it answers.
    /// Nothing moves: the gripper is not activated.
    #[command(after_help = PROBE_EXIT_CODES)]
    Probe {
        /// The cell file (see trees/cells/).
        cell: PathBuf,
        /// How long to measure each device's stream or poll rate, s (0 < S <= 60).
        #[arg(long, value_name = "S", default_value = "1.0", value_parser = parse_seconds_60)]
        seconds: f64,
    },
    /// Serve a loopback emulator for every real device of the cell, scripted or driven by the
    /// simulated cell (`--sim`, or a simulated cell file), until Ctrl-C or SIGTERM.
    #[command(after_help = EMULATE_HELP)]
    Emulate {
        /// The cell file (see trees/cells/).
        cell: PathBuf,
        /// Serve a `serial:` gripper on a new pseudo-terminal and print its path (a serial
        /// device cannot be emulated at a fixed path such as /dev/ttyUSB0).
        #[arg(long)]
        pty: bool,
        /// Stop by itself after this many seconds (0 < S <= 86400).
        #[arg(long = "for", value_name = "S", value_parser = parse_seconds_day)]
        for_seconds: Option<f64>,
        /// Drive the devices the file names with the simulated cell (the emulated cell), at the
        /// file's addresses: `bt-cell emulate trees/cells/paper_emulated.yaml --sim`. Implied
        /// for a file whose devices are all `sim`.
        #[arg(long)]
        sim: bool,
        /// The simulated cell's seed (its sensor offsets, tracker errors, noise).
        #[arg(long, value_name = "N", default_value_t = 1)]
        seed: u64,
    },
    /// The paper's workspace optimisation: each arm's reachability and manipulability over a
    /// grid, and the base distance d that optimises the shared workspace; prints `d = X.XXX m`.
    #[command(after_help = WORKSPACE_HELP)]
    Workspace {
        /// The cell file (see trees/cells/).
        cell: PathBuf,
        /// Cells across each arm's reach in x and y (N/2 in z), 4..=200.
        #[arg(long, value_name = "N", default_value_t = 30, value_parser = clap::value_parser!(u16).range(4..=200))]
        grid: u16,
        /// The region: the table-top slab (0 < z < 0.3 m above the table) or all above it.
        #[arg(long, value_enum, default_value_t = workspace::Region::Slab)]
        region: workspace::Region,
        /// The tool orientations tried at each position.
        #[arg(long, value_enum, default_value_t = workspace::OrientationChoice::Sampled)]
        orientations: workspace::OrientationChoice,
        /// The half-width of the smoothing of the objective in d, m: d is the maximum of J
        /// smoothed over ±W (J's top is flat to 1e-4 over a few cm).
        #[arg(long, value_name = "W", default_value_t = workspace_analysis::DEFAULT_SMOOTHING, value_parser = parse_positive)]
        smoothing: f64,
        /// Draw the paper's Fig. 3 (each arm's normalised reachability and the intersection,
        /// seen from above, at the optimal d) as SVG.
        #[arg(long, value_name = "FIG.svg")]
        svg: Option<PathBuf>,
    },
    /// Identify the end-effector's inertial parameters: `plan` the excitation trajectory,
    /// `run` it and estimate, `check` a payload on another trajectory.
    Identify {
        #[command(subcommand)]
        command: IdentifyCommand,
    },
}

#[derive(Debug, Subcommand)]
enum IdentifyCommand {
    /// Optimise the excitation trajectory of one arm (d-optimal for the end-effector's ten
    /// inertial parameters and the sensor's bias) and write it as a bt-excitation-v1 file.
    #[command(after_help = IDENTIFY_HELP)]
    Plan {
        /// The cell file (see trees/cells/).
        cell: PathBuf,
        /// The arm's role: `left` or `right`.
        #[arg(long, value_name = "ROLE")]
        arm: String,
        /// The planner's seed (the same seed gives the same trajectory).
        #[arg(long, value_name = "N", default_value_t = 1)]
        seed: u64,
        /// Where to write the trajectory (default: excitation_<ROLE>.json).
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: Option<PathBuf>,
        /// Also draw the joint trajectories over one period (the paper's Fig. 4) as SVG.
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
        /// Bound the tool point's speed, m/s (0 < V <= 5). Without it only the joint limits
        /// bound the motion.
        #[arg(long, value_name = "V", value_parser = parse_tool_speed)]
        max_tool_speed: Option<f64>,
        /// The rate the trajectory is streamed and the sensor recorded at, Hz (1..=10000): the
        /// predicted errors assume one period of samples at this rate.
        #[arg(long, value_name = "HZ", default_value = "1000", value_parser = parse_rate)]
        sample_rate: f64,
        /// The clearance every pair of the cell's collision model keeps (the arm's links and
        /// tool against the table, the parts, itself and the other arm at rest), m (0..=0.2).
        #[arg(long, value_name = "M", default_value = "0.02", value_parser = parse_margin)]
        collision_margin: f64,
        /// The series' base frequency, Hz (the paper's 0.1: one period is 10 s). A higher one
        /// gives a shorter trajectory (a quick test), with less time to excite the parameters.
        #[arg(long, value_name = "HZ", default_value = "0.1", value_parser = parse_base_frequency)]
        base_frequency: f64,
    },
    /// Execute a trajectory on the cell (simulated, emulated or real), record the joints and
    /// the F/T sensor, and estimate the end-effector's inertial parameters and the sensor's
    /// bias.
    #[command(after_help = RUN_HELP)]
    Run {
        /// The cell file (see trees/cells/).
        cell: PathBuf,
        /// The arm's role: `left` or `right`.
        #[arg(long, value_name = "ROLE")]
        arm: String,
        /// The bt-excitation-v1 trajectory (`identify plan`).
        trajectory: PathBuf,
        /// Where to write the payload (default: payload_<ROLE>.yaml).
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: Option<PathBuf>,
        /// The simulated cell's seed (its sensor offsets and noise).
        #[arg(long, value_name = "N", default_value_t = 1)]
        seed: u64,
        /// Periods of the trajectory to execute (1..=5; the stacked regressor of one period at
        /// 1 kHz is 63,000 x 16).
        #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=5))]
        periods: u32,
        /// Move a real cell's arm (one whose arm or sensor is not on loopback): without it such
        /// a cell is refused after the trajectory is checked. Not needed for the emulated cell.
        #[arg(long)]
        execute: bool,
        /// The zero-phase low-pass of the joint positions before they are differentiated, Hz
        /// (default: 20 on a simulated cell, 5 on the wall clock).
        #[arg(long, value_name = "HZ", value_parser = parse_cutoff)]
        cutoff: Option<f64>,
        /// Also write the recording the estimate uses (the uniform 1 kHz grid: t, used, the six
        /// joints, the raw wrench) as CSV.
        #[arg(long, value_name = "FILE.csv")]
        save_recording: Option<PathBuf>,
    },
    /// Check a payload against a recording of another trajectory: the residual of the
    /// measured wrench less the payload's prediction.
    #[command(after_help = CHECK_HELP)]
    Check {
        /// The cell file (see trees/cells/).
        cell: PathBuf,
        /// The arm's role: `left` or `right`.
        #[arg(long, value_name = "ROLE")]
        arm: String,
        /// The bt-excitation-v1 trajectory to validate on.
        trajectory: PathBuf,
        /// The payload file (`identify run`'s output, `payload: {mass, com, inertia}`).
        #[arg(long, value_name = "FILE")]
        payload: PathBuf,
        /// The simulated cell's seed.
        #[arg(long, value_name = "N", default_value_t = 1)]
        seed: u64,
        /// Periods of the trajectory to execute (1..=5; the stacked regressor of one period at
        /// 1 kHz is 63,000 x 16).
        #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=5))]
        periods: u32,
        /// Move a real cell's arm (one whose arm or sensor is not on loopback): without it such
        /// a cell is refused after the trajectory is checked. Not needed for the emulated cell.
        #[arg(long)]
        execute: bool,
        /// The zero-phase low-pass of the joint positions before they are differentiated, Hz
        /// (default: 20 on a simulated cell, 5 on the wall clock).
        #[arg(long, value_name = "HZ", value_parser = parse_cutoff)]
        cutoff: Option<f64>,
        /// Also write the recording the estimate uses (the uniform 1 kHz grid: t, used, the six
        /// joints, the raw wrench) as CSV.
        #[arg(long, value_name = "FILE.csv")]
        save_recording: Option<PathBuf>,
        /// The largest acceptable force residual, RMS, N.
        #[arg(long, value_name = "N", default_value = "0.1", value_parser = parse_positive)]
        max_force_rms: f64,
        /// The largest acceptable torque residual, RMS, N·m.
        #[arg(long, value_name = "NM", default_value = "0.01", value_parser = parse_positive)]
        max_torque_rms: f64,
    },
}

const WORKSPACE_HELP: &str =
    "Reachable: the closed-form IK has an in-limit branch for the orientation;
normalised reachability is the fraction of the orientation set reached. Quality: w/P (Yoshikawa
over Dubey) at the best branch. The objective, its weight and why not the paper's literal
reading: docs/kinematics.md, \"Workspace optimisation\". Collisions are not considered.

Exit codes:
  0  done
  1  the figure could not be written
  2  invalid input: the cell file (file:line:col) or an option";

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("must be a positive number, got `{s}`")),
    }
}

const RUN_HELP: &str =
    "On a simulated cell (every device `sim`; the file's sim section, else the paper's): the arm
moves to q(0), then q(t) is streamed every 1 ms (Arm::servo_joints) over the periods, and the
measured joints and the raw F/T reading are recorded every period, with 0.2 s at rest before
and 0.3 s after.

On a cell of real-protocol devices (the role's arm over b-CAP, its sensor over Net F/T):
checked first against the arm's declared limits and the cell's servo rules (joint position,
speed and acceleration limits, the tool point's declared linear speed, the workspace box);
a cell not on loopback is real hardware and runs only with --execute (the emulated cell,
`bt-cell emulate --sim`, is on loopback). Only the role's arm and sensor are connected; the
arm moves to q(0), q(t) is streamed at the controller's cycle (8 ms) on the wall clock, every
F/T reading and joint state is recorded with its driver's stamp, 0.5 s at rest before and
after, and the recording is resampled on those stamps to 1 kHz (joints by a cubic spline),
masking the stretches around lost or frozen readings. Ctrl-C stops the arm.

The estimate: joint velocities and accelerations by a zero-phase 2nd-order Butterworth
(--cutoff: 20 Hz on a simulated cell, 5 Hz on the wall clock) and central differences, the sensor's motion by Newton-Euler, then the 10
inertial parameters and the 6 sensor biases by weighted least squares through the SVD
(docs/force-control.md, \"Identification\"). The payload file's `payload:` section goes under
devices.<role>: in a cell file.

Exit codes:
  0  identified, the payload file written
  1  refused (a parameter the trajectory did not excite, named; a physically impossible
     result), the trajectory could not be executed (a limit, the workspace, a contact, a
     device fault), or a file could not be written
  2  invalid input: the cell file or the trajectory file (located), the arm's role, an
     option, a cell whose devices cannot be identified on (mock), or a real cell without
     --execute";

const CHECK_HELP: &str =
    "The trajectory is executed and recorded as by `identify run` (use another trajectory than
the one identified on: another --seed of `identify plan`). The payload's predicted wrench is
subtracted from the recording, and the best constant bias with it; what is left is compared
with the bounds.

Exit codes:
  0  the residual is within the bounds
  1  it is not (the payload is wrong), or the trajectory could not be executed
  2  invalid input: the cell, trajectory or payload file (located), the arm's role, an option,
     a cell whose devices cannot be identified on (mock), or a real cell without --execute";

const IDENTIFY_HELP: &str =
    "The trajectory: per joint five harmonics of 0.1 Hz, from rest to rest (docs/force-control.md,
\"Excitation trajectories\"). Constraints: joint limits less 0.05 rad, the arm's speed and
acceleration limits, flange and tool point 5 cm above the table plane, the tool point inside
the workspace box the host enforces (devices.<role>.workspace, or the simulator's), and the cell's
collision model (the arm's links and tool against the table, the parts, itself and the other
arm at rest) kept --collision-margin apart: measured at every 3rd of the 150 samples while
optimising, certified on the result at 600 samples per period and in between. Printed: log
det of the information matrix, the condition number, each parameter's predicted standard
error, the joint speeds and accelerations used against the limits, and the result's minimum
collision clearance with the closest pair.

Exit codes:
  0  planned, the file written
  1  no trajectory meets the constraints (or none is certified clear of collisions), or a file
     could not be written
  2  invalid input: the cell file (file:line:col), the arm's role, or an option";

fn parse_tool_speed(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 5.0 => Ok(v),
        _ => Err(format!("must be a speed in (0, 5] m/s, got `{s}`")),
    }
}

fn parse_base_frequency(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1.0 => Ok(v),
        _ => Err(format!("must be a frequency in (0, 1] Hz, got `{s}`")),
    }
}

fn parse_cutoff(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (1.0..=100.0).contains(&v) => Ok(v),
        _ => Err(format!("must be a frequency in [1, 100] Hz, got `{s}`")),
    }
}

fn parse_margin(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=0.2).contains(&v) => Ok(v),
        _ => Err(format!("must be a distance in [0, 0.2] m, got `{s}`")),
    }
}

fn parse_rate(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (1.0..=10_000.0).contains(&v) => Ok(v),
        _ => Err(format!("must be a rate in [1, 10000] Hz, got `{s}`")),
    }
}

fn parse_seconds(s: &str, max: f64) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number of seconds, got `{s}`"))?;
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(v)
    } else {
        Err(format!(
            "must be a number of seconds in (0, {max}], got `{s}`"
        ))
    }
}

fn parse_seconds_60(s: &str) -> Result<f64, String> {
    parse_seconds(s, 60.0)
}

fn parse_seconds_day(s: &str) -> Result<f64, String> {
    parse_seconds(s, 86_400.0)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Probe { cell, seconds } => probe::run(cell, *seconds),
        Command::Emulate {
            cell,
            pty,
            for_seconds,
            sim,
            seed,
        } => emulate_sim::emulate(cell, *pty, *for_seconds, *sim, *seed),
        Command::Workspace {
            cell,
            grid,
            region,
            orientations,
            smoothing,
            svg,
        } => workspace::workspace_command(&workspace::WorkspaceRequest {
            cell,
            grid: usize::from(*grid),
            region: *region,
            orientations: match orientations {
                workspace::OrientationChoice::Down => workspace_analysis::Orientations::Down,
                workspace::OrientationChoice::Sampled => workspace_analysis::Orientations::Sampled,
            },
            smoothing: *smoothing,
            svg: svg.as_deref(),
        }),
        Command::Identify {
            command:
                IdentifyCommand::Plan {
                    cell,
                    arm,
                    seed,
                    output,
                    plot,
                    max_tool_speed,
                    sample_rate,
                    collision_margin,
                    base_frequency,
                },
        } => identify::plan_command(&identify::PlanRequest {
            cell,
            arm,
            seed: *seed,
            output: output.as_deref(),
            plot: plot.as_deref(),
            max_tool_speed: *max_tool_speed,
            sample_rate_hz: *sample_rate,
            collision_margin: *collision_margin,
            base_frequency_hz: *base_frequency,
        }),
        Command::Identify {
            command:
                IdentifyCommand::Run {
                    cell,
                    arm,
                    trajectory,
                    output,
                    seed,
                    periods,
                    execute,
                    cutoff,
                    save_recording,
                },
        } => identify_run::run_command(&identify_run::RunRequest {
            cell,
            arm,
            trajectory,
            seed: *seed,
            periods: *periods,
            output: output.as_deref(),
            check: None,
            execute: *execute,
            cutoff_hz: *cutoff,
            save_recording: save_recording.as_deref(),
        }),
        Command::Identify {
            command:
                IdentifyCommand::Check {
                    cell,
                    arm,
                    trajectory,
                    payload,
                    seed,
                    periods,
                    max_force_rms,
                    max_torque_rms,
                    execute,
                    cutoff,
                    save_recording,
                },
        } => identify_run::run_command(&identify_run::RunRequest {
            cell,
            arm,
            trajectory,
            seed: *seed,
            periods: *periods,
            output: None,
            execute: *execute,
            cutoff_hz: *cutoff,
            save_recording: save_recording.as_deref(),
            check: Some(identify_run::CheckBounds {
                payload,
                max_force_rms: *max_force_rms,
                max_torque_rms: *max_torque_rms,
            }),
        }),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Loads the cell file; a parse error is invalid input (exit 2), printed with its location.
fn load(path: &std::path::Path) -> anyhow::Result<cell_assembly::CellFile> {
    cell_assembly::CellFile::load(path).map_err(anyhow::Error::new)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_are_validated() {
        assert_eq!(parse_seconds_60("0.5"), Ok(0.5));
        assert_eq!(parse_seconds_60("60"), Ok(60.0));
        for bad in ["0", "-1", "61", "NaN", "inf", "fast", ""] {
            let e = parse_seconds_60(bad).unwrap_err();
            assert!(e.contains("seconds"), "{bad}: {e}");
        }
        assert_eq!(parse_seconds_day("3600"), Ok(3600.0));
        assert!(parse_seconds_day("86401").is_err());
    }

    #[test]
    fn the_cli_is_well_formed() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
