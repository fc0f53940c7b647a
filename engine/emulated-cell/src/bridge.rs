//! The bridge: the protocol emulators on one side, the simulated cell on the other, and one
//! thread that advances the simulation on the wall clock and copies between them every period.

use crate::plan::{GripperLink, NatNetPlan, ServePlan, SidePlan};
use driver_api::{
    Arm, ForceTorqueSensor, Gripper, JointVector, ObjectDetection, Pose, PoseTracker,
};
use driver_bcap::emulator::{AXES, EmulatorConfig as Rc8EmulatorConfig, Rc8Emulator};
use driver_natnet::NatNetConfig;
use driver_natnet::emulator::{
    EmulatedBody, EmulatorConfig as NatNetEmulatorConfig, EmulatorTransport, NatNetEmulator,
};
use driver_netft::Calibration as NetFtCalibration;
use driver_netft::emulator::{EmulatorBind, EmulatorConfig, EmulatorIdentity, NetFtEmulator};
use driver_robotiq::TcpEmulatorServer;
use driver_robotiq::emulator::{EmulatorConfig as GripperEmulatorConfig, GripperEmulator};
use driver_robotiq::serial::PtyEmulatorServer;
use driver_sim::{ObjectId, Side, SimArm, SimCell, SimForceTorque, SimGripper, SimTracker};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Behind by more than this, the simulation does not run the missed periods back to back: it
/// restarts from now (a stall: the process was descheduled, or the machine suspended), as the
/// wall-clock runtime does.
pub const MAX_CATCH_UP: Duration = Duration::from_millis(100);

/// What one served device is, for the start-up lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Endpoint {
    /// The device's path in a cell file: `devices.left.arm`, ..., `devices.tracker`.
    pub path: String,
    pub kind: EndpointKind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum EndpointKind {
    Bcap {
        addr: SocketAddr,
    },
    NetFt {
        rdt: SocketAddr,
        calinfo: SocketAddr,
        http: SocketAddr,
    },
    RobotiqTcp {
        addr: SocketAddr,
        slave_id: u8,
    },
    RobotiqPty {
        path: PathBuf,
        /// The `serial:` of the file, if it named one.
        instead_of: PathBuf,
        slave_id: u8,
    },
    NatNet {
        command: SocketAddr,
        /// The data socket (FRAMEOFDATA comes from it).
        data: SocketAddr,
    },
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = &self.path;
        match &self.kind {
            EndpointKind::Bcap { addr } => write!(
                f,
                "{p}: RC8 (b-CAP) on tcp://{addr}, driven by the simulated arm (slave mode: slvMove joint targets)"
            ),
            EndpointKind::NetFt { rdt, calinfo, http } => write!(
                f,
                "{p}: Net F/T on udp://{rdt} (calinfo tcp {calinfo}, http {http}), streaming the simulated sensor"
            ),
            EndpointKind::RobotiqTcp { addr, slave_id } => write!(
                f,
                "{p}: Robotiq 2F-85 on tcp://{addr} (Modbus RTU over TCP, slave id {slave_id}), driving the simulated gripper"
            ),
            EndpointKind::RobotiqPty {
                path,
                instead_of,
                slave_id,
            } => {
                write!(
                    f,
                    "{p}: Robotiq 2F-85 on {} (Modbus RTU, slave id {slave_id}), driving the simulated gripper; put `serial: {}` in the cell file",
                    path.display(),
                    path.display()
                )?;
                if !instead_of.as_os_str().is_empty() {
                    write!(f, " instead of `{}`", instead_of.display())?;
                }
                Ok(())
            }
            EndpointKind::NatNet { command, .. } => write!(
                f,
                "{p}: Motive (NatNet 4.1, unicast) on udp://{command}, streaming the simulated tracker's pin and stick (Motive y-up frame)"
            ),
        }
    }
}

/// Why the emulated cell did not start.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot serve on {what}: {source}")]
pub struct StartError {
    pub path: String,
    pub what: String,
    #[source]
    pub source: std::io::Error,
}

