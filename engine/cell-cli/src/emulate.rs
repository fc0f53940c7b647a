//! `bt-cell emulate`: a loopback emulator for every real device of a cell, on the addresses and
//! ports the cell file gives, until a signal or `--for`.
//!
//! Everything is checked first ([`plan`], which opens nothing): an address that is not loopback
//! is refused before any socket exists, so a cell file pointing at the lab's network cannot make
//! this serve (or answer) on it.

use crate::devices::{Backend, Device, devices};
use anyhow::bail;
use cell_assembly::CellFile;
use cell_assembly::backends::netft::{NetFtCalibration, NetFtSettings};
use cell_assembly::backends::robotiq::RobotiqSettings;
use driver_api::Wrench;
use driver_netft::Calibration;
use driver_netft::emulator::{EmulatorBind, EmulatorConfig, EmulatorIdentity, NetFtEmulator};
use driver_robotiq::emulator::{EmulatorConfig as GripperEmulatorConfig, GripperEmulator};
use emulated_cell::plan::loopback_socket;
use nalgebra::Vector3;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Set by Ctrl-C, SIGTERM or SIGHUP (the handler is [`install_stop_handler`]).
pub(crate) static STOP: AtomicBool = AtomicBool::new(false);

/// Makes Ctrl-C, SIGTERM and SIGHUP set [`STOP`]; a refusal is a warning.
pub(crate) fn install_stop_handler() {
    if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
        eprintln!("warning: cannot handle Ctrl-C and SIGTERM ({e}); they will kill bt-cell");
    }
}

/// The tool's mass when the cell file does not say it: the paper's Gamma + 2F-85 stack.
const DEFAULT_TOOL_MASS: f64 = 0.9;
const G: f64 = 9.806_65;
/// Half-widths of the uniform noise on the emulated wrench.
const FORCE_NOISE: f64 = 0.05;
const TORQUE_NOISE: f64 = 0.002;
/// How often the noise is drawn anew, and the stop flag checked.
const TICK: Duration = Duration::from_millis(10);

/// What to start for one device.
#[derive(Debug, Clone, PartialEq)]
pub enum Plan {
    Netft {
        path: String,
        bind: EmulatorBind,
        config: EmulatorConfig,
        /// The constant part of the wrench (the tool's weight).
        weight: Wrench,
    },
    RobotiqTcp {
        path: String,
        addr: SocketAddr,
        config: GripperEmulatorConfig,
    },
    RobotiqPty {
        path: String,
        serial: PathBuf,
        baud: u32,
        config: GripperEmulatorConfig,
    },
}

/// Checks every real device and says what to start; opens nothing. The errors name each device
/// that cannot be emulated, and why.
pub fn plan(cell: &CellFile, pty: bool) -> Result<Vec<Plan>, Vec<String>> {
    let mut plans = Vec::new();
    let mut errors = Vec::new();
    for d in devices(cell) {
        let r = match d.backend {
            Backend::Sim | Backend::Mock => continue,
            Backend::Netft(s) => plan_netft(&d, s),
            Backend::Robotiq(s) => plan_robotiq(&d, s, pty),
            Backend::Bcap(_) | Backend::Natnet(_) => Err(
                "the RC8 and NatNet emulators are served behind the simulator: add --sim"
                    .to_string(),
            ),
        };
        match r {
            Ok(p) => plans.push(p),
            Err(e) => errors.push(format!("{}: {e}", d.path())),
        }
    }
    if errors.is_empty() {
        Ok(plans)
    } else {
        Err(errors)
    }
}

const LOOPBACK_ONLY: &str =
    "the emulator serves only loopback addresses (127.0.0.0/8, ::1 or localhost)";