/// How the real-time loop is keeping up.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BridgeStats {
    /// Loop iterations (about one per control period).
    pub iterations: u64,
    /// Simulated time run so far.
    pub simulated: Duration,
    /// Wall time since start.
    pub wall: Duration,
    /// Times the simulation fell more than [`MAX_CATCH_UP`] behind and restarted from now.
    pub stalls: u64,
    /// Simulated time skipped by those restarts.
    pub skipped: Duration,
    /// The largest lag of the simulation behind the wall clock after a step.
    pub max_lag: Duration,
    /// Joint targets (slvMove) passed to each simulated arm, and refused by it (joint limits,
    /// workspace, a protective stop), per side.
    pub arm_targets: [u64; 2],
    pub arm_refused: [u64; 2],
    pub last_arm_refusal: Option<String>,
    /// Gripper commands (writes of the action request) passed to each simulated gripper, and
    /// refused by it.
    pub gripper_commands: [u64; 2],
    pub gripper_refused: [u64; 2],
}

/// A device fault to inject into the running emulated cell (the fault drills). Each acts on
/// the protocol emulator, so the real driver meets it on the wire.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// The Net F/T box stops answering and streaming (a cut cable, a powered-off box).
    FtStreamCut {
        side: Side,
    },
    /// The tracker clears the tracking-valid bit of `body` (occluded markers): the body is
    /// lost until [`Fault::TrackerFound`].
    TrackerLost {
        body: String,
    },
    TrackerFound {
        body: String,
    },
    /// The next slvMove gets the error `code` and slave mode ends (a controller error in the
    /// middle of a move).
    ArmErrorReply {
        side: Side,
        code: u32,
    },
    /// The RC8's watchdog expires now, as when the client stops sending: the controller drops
    /// the link, leaves slave mode and gives the arm back.
    ArmWatchdogExpiry {
        side: Side,
    },
    /// The next b-CAP request is answered by a TCP reset.
    ArmTcpReset {
        side: Side,
    },
    /// The gripper's next `replies` Modbus replies have a wrong CRC.
    GripperCrcBurst {
        side: Side,
        replies: u32,
    },
}

/// The running emulated cell; dropping it (or [`EmulatedCell::stop`]) stops the bridge thread
/// and every emulator, and frees the ports.
pub struct EmulatedCell {
    sim: SimCell,
    endpoints: Vec<Endpoint>,
    stop: Arc<AtomicBool>,
    stats: Arc<Mutex<BridgeStats>>,
    links: Arc<Mutex<Links>>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for EmulatedCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EmulatedCell")
            .field("endpoints", &self.endpoints)
            .finish_non_exhaustive()
    }
}

enum GripperServer {
    Tcp(TcpEmulatorServer),
    Pty(PtyEmulatorServer),
}

impl GripperServer {
    fn emulator(&self) -> &GripperEmulator {
        match self {
            GripperServer::Tcp(s) => s.emulator(),
            GripperServer::Pty(s) => s.emulator(),
        }
    }
}

struct ArmLink {
    emulator: Rc8Emulator,
    sim: SimArm,
    last_target: [f64; AXES],
}

struct FtLink {
    emulator: NetFtEmulator,
    sim: SimForceTorque,
}

struct GripperLinkRt {
    server: GripperServer,
    sim: SimGripper,
    written: u64,
    /// A command written before activation completed: applied when it does (the gripper runs
    /// it then).
    pending: bool,
}

struct TrackerLink {
    emulator: NatNetEmulator,
    sim: SimTracker,
    /// Cell (z-up) to Motive (y-up): `pose_motive = cell_to_motive * pose_cell`.
    cell_to_motive: Pose,
    stamps: Vec<Option<Duration>>,
}

struct SideLinks {
    arm: Option<ArmLink>,
    ft: Option<FtLink>,
    gripper: Option<GripperLinkRt>,
}

struct Links {
    sides: [SideLinks; 2],
    tracker: Option<TrackerLink>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn role(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Right => "right",
    }
}

fn degrees(q: &JointVector) -> [f64; AXES] {
    let mut d = [0.0; AXES];
    for (i, v) in q.iter().enumerate() {
        d[i] = v.to_degrees();
    }
    d
}

impl EmulatedCell {
    /// Serves every device of `plan`, driven by `sim`, and starts advancing `sim` on the wall
    /// clock from its current time. Binds everything first: on an error, nothing is left
    /// serving.
    pub fn start(sim: SimCell, plan: &ServePlan) -> Result<Self, StartError> {
        let mut endpoints = Vec::new();
        let left = start_side(&sim, Side::Left, &plan.left, &mut endpoints)?;
        let right = start_side(&sim, Side::Right, &plan.right, &mut endpoints)?;
        let tracker = match &plan.tracker {
            Some(t) => Some(start_tracker(&sim, t, &mut endpoints)?),
            None => None,
        };
        let mut links = Links {
            sides: [left, right],
            tracker,
        };
        // The emulators show the simulation's state before any client can ask.
        links.publish(&sim);
        let links = Arc::new(Mutex::new(links));
        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(Mutex::new(BridgeStats::default()));
        let thread = {
            let (sim, stop, stats, links) =
                (sim.clone(), stop.clone(), stats.clone(), links.clone());
            std::thread::Builder::new()
                .name("emulated-cell".into())
                .spawn(move || run(&sim, &links, &stop, &stats))
                .map_err(|e| StartError {
                    path: "emulated cell".into(),
                    what: "its thread".into(),
                    source: e,
                })?
        };
        Ok(Self {
            sim,
            endpoints,
            stop,
            stats,
            links,
            thread: Some(thread),
        })
    }

    /// A cell file for the real drivers at the served addresses, with each arm's tool stack and
    /// workspace box taken from the simulator (what `trees/cells/paper_emulated.yaml` states for
    /// the fixed ports). Tests serve on ephemeral ports and load this.
    pub fn cell_file(&self) -> String {
        use std::fmt::Write as _;
        let cfg = self.sim.config();
        let tcp = self.sim.tcp_in_sensor().translation.vector;
        let com = cfg.ft.end_effector_com;
        let mut out = String::from(
            "# Written by emulated_cell::EmulatedCell::cell_file: the real drivers at the emulated cell's addresses.\nname: paper bimanual cell (emulated on loopback)\ndevices:\n",
        );
        let find = |path: &str| {
            self.endpoints
                .iter()
                .find(|e| e.path == path)
                .map(|e| &e.kind)
        };
        for side in Side::BOTH {
            let r = role(side);
            let _ = writeln!(out, "  {r}:");
            match find(&format!("devices.{r}.arm")) {
                Some(EndpointKind::Bcap { addr }) => {
                    let _ = writeln!(
                        out,
                        "    arm: {{bcap: {{address: {}, port: {}}}}}",
                        addr.ip(),
                        addr.port()
                    );
                }
                _ => out.push_str("    arm: mock\n"),
            }
            match find(&format!("devices.{r}.ft")) {
                Some(EndpointKind::NetFt { rdt, calinfo, http }) => {
                    let _ = writeln!(
                        out,
                        "    ft: {{netft: {{address: {}, rdt_port: {}, calinfo_port: {}, http_port: {}}}}}",
                        rdt.ip(),
                        rdt.port(),
                        calinfo.port(),
                        http.port()
                    );
                }
                _ => out.push_str("    ft: mock\n"),
            }
            match find(&format!("devices.{r}.gripper")) {
                Some(EndpointKind::RobotiqTcp { addr, slave_id }) => {
                    let _ = writeln!(
                        out,
                        "    gripper: {{robotiq: {{tcp: \"{addr}\", slave_id: {slave_id}}}}}"
                    );
                }
                Some(EndpointKind::RobotiqPty { path, slave_id, .. }) => {
                    let _ = writeln!(
                        out,
                        "    gripper: {{robotiq: {{serial: \"{}\", slave_id: {slave_id}}}}}",
                        path.display()
                    );
                }
                _ => out.push_str("    gripper: mock\n"),
            }
            let _ = writeln!(
                out,
                "    tool: {{tcp_in_sensor: {{xyz: [{}, {}, {}]}}, mass: {}, com: [{}, {}, {}]}}",
                tcp.x, tcp.y, tcp.z, cfg.ft.end_effector_mass, com[0], com[1], com[2]
            );
            let base = self.sim.base_pose(side);
            let b = base.translation.vector;
            let r = base.rotation.euler_angles();
            let _ = writeln!(
                out,
                "    base: {{xyz: [{}, {}, {}], rpy: [{}, {}, {}]}}",
                b.x, b.y, b.z, r.0, r.1, r.2
            );
            let (lo, hi) = self.sim.workspace_in_base(side);
            let _ = writeln!(
                out,
                "    workspace: {{min: [{}, {}, {}], max: [{}, {}, {}]}}",
                lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
            );
        }
        match find("devices.tracker") {
            Some(EndpointKind::NatNet { command, data }) => {
                let _ = writeln!(
                    out,
                    "  tracker: {{natnet: {{server: {}, command_port: {}, data_port: {}}}}}",
                    command.ip(),
                    command.port(),
                    data.port()
                );
            }
            _ => out.push_str("  tracker: mock\n"),
        }
        let _ = writeln!(out, "limits:\n  max_force: 30.0\n  max_torque: 2.0");
        out
    }