fn plan_netft(d: &Device<'_>, s: &NetFtSettings) -> Result<Plan, String> {
    if !s.address.is_loopback() {
        return Err(format!(
            "address {} is not loopback: {LOOPBACK_ONLY}; for an emulated box put `address: 127.0.0.1` in the cell file",
            s.address
        ));
    }
    let calibration = match (s.calibration, s.counts_per_force, s.counts_per_torque) {
        // The driver will use these factors without asking: the emulator must count with them.
        (NetFtCalibration::Given, Some(f), Some(t)) => Calibration::si(f, t),
        _ => EmulatorConfig::default().calibration,
    };
    let mass = d
        .arm
        .and_then(|a| a.tool)
        .map_or(DEFAULT_TOOL_MASS, |t| t.mass);
    Ok(Plan::Netft {
        path: d.path(),
        bind: EmulatorBind {
            ip: s.address,
            rdt_port: s.rdt_port,
            calinfo_port: s.calinfo_port,
            http_port: s.http_port,
        },
        config: EmulatorConfig {
            calibration,
            identity: EmulatorIdentity {
                serial_number: format!("EMULATED-{}", d.role.to_ascii_uppercase()),
                configuration_name: format!("emulated {}", d.path()),
                ..EmulatorIdentity::default()
            },
            ..EmulatorConfig::default()
        },
        // The sensor's z axis points to the tool, which hangs below it.
        weight: Wrench::new(Vector3::new(0.0, 0.0, mass * G), Vector3::zeros()),
    })
}

fn plan_robotiq(d: &Device<'_>, s: &RobotiqSettings, pty: bool) -> Result<Plan, String> {
    let config = GripperEmulatorConfig {
        slave_id: s.slave_id,
        ..GripperEmulatorConfig::default()
    };
    match (&s.serial, &s.tcp) {
        (_, Some(tcp)) => Ok(Plan::RobotiqTcp {
            path: d.path(),
            addr: loopback_socket(tcp)?,
            config,
        }),
        (Some(serial), None) if pty => Ok(Plan::RobotiqPty {
            path: d.path(),
            serial: serial.clone(),
            baud: s.baud,
            config,
        }),
        (Some(serial), None) => Err(format!(
            "`serial: {}` cannot be emulated at a fixed path (the kernel names pseudo-terminals); \
             run with --pty to serve the emulator on a new pty, and put the path it prints in \
             the cell file as `serial:`",
            serial.display()
        )),
        (None, None) => Err("neither `serial` nor `tcp` is given".into()),
    }
}