    /// Injects a device fault; an error if the faulted device is not served.
    pub fn inject(&self, fault: &Fault) -> Result<(), String> {
        let links = lock(&self.links);
        let side = |s: Side| &links.sides[usize::from(s == Side::Right)];
        let missing = |what: &str, s: Side| format!("devices.{}.{what} is not served", role(s));
        match fault {
            Fault::FtStreamCut { side: s } => side(*s)
                .ft
                .as_ref()
                .ok_or_else(|| missing("ft", *s))?
                .emulator
                .set_silent(true),
            Fault::TrackerLost { body } | Fault::TrackerFound { body } => links
                .tracker
                .as_ref()
                .ok_or_else(|| "devices.tracker is not served".to_string())?
                .emulator
                .set_valid(body, matches!(fault, Fault::TrackerFound { .. })),
            Fault::ArmErrorReply { side: s, code } => side(*s)
                .arm
                .as_ref()
                .ok_or_else(|| missing("arm", *s))?
                .emulator
                .fail_next_slv_move(*code),
            Fault::ArmWatchdogExpiry { side: s } => side(*s)
                .arm
                .as_ref()
                .ok_or_else(|| missing("arm", *s))?
                .emulator
                .expire_wdt(),
            Fault::ArmTcpReset { side: s } => side(*s)
                .arm
                .as_ref()
                .ok_or_else(|| missing("arm", *s))?
                .emulator
                .reset_next(),
            Fault::GripperCrcBurst { side: s, replies } => side(*s)
                .gripper
                .as_ref()
                .ok_or_else(|| missing("gripper", *s))?
                .server
                .emulator()
                .corrupt_next_replies(*replies),
        }
        Ok(())
    }

    /// What is served, in the cell file's order (per arm: arm, sensor, gripper; then the
    /// tracker).
    pub fn endpoints(&self) -> &[Endpoint] {
        &self.endpoints
    }

    /// The simulated cell behind the emulators (to inspect its ground truth; stepping it is the
    /// bridge's job).
    pub fn sim(&self) -> &SimCell {
        &self.sim
    }

    pub fn stats(&self) -> BridgeStats {
        lock(&self.stats).clone()
    }