/// A running emulator; dropping it stops it and frees its ports.
enum Running {
    Netft {
        emulator: NetFtEmulator,
        weight: Wrench,
        noise: XorShift,
    },
    // Held only to keep them serving.
    GripperTcp(#[allow(dead_code)] driver_robotiq::TcpEmulatorServer),
    GripperPty(#[allow(dead_code)] driver_robotiq::serial::PtyEmulatorServer),
}

pub fn run(path: &Path, pty: bool, for_seconds: Option<f64>) -> anyhow::Result<ExitCode> {
    let cell = crate::load(path)?;
    let plans = match plan(&cell, pty) {
        Ok(p) => p,
        Err(errors) => bail!(
            "{}: cannot emulate:\n  {}",
            path.display(),
            errors.join("\n  ")
        ),
    };
    if plans.is_empty() {
        out!(
            "{}: no real device to emulate (only sim and mock devices)",
            path.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    // Installed before anything binds, so a signal during start-up still stops cleanly.
    install_stop_handler();
    let mut running = Vec::new();
    for (i, p) in plans.into_iter().enumerate() {
        match start(p, i as u64) {
            Ok(r) => running.push(r),
            Err(e) => {
                eprintln!("error: {e}");
                // Dropping the started ones stops them.
                drop(running);
                return Ok(ExitCode::from(1));
            }
        }
    }
    let until = match for_seconds {
        Some(s) => format!("for {s} s, or until Ctrl-C or SIGTERM"),
        None => "until Ctrl-C or SIGTERM".to_string(),
    };
    let n = running.len();
    out!(
        "emulating {n} device{} {until}",
        if n == 1 { "" } else { "s" }
    );
    let deadline = for_seconds.map(|s| Instant::now() + Duration::from_secs_f64(s));
    while !STOP.load(Ordering::SeqCst) && deadline.is_none_or(|d| Instant::now() < d) {
        std::thread::sleep(TICK);
        for r in &mut running {
            if let Running::Netft {
                emulator,
                weight,
                noise,
            } = r
            {
                let f = Vector3::from_fn(|_, _| noise.uniform(FORCE_NOISE));
                let t = Vector3::from_fn(|_, _| noise.uniform(TORQUE_NOISE));
                emulator.set_wrench(&Wrench::new(weight.force + f, weight.torque + t));
            }
        }
    }
    let why = if STOP.load(Ordering::SeqCst) {
        "a signal"
    } else {
        "--for"
    };
    out!("stopping the emulators ({why})");
    drop(running);
    Ok(ExitCode::SUCCESS)
}

fn start(p: Plan, seed: u64) -> Result<Running, String> {
    match p {
        Plan::Netft {
            path,
            bind,
            config,
            weight,
        } => {
            let emulator = NetFtEmulator::bind(bind, config).map_err(|e| {
                format!(
                    "{path}: cannot serve a Net F/T emulator on {} (udp {}, tcp {} and {}): {e}",
                    bind.ip, bind.rdt_port, bind.calinfo_port, bind.http_port
                )
            })?;
            emulator.set_wrench(&weight);
            out!(
                "{path}: Net F/T emulator on udp://{} (calinfo tcp {}, http {})",
                emulator.rdt_addr(),
                emulator.calinfo_addr(),
                emulator.http_addr()
            );
            Ok(Running::Netft {
                emulator,
                weight,
                noise: XorShift::new(seed),
            })
        }
        Plan::RobotiqTcp { path, addr, config } => {
            let slave_id = config.slave_id;
            let server = GripperEmulator::serve_tcp(addr, config).map_err(|e| {
                format!("{path}: cannot serve a Robotiq 2F-85 emulator on tcp {addr}: {e}")
            })?;
            out!(
                "{path}: Robotiq 2F-85 emulator on tcp://{} (Modbus RTU over TCP, slave id {slave_id})",
                server.local_addr()
            );
            Ok(Running::GripperTcp(server))
        }
        Plan::RobotiqPty {
            path,
            serial,
            baud,
            config,
        } => {
            let slave_id = config.slave_id;
            let server = GripperEmulator::serve_pty(baud, config).map_err(|e| {
                format!("{path}: cannot open a pseudo-terminal for the Robotiq emulator: {e}")
            })?;
            out!(
                "{path}: Robotiq 2F-85 emulator on {} (Modbus RTU, slave id {slave_id}); put `serial: {}` in the cell file instead of `{}`",
                server.slave_path().display(),
                server.slave_path().display(),
                serial.display()
            );
            Ok(Running::GripperPty(server))
        }
    }
}

/// A small deterministic generator for the noise (no dependency, no seed from the OS).
#[derive(Debug)]
struct XorShift(u64);

impl XorShift {
    fn new(seed: u64) -> Self {
        Self(0x9E37_79B9_7F4A_7C15 ^ seed.wrapping_mul(0xBF58_476D_1CE4_E5B9) | 1)
    }

    /// Uniform in [-half, half].
    fn uniform(&mut self, half: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        (2.0 * unit - 1.0) * half
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(devices: &str) -> CellFile {
        CellFile::parse(&format!("name: t\ndevices:\n{devices}"), "t.yaml").expect("parses")
    }

    const REST: &str = "  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: mock\n";

    #[test]
    fn loopback_addresses_are_planned() {
        let c = cell(&format!(
            "  left:\n    arm: mock\n    ft: {{netft: {{address: 127.0.0.1, rdt_port: 40001, calinfo_port: 40002, http_port: 40003}}}}\n    gripper: {{robotiq: {{tcp: \"localhost:40004\", slave_id: 3}}}}\n{REST}"
        ));
        let plans = plan(&c, false).expect("plans");
        assert_eq!(plans.len(), 2);
        match &plans[0] {
            Plan::Netft {
                path,
                bind,
                config,
                weight,
            } => {
                assert_eq!(path, "devices.left.ft");
                assert_eq!(
                    (bind.rdt_port, bind.calinfo_port, bind.http_port),
                    (40001, 40002, 40003)
                );
                assert_eq!(config.identity.serial_number, "EMULATED-LEFT");
                assert!((weight.force.z - DEFAULT_TOOL_MASS * G).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
        match &plans[1] {
            Plan::RobotiqTcp { addr, config, .. } => {
                assert_eq!(*addr, "127.0.0.1:40004".parse::<SocketAddr>().unwrap());
                assert_eq!(config.slave_id, 3);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn other_addresses_and_fixed_serial_paths_are_refused_all_at_once() {
        let c = cell(
            "  left:\n    arm: mock\n    ft: {netft: {address: 192.0.2.1}}\n    gripper: {robotiq: {tcp: \"gripper.lab:54321\"}}\n  right:\n    arm: mock\n    ft: {netft: {address: 10.1.2.3, calibration: given, counts_per_force: 10, counts_per_torque: 20}}\n    gripper: {robotiq: {serial: /dev/ttyUSB0}}\n  tracker: mock\n",
        );
        let errors = plan(&c, false).unwrap_err();
        assert_eq!(errors.len(), 4, "{errors:?}");
        assert!(
            errors[0].starts_with("devices.left.ft: address 192.0.2.1 is not loopback"),
            "{errors:?}"
        );
        assert!(
            errors[1].contains("gripper.lab:54321") && errors[1].contains("not looked up"),
            "{errors:?}"
        );
        assert!(
            errors[2].starts_with("devices.right.ft: address 10.1.2.3"),
            "{errors:?}"
        );
        assert!(errors[3].contains("--pty"), "{errors:?}");
        // With --pty the serial gripper is planned; the addresses are still refused.
        assert_eq!(plan(&c, true).unwrap_err().len(), 3);
    }

    #[test]
    fn a_given_calibration_and_the_tool_mass_are_what_the_emulator_plays() {
        let c = cell(&format!(
            "  left:\n    arm: mock\n    ft: {{netft: {{address: 127.0.0.1, calibration: given, counts_per_force: 10, counts_per_torque: 20}}}}\n    gripper: mock\n    tool: {{tcp_in_sensor: {{xyz: [0, 0, 0.1]}}, mass: 2.0, com: [0, 0, 0.05]}}\n{REST}"
        ));
        match &plan(&c, false).expect("plans")[0] {
            Plan::Netft { config, weight, .. } => {
                assert_eq!(
                    (
                        config.calibration.counts_per_force,
                        config.calibration.counts_per_torque
                    ),
                    (10, 20)
                );
                assert!((weight.force.z - 2.0 * G).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn loopback_socket_parses_only_loopback() {
        assert!(loopback_socket("127.0.0.1:5").is_ok());
        assert!(loopback_socket("127.1.2.3:5").is_ok());
        assert!(loopback_socket("[::1]:5").is_ok());
        assert!(loopback_socket("LOCALHOST:5").is_ok());
        assert!(loopback_socket("localhost:0").is_err());
        assert!(loopback_socket("localhost:x").is_err());
        assert!(loopback_socket("0.0.0.0:5").is_err());
        assert!(loopback_socket("192.168.1.1:5").is_err());
        assert!(loopback_socket("[fe80::1]:5").is_err());
        assert!(loopback_socket("example.com:5").is_err());
    }

    #[test]
    fn the_noise_stays_within_its_bounds() {
        let mut n = XorShift::new(7);
        let v: Vec<f64> = (0..10_000).map(|_| n.uniform(0.05)).collect();
        assert!(v.iter().all(|x| x.abs() <= 0.05));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean.abs() < 0.005, "{mean}");
        assert!(v.iter().any(|x| *x > 0.04) && v.iter().any(|x| *x < -0.04));
    }
}