    /// Stops the bridge and the emulators; the final statistics.
    pub fn stop(mut self) -> BridgeStats {
        self.shutdown();
        self.stats()
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for EmulatedCell {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn start_side(
    sim: &SimCell,
    side: Side,
    plan: &SidePlan,
    endpoints: &mut Vec<Endpoint>,
) -> Result<SideLinks, StartError> {
    let r = role(side);
    let arm = match &plan.arm {
        None => None,
        Some(a) => {
            let path = format!("devices.{r}.arm");
            let sim_arm = sim.arm(side);
            let q = sim_arm
                .joint_state()
                .map(|s| s.positions)
                .unwrap_or_else(|_| JointVector::zeros());
            let home = degrees(&q);
            let emulator = Rc8Emulator::start(Rc8EmulatorConfig {
                port: a.port,
                initial_joints: home,
                ..Rc8EmulatorConfig::default()
            })
            .map_err(|e| StartError {
                path: path.clone(),
                what: format!("tcp 127.0.0.1:{}", a.port),
                source: e,
            })?;
            // slvMove records its target and leaves the joints to the bridge.
            emulator.set_follow(false);
            endpoints.push(Endpoint {
                path,
                kind: EndpointKind::Bcap {
                    addr: emulator.addr(),
                },
            });
            Some(ArmLink {
                emulator,
                sim: sim_arm,
                last_target: home,
            })
        }
    };
    let ft = match &plan.ft {
        None => None,
        Some(f) => {
            let path = format!("devices.{r}.ft");
            let bind = EmulatorBind {
                ip: f.ip,
                rdt_port: f.rdt_port,
                calinfo_port: f.calinfo_port,
                http_port: f.http_port,
            };
            let defaults = EmulatorConfig::default();
            let config = EmulatorConfig {
                calibration: match f.given_counts {
                    Some((cf, ct)) => NetFtCalibration::si(cf, ct),
                    None => defaults.calibration,
                },
                identity: EmulatorIdentity {
                    serial_number: format!("EMULATED-{}", r.to_ascii_uppercase()),
                    configuration_name: format!("emulated {path} (simulated sensor)"),
                    ..EmulatorIdentity::default()
                },
                ..defaults
            };
            let emulator = NetFtEmulator::bind(bind, config).map_err(|e| StartError {
                path: path.clone(),
                what: format!(
                    "{} (udp {}, tcp {} and {})",
                    f.ip, f.rdt_port, f.calinfo_port, f.http_port
                ),
                source: e,
            })?;
            endpoints.push(Endpoint {
                path,
                kind: EndpointKind::NetFt {
                    rdt: emulator.rdt_addr(),
                    calinfo: emulator.calinfo_addr(),
                    http: emulator.http_addr(),
                },
            });
            Some(FtLink {
                emulator,
                sim: sim.ft(side),
            })
        }
    };
    let gripper = match &plan.gripper {
        None => None,
        Some(g) => {
            let path = format!("devices.{r}.gripper");
            let config = GripperEmulatorConfig {
                slave_id: g.slave_id,
                ..GripperEmulatorConfig::default()
            };
            let server = match &g.link {
                GripperLink::Tcp(addr) => {
                    let s = GripperEmulator::serve_tcp(*addr, config).map_err(|e| StartError {
                        path: path.clone(),
                        what: format!("tcp {addr}"),
                        source: e,
                    })?;
                    endpoints.push(Endpoint {
                        path,
                        kind: EndpointKind::RobotiqTcp {
                            addr: s.local_addr(),
                            slave_id: g.slave_id,
                        },
                    });
                    GripperServer::Tcp(s)
                }
                GripperLink::Pty { serial, baud } => {
                    let s = GripperEmulator::serve_pty(*baud, config).map_err(|e| StartError {
                        path: path.clone(),
                        what: "a new pseudo-terminal".into(),
                        source: e,
                    })?;
                    endpoints.push(Endpoint {
                        path,
                        kind: EndpointKind::RobotiqPty {
                            path: s.slave_path().to_path_buf(),
                            instead_of: serial.clone(),
                            slave_id: g.slave_id,
                        },
                    });
                    GripperServer::Pty(s)
                }
            };
            server.emulator().set_external_fingers(true);
            Some(GripperLinkRt {
                written: server.emulator().outputs_written(),
                server,
                sim: sim.gripper(side),
                pending: false,
            })
        }
    };
    Ok(SideLinks { arm, ft, gripper })
}

fn start_tracker(
    sim: &SimCell,
    plan: &NatNetPlan,
    endpoints: &mut Vec<Endpoint>,
) -> Result<TrackerLink, StartError> {
    let path = "devices.tracker".to_string();
    let emulator = NatNetEmulator::with_config(NatNetEmulatorConfig {
        command_port: plan.command_port,
        transport: EmulatorTransport::Unicast,
        ..NatNetEmulatorConfig::default()
    })
    .map_err(|e| StartError {
        path: path.clone(),
        what: format!("udp 127.0.0.1:{}", plan.command_port),
        source: e,
    })?;
    let cell_to_motive = NatNetConfig::motive_y_up_to_cell_z_up().inverse();
    let tracker = sim.tracker();
    for (i, id) in ObjectId::ALL.iter().enumerate() {
        let pose = tracker
            .pose(id.name())
            .map(|t| cell_to_motive * t.pose)
            .unwrap_or_else(|_| Pose::identity());
        emulator.set_body(EmulatedBody {
            name: id.name().to_string(),
            id: i as i32 + 1,
            pose,
            valid: true,
            in_modeldef: true,
        });
    }
    endpoints.push(Endpoint {
        path,
        kind: EndpointKind::NatNet {
            command: emulator.command_addr(),
            data: SocketAddr::new(emulator.command_addr().ip(), emulator.data_port()),
        },
    });
    Ok(TrackerLink {
        emulator,
        sim: tracker,
        cell_to_motive,
        stamps: vec![None; ObjectId::ALL.len()],
    })
}

impl Links {
    /// What the clients sent, into the simulation.
    fn take_commands(&mut self, stats: &mut BridgeStats) {
        for (s, side) in self.sides.iter_mut().enumerate() {
            if let Some(a) = &mut side.arm {
                let target = a.emulator.commanded();
                if target != a.last_target {
                    a.last_target = target;
                    let q = JointVector::from_fn(|i, _| target[i].to_radians());
                    stats.arm_targets[s] += 1;
                    if let Err(e) = a.sim.servo_joints(&q) {
                        stats.arm_refused[s] += 1;
                        stats.last_arm_refusal = Some(format!("{}: {e}", role(Side::BOTH[s])));
                    }
                }
            }
            if let Some(g) = &mut side.gripper {
                let emu = g.server.emulator();
                let written = emu.outputs_written();
                if written != g.written {
                    g.written = written;
                    g.pending = true;
                }
                if g.pending {
                    let req = emu.action_request();
                    if !req.activate {
                        // Reset: the fingers stay where they are.
                        g.pending = false;
                        let _ = g.sim.stop();
                    } else if emu.status().is_activated() {
                        g.pending = false;
                        if req.go_to {
                            let cal = emu.calibration();
                            let l = g.sim.limits();
                            let width = cal
                                .count_to_width(req.position)
                                .clamp(l.min_width, l.max_width);
                            let speed =
                                cal.byte_to_speed(req.speed).clamp(l.min_speed, l.max_speed);
                            let force =
                                cal.byte_to_force(req.force).clamp(l.min_force, l.max_force);
                            stats.gripper_commands[s] += 1;
                            if g.sim.move_to(width, speed, force).is_err() {
                                stats.gripper_refused[s] += 1;
                            }
                        } else {
                            let _ = g.sim.stop();
                        }
                    }
                }
            }
        }
    }

    /// The simulation's state, into the emulators.
    fn publish(&mut self, _sim: &SimCell) {
        for side in &mut self.sides {
            if let Some(a) = &side.arm
                && let Ok(j) = a.sim.joint_state()
            {
                a.emulator.set_joints(degrees(&j.positions));
            }
            if let Some(f) = &side.ft
                && let Ok(r) = f.sim.read()
            {
                f.emulator.set_wrench(&r.wrench);
            }
            if let Some(g) = &side.gripper
                && let Ok(st) = g.sim.state()
            {
                let moving = st.object == ObjectDetection::Moving && !st.at_target;
                g.server.emulator().set_fingers(st.width, moving, st.object);
            }
        }
        if let Some(t) = &mut self.tracker {
            for (i, id) in ObjectId::ALL.iter().enumerate() {
                if let Ok(p) = t.sim.pose(id.name())
                    && t.stamps[i] != Some(p.stamp)
                {
                    t.stamps[i] = Some(p.stamp);
                    t.emulator.set_pose(id.name(), t.cell_to_motive * p.pose);
                }
            }
        }
    }
}

/// The real-time loop: each period, the clients' commands into the simulation, the simulation
/// advanced to the wall clock (whole periods), its state out to the emulators, then sleep to the
/// next period boundary.
fn run(sim: &SimCell, links: &Mutex<Links>, stop: &AtomicBool, stats: &Mutex<BridgeStats>) {
    let period = Duration::from_secs_f64(sim.config().control_period);
    let period_ns = period.as_nanos().max(1);
    let start = Instant::now();
    let mut epoch = start;
    let mut sim_epoch = sim.now();
    let mut local = BridgeStats::default();
    while !stop.load(Ordering::SeqCst) {
        let mut links = lock(links);
        links.take_commands(&mut local);
        let wall = epoch.elapsed();
        let due_periods = wall.as_nanos() / period_ns;
        let due = sim_epoch + Duration::from_nanos((due_periods * period_ns) as u64);
        let behind = due.saturating_sub(sim.now());
        if behind > MAX_CATCH_UP {
            local.stalls += 1;
            local.skipped += behind;
            epoch = Instant::now();
            sim_epoch = sim.now();
        } else {
            sim.advance_to(due);
        }
        links.publish(sim);
        drop(links);
        local.iterations += 1;
        let lag = (sim_epoch + epoch.elapsed()).saturating_sub(sim.now());
        local.max_lag = local.max_lag.max(lag);
        local.wall = start.elapsed();
        local.simulated = sim.now();
        {
            let mut s = lock(stats);
            let keep = std::mem::take(&mut local.last_arm_refusal);
            if keep.is_some() {
                s.last_arm_refusal = keep;
            }
            let last = s.last_arm_refusal.take();
            *s = BridgeStats {
                last_arm_refusal: last,
                ..local.clone()
            };
        }
        // Sleep to the next period boundary of the wall clock.
        let elapsed = epoch.elapsed().as_nanos();
        let next = (elapsed / period_ns + 1) * period_ns;
        std::thread::sleep(Duration::from_nanos((next - elapsed) as u64));
    }
}
