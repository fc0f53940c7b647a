//! The real device drivers inside a host cell, against their protocol emulators on 127.0.0.1:
//!
//! - the Robotiq 2F-85 driver over RTU-over-TCP (`gripper: {robotiq: {tcp: ...}}` in a cell
//!   file, built with `CellFile::build`), running `trees/examples/grasp_release.yaml` with the
//!   standard primitives; the emulator's side is checked too (the action requests it received,
//!   the final finger width);
//! - the ATI Net F/T driver over RDT (the cell file's `ft: {netft: {...}}` settings), a tare and
//!   a read through `bt_host::Cell`, checked against the counts the emulator sends and where the
//!   host puts the bias (the force controller's compensation with an arm on the role, the box's
//!   software bias without one), and a tare made by a tree (`ContactHold`'s `tare`).
//!
//! Every device is on loopback; every wait is bounded; the emulators stop when dropped.

use bt_core::{Recorder, Registry, Status, Value};
use bt_host::{Cell, RunConfig, SharedCell, Workspace, lock_cell};
use cell_assembly::{CellFile, FtBackend, WallWorld};
use driver_api::{SharedClock, WallClock, World, Wrench, WrenchReading};
use driver_mock::{MockCell, Side};
use driver_netft::emulator::{EmulatorConfig as NetFtEmulatorConfig, NetFtEmulator};
use driver_netft::protocol::Command;
use driver_netft::{Calibration, NetFtSensor};
use driver_robotiq::emulator::{EmulatorConfig as GripperEmulatorConfig, GripperEmulator};
use driver_robotiq::{ActionRequest, Calibration as GripperCalibration, TcpEmulatorServer};
use nalgebra::Vector3;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use workspace_tests::event_line;

const LOOPBACK: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);

/// The tests here run on the wall clock with real threads and deadlines: one at a time, so
/// they do not starve each other on a 2-core machine.
fn wall_clock_test() -> std::sync::MutexGuard<'static, ()> {
    static ONE: Mutex<()> = Mutex::new(());
    ONE.lock().unwrap_or_else(|p| p.into_inner())
}

fn registry(cell: &SharedCell) -> Registry {
    workspace_tests::standard_registry(cell)
}

/// A wall-clock run, bounded: 10 s of world time at most. These tests are about devices, not
/// deadlines: on a shared 2-core VM without real-time priority a stall of tens of ms happens,
/// so the deadline latch is set out of reach (`engine/cell/tests/runtime.rs` tests it).
fn bounded() -> RunConfig {
    RunConfig {
        max_time: Some(Duration::from_secs(10)),
        max_consecutive_misses: 10_000,
        ..RunConfig::default()
    }
}

struct Ran {
    status: Status,
    log: Vec<String>,
    tree: bt_core::Tree,
}

impl Ran {
    fn errors(&self) -> Vec<&String> {
        self.log
            .iter()
            .filter(|l| l.starts_with("log ") && l.contains(" error: "))
            .collect()
    }

    fn float(&self, key: &str) -> Option<f64> {
        let bb = self.tree.blackboard();
        match bb.get(bb.root_slot(key)?)? {
            Value::Float(v) => Some(*v),
            _ => None,
        }
    }
}

fn run_tree(tree: &Path, shared: &SharedCell, world: &mut dyn World) -> Ran {
    let registry = registry(shared);
    let mut loaded =
        bt_yaml::load_file(tree, &registry).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut rec = Recorder::default();
    // Real devices: the wall-clock runtime (the force loop on its own thread).
    let out = bt_host::run_realtime(
        &mut loaded.tree,
        shared,
        world,
        &bounded(),
        &mut rec,
        &mut bt_host::NoHooks,
    );
    let force = out.force_loop.as_ref().expect("the force loop ran");
    assert!(force.cycles > 0, "{}", force.summary());
    Ran {
        status: out.status,
        log: rec.events.iter().map(event_line).collect(),
        tree: loaded.tree,
    }
}

fn trees_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../trees")
}

// ---------------------------------------------------------------------------------------------
// Robotiq 2F-85 over RTU-over-TCP
// ---------------------------------------------------------------------------------------------

/// A Robotiq emulator on an ephemeral loopback port.
fn gripper_emulator() -> TcpEmulatorServer {
    GripperEmulator::serve_tcp(
        SocketAddr::new(LOOPBACK, 0),
        GripperEmulatorConfig::default(),
    )
    .expect("the Robotiq emulator binds 127.0.0.1")
}

/// Mock arms, sensors and tracker; the left gripper is the Robotiq driver on `addr`.
fn gripper_cell_file(addr: SocketAddr) -> CellFile {
    assert!(addr.ip().is_loopback());
    let text = format!(
        "name: robotiq bench (loopback)
devices:
  left:
    arm: mock
    ft: mock
    gripper:
      robotiq:
        tcp: \"{addr}\"
        activate: true
        stale_after_ms: 500
  right: {{arm: mock, ft: mock, gripper: mock}}
  tracker: mock
"
    );
    CellFile::parse(&text, "robotiq_loopback.yaml").unwrap_or_else(|e| panic!("{e}"))
}

/// The action requests after activation (rACT 0 then 1), as the gripper received them.
fn moves(emu: &GripperEmulator) -> Vec<ActionRequest> {
    let writes = emu.writes();
    assert_eq!(
        writes.get(..2),
        Some(&[ActionRequest::clear(), ActionRequest::activate()][..]),
        "activation on the wire: {writes:?}"
    );
    writes[2..].to_vec()
}

#[test]
fn grasp_and_release_through_the_robotiq_driver_over_tcp() {
    let _one_at_a_time = wall_clock_test();
    let emu = gripper_emulator();
    emu.set_object_width(Some(0.030)); // a 30 mm part between the fingers
    let file = gripper_cell_file(emu.local_addr());
    assert!(file.has_hardware() && !file.is_simulated());
    let mut built = file.build(1).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        built.wall_clock,
        "a real device puts the run on the wall clock"
    );
    assert!(
        built.label.contains("hardware, wall clock"),
        "{}",
        built.label
    );
    assert_eq!(emu.connections(), 1);
    assert!(emu.status().is_activated(), "activate: true activates");

    let started = Instant::now();
    let ran = run_tree(
        &trees_dir().join("examples/grasp_release.yaml"),
        &built.shared,
        &mut *built.world,
    );
    let took = started.elapsed();
    assert_eq!(ran.status, Status::Success, "{:#?}", ran.errors());
    // Closing 55 mm at 0.1 m/s, opening 55 mm at 0.15 m/s, a 10 mm retract at 0.05 m/s: ~1.1 s
    // of real motion; the run is paced by the wall clock, not faster.
    assert!(
        took > Duration::from_millis(900) && took < Duration::from_secs(8),
        "{took:?}"
    );

    // What the gripper was told: close (rPR 230 = 0 mm) at 0.1 m/s with 60 N, then open
    // (rPR 3 = 85 mm) at 0.15 m/s with the least force. Nothing else was written.
    let cal = GripperCalibration::default();
    let close = ActionRequest::go_to(
        cal.width_to_count(0.0),
        cal.speed_to_byte(0.1),
        cal.force_to_byte(60.0),
    );
    let open = ActionRequest::go_to(
        cal.width_to_count(0.085),
        cal.speed_to_byte(0.15),
        cal.force_to_byte(20.0),
    );
    assert_eq!(moves(&emu), vec![close, open]);
    assert_eq!((close.position, open.position), (230, 3));
    assert!((cal.byte_to_force(close.force) - 60.0).abs() < 0.5);
    // The width the tree measured is where the emulated part stopped the fingers.
    let grasped = ran
        .float("grasped_width")
        .expect("Grasp wrote measured_width");
    assert!((grasped - 0.030).abs() < 0.0005, "grasped at {grasped} m");
    // And the fingers are open now, on the emulator's side.
    assert!((emu.width() - 0.085).abs() < 0.0005, "{} m", emu.width());
    assert!(!emu.action_request().go_to || emu.action_request() == open);
    // The host's view agrees with the device's.
    let state = lock_cell(&built.shared)
        .gripper_state("left")
        .expect("gripper state");
    assert!((state.width - emu.width()).abs() < 0.0005, "{state:?}");
    assert!(
        ran.log
            .iter()
            .any(|l| l.contains("object grasped at 30.") || l.contains("object grasped at 29.")),
        "{:#?}",
        ran.log
    );
    drop(built);
    drop(emu);
}

#[test]
fn a_grasp_on_nothing_fails_and_the_fingers_end_closed() {
    let _one_at_a_time = wall_clock_test();
    let emu = gripper_emulator();
    emu.set_object_width(None); // nothing between the fingers
    let mut built = gripper_cell_file(emu.local_addr())
        .build(1)
        .unwrap_or_else(|e| panic!("{e}"));
    let ran = run_tree(
        &trees_dir().join("examples/grasp_release.yaml"),
        &built.shared,
        &mut *built.world,
    );
    assert_eq!(ran.status, Status::Failure);
    assert!(
        ran.errors()
            .iter()
            .any(|l| l.contains("grasp_part") && l.contains("object not detected")),
        "{:#?}",
        ran.log
    );
    // One close, then the stop a failing primitive sends (rGTO 0, the bytes kept); no open:
    // the Release never started.
    let cal = GripperCalibration::default();
    let close = ActionRequest::go_to(230, cal.speed_to_byte(0.1), cal.force_to_byte(60.0));
    assert_eq!(moves(&emu), vec![close, close.stopped()]);
    assert!(emu.width() < 0.0005, "fully closed: {} m", emu.width());
}

// ---------------------------------------------------------------------------------------------
// ATI Net F/T over RDT
// ---------------------------------------------------------------------------------------------

/// Counts per N and per N·m the emulated box reports (READCALINFO): not the emulator's default,
/// so a driver that assumed a factor would read wrong values.
const CPF: u32 = 250_000;
const CPT: u32 = 4_000_000;

fn netft_emulator() -> NetFtEmulator {
    NetFtEmulator::with_config(NetFtEmulatorConfig {
        calibration: Calibration::si(CPF, CPT),
        ..NetFtEmulatorConfig::default()
    })
    .expect("the Net F/T emulator binds 127.0.0.1")
}

/// A cell file whose left wrist sensor is the Net F/T at the emulator's ports; `calibration` is
/// the setting's YAML.
fn netft_cell_file(emu: &NetFtEmulator, calibration: &str) -> CellFile {
    assert!(emu.rdt_addr().ip().is_loopback());
    let text = format!(
        "name: netft bench (loopback)
devices:
  left:
    arm: mock
    gripper: mock
    ft:
      netft:
        address: 127.0.0.1
        rdt_port: {}
        calinfo_port: {}
        http_port: {}
        calibration: {calibration}
        stale_after_ms: 500
    tool:
      tcp_in_sensor: {{xyz: [0.0, 0.0, 0.159]}}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
  right: {{arm: mock, ft: mock, gripper: mock}}
  tracker: mock
",
        emu.rdt_addr().port(),
        emu.calinfo_addr().port(),
        emu.http_addr().port(),
    );
    CellFile::parse(&text, "netft_loopback.yaml").unwrap_or_else(|e| panic!("{e}"))
}

/// Connects the cell file's left Net F/T through the backend's own configuration, whose UDP
/// socket is on 127.0.0.1 for a box on loopback (checked).
fn connect_netft(file: &CellFile, clock: SharedClock) -> NetFtSensor {
    let FtBackend::Netft(settings) = &file.devices.left.ft else {
        panic!("the left F/T is not `netft`");
    };
    let config = settings.config();
    assert_eq!(config.local, SocketAddr::new(LOOPBACK, 0));
    NetFtSensor::connect(config, clock).expect("connects to the emulator")
}

/// The cell `CellFile::build` makes of `file` (assemble.rs: mock devices, the real sensor on the
/// left, the tool on the force controller, the wall clock), with `netft` connected on loopback.
/// With `arm: false` the left role has only its F/T sensor (and gripper).
fn netft_host_cell(file: &CellFile, arm: bool) -> (SharedCell, WallWorld, Arc<WallClock>) {
    let (shared, world, clock, _) = netft_host_cell_with_mock(file, arm);
    (shared, world, clock)
}

/// [`netft_host_cell`], and the mock devices, to inspect.
fn netft_host_cell_with_mock(
    file: &CellFile,
    arm: bool,
) -> (SharedCell, WallWorld, Arc<WallClock>, MockCell) {
    let mock = MockCell::new();
    let clock = Arc::new(WallClock::new());
    let mut cell = Cell::new(clock.clone());
    let sensor = connect_netft(file, clock.clone());
    assert!(
        sensor.wait_for_records(5, Duration::from_secs(2)),
        "RDT streams"
    );
    assert_eq!(sensor.calibration().counts_per_force, file_cpf(file));
    cell.add_ft("left", Box::new(sensor));
    if arm {
        cell.add_arm(
            "left",
            mock.boxed_arm(Side::Left),
            MockCell::base_pose(Side::Left),
            Workspace::vs060_default(),
        );
        let t = file.devices.left.tool.expect("the file has a tool");
        cell.configure_force("left", |fc| {
            fc.tcp_in_sensor = t.tcp_in_sensor.pose();
            fc.compensator.payload = force_control::Payload::point(t.mass, Vector3::from(t.com));
        })
        .expect("tool");
    }
    cell.add_gripper("left", mock.boxed_gripper(Side::Left));
    cell.add_ft("right", mock.boxed_ft(Side::Right));
    cell.add_arm(
        "right",
        mock.boxed_arm(Side::Right),
        MockCell::base_pose(Side::Right),
        Workspace::vs060_default(),
    );
    cell.add_gripper("right", mock.boxed_gripper(Side::Right));
    cell.set_tracker(mock.boxed_tracker());
    let world = WallWorld::new(clock.clone(), Some(mock.clone()));
    (Arc::new(Mutex::new(cell)), world, clock, mock)
}

/// The counts per N the driver should use for this file (given, or read from the box).
fn file_cpf(file: &CellFile) -> u32 {
    match &file.devices.left.ft {
        FtBackend::Netft(s) => match (s.calibration, s.counts_per_force) {
            (cell_assembly::backends::netft::NetFtCalibration::Given, Some(cpf)) => cpf,
            _ => CPF,
        },
        _ => unreachable!(),
    }
}

/// What the driver must read for the emulator's current counts: counts / (counts per unit).
fn expected_from_counts(emu: &NetFtEmulator, cpf: u32, cpt: u32) -> [f64; 6] {
    let counts = emu.record(0).counts;
    std::array::from_fn(|i| f64::from(counts[i]) / f64::from(if i < 3 { cpf } else { cpt }))
}

fn as_array(w: &Wrench) -> [f64; 6] {
    [
        w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
    ]
}

/// Reads the left sensor through the host until `want` holds (the stream carries a new value
/// within a few ms), for at most 2 s; returns the last reading either way.
fn read_until(shared: &SharedCell, want: impl Fn(&WrenchReading) -> bool) -> WrenchReading {
    let deadline = Instant::now() + Duration::from_secs(2);
    loop {
        let r = lock_cell(shared).ft_read("left");
        match r {
            Ok(r) if want(&r) || Instant::now() >= deadline => return r,
            Err(e) if Instant::now() >= deadline => panic!("F/T read: {e}"),
            _ => std::thread::sleep(Duration::from_millis(2)),
        }
    }
}

fn close(a: &[f64; 6], b: &[f64; 6], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

fn wrench(f: [f64; 3], t: [f64; 3]) -> Wrench {
    Wrench::new(Vector3::from(f), Vector3::from(t))
}

#[test]
fn a_read_through_the_netft_driver_is_the_emulated_counts_over_the_calibration() {
    let emu = netft_emulator();
    let w = wrench([1.234_567, -2.5, -7.75], [0.125, -0.062_5, 0.2]);
    emu.set_wrench(&w);
    let file = netft_cell_file(&emu, "calinfo");
    let (shared, _world, _clock) = netft_host_cell(&file, true);
    let want = expected_from_counts(&emu, CPF, CPT);
    // The factor is the box's, not the emulator's default (10^6) nor an assumed one.
    assert!(close(&want, &as_array(&w), 1.0 / f64::from(CPF)));
    let r = read_until(&shared, |r| close(&as_array(&r.wrench), &want, 1e-12));
    assert!(
        close(&as_array(&r.wrench), &want, 1e-12),
        "{r:?} vs {want:?}"
    );
    assert_eq!(r.status, driver_api::SensorStatus::Ok);
    // The calibration came over TCP READCALINFO, once.
    assert_eq!(emu.tcp_requests().0, 1);
}

#[test]
fn a_given_calibration_in_the_cell_file_is_the_one_the_driver_uses() {
    let emu = netft_emulator();
    emu.set_wrench(&wrench([4.0, 0.0, -8.0], [0.0, 0.5, 0.0]));
    // A commissioning record that says twice the box's factors: readings are half, and the box
    // is not asked.
    let file = netft_cell_file(
        &emu,
        &format!(
            "given\n        counts_per_force: {}\n        counts_per_torque: {}",
            2 * CPF,
            2 * CPT
        ),
    );
    let (shared, _world, _clock) = netft_host_cell(&file, true);
    let want = expected_from_counts(&emu, 2 * CPF, 2 * CPT);
    let r = read_until(&shared, |r| close(&as_array(&r.wrench), &want, 1e-12));
    assert!(
        close(&as_array(&r.wrench), &want, 1e-12),
        "{r:?} vs {want:?}"
    );
    assert!((r.wrench.force.z + 4.0).abs() < 1e-9, "{r:?}");
    assert_eq!(emu.tcp_requests(), (0, 0), "nothing read from the box");
}

#[test]
fn a_tare_on_an_arm_goes_into_the_force_compensation_not_the_box() {
    let emu = netft_emulator();
    // The tool's weight and an offset, as the gauges read them in free space.
    let at_tare = wrench([0.8, -1.1, -9.3], [0.05, 0.12, -0.03]);
    emu.set_wrench(&at_tare);
    let file = netft_cell_file(&emu, "auto");
    let (shared, _world, _clock) = netft_host_cell(&file, true);
    let raw_tare = expected_from_counts(&emu, CPF, CPT);
    read_until(&shared, |r| close(&as_array(&r.wrench), &raw_tare, 1e-12));

    // Before the tare the compensation removes the modelled gravity only: the offset shows.
    let before = lock_cell(&shared).signals("left").expect("signals");
    assert!(before.force.norm() > 1.0, "{:?}", before.force);

    lock_cell(&shared).ft_bias("left").expect("tare");
    // The host's compensation now removes it: the arm feels nothing.
    let s = lock_cell(&shared).signals("left").expect("signals");
    assert!(s.force.norm() < 1e-6, "after the tare: {:?}", s.force);
    assert!(!s.force_control);
    // Not the device: no bias command went to the box, the box's bias is zero, and the reading
    // is still raw.
    assert!(
        !emu.requests()
            .iter()
            .any(|r| r.command == Command::SetSoftwareBias),
        "{:?}",
        emu.requests()
    );
    assert_eq!(emu.bias_counts(), [0; 6]);
    let r = read_until(&shared, |_| true);
    assert!(close(&as_array(&r.wrench), &raw_tare, 1e-12), "{r:?}");

    // A push of 3 N along the sensor's z (and a twist) after the tare: the raw reading is the
    // sum, the compensated force is the push alone, turned into the base frame.
    let push = wrench([0.0, 0.0, 3.0], [0.0, 0.0, 0.1]);
    emu.set_wrench(&wrench(
        (at_tare.force + push.force).into(),
        (at_tare.torque + push.torque).into(),
    ));
    let raw = expected_from_counts(&emu, CPF, CPT);
    let r = read_until(&shared, |r| close(&as_array(&r.wrench), &raw, 1e-12));
    assert!(close(&as_array(&r.wrench), &raw, 1e-12), "{r:?}");
    let mut cell = lock_cell(&shared);
    let tool = cell.arm_tool_pose("left").expect("tool pose");
    // tcp_in_sensor is a pure translation: the sensor's axes are the tool's.
    let want = tool.rotation
        * (Vector3::from([raw[0], raw[1], raw[2]])
            - Vector3::from([raw_tare[0], raw_tare[1], raw_tare[2]]));
    let s = cell.signals("left").expect("signals");
    assert!((s.force - want).norm() < 1e-9, "{:?} vs {want:?}", s.force);
    assert!((s.force.norm() - 3.0).abs() < 1e-5, "{:?}", s.force);
    drop(cell);
}

#[test]
fn a_tare_on_a_sensor_without_an_arm_is_the_boxs_software_bias() {
    let emu = netft_emulator();
    let first = wrench([2.0, -3.0, 5.5], [0.1, 0.0, -0.2]);
    emu.set_wrench(&first);
    let file = netft_cell_file(&emu, "calinfo");
    let (shared, _world, _clock) = netft_host_cell(&file, false);
    let raw = expected_from_counts(&emu, CPF, CPT);
    read_until(&shared, |r| close(&as_array(&r.wrench), &raw, 1e-12));
    lock_cell(&shared).ft_bias("left").expect("tare");
    // The RDT bias command (0x42) reached the box, which now subtracts the counts it had.
    let deadline = Instant::now() + Duration::from_secs(2);
    while emu.bias_counts() == [0; 6] && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
    assert_eq!(
        emu.requests()
            .iter()
            .filter(|r| r.command == Command::SetSoftwareBias)
            .count(),
        1
    );
    // The bias is the counts the gauges read at the tare; the box now sends zeros.
    let bias = emu.bias_counts();
    assert_eq!(bias, Calibration::si(CPF, CPT).to_counts(&as_array(&first)));
    assert!(bias.iter().any(|c| *c != 0));
    assert_eq!(emu.record(0).counts, [0; 6]);
    let r = read_until(&shared, |r| as_array(&r.wrench) == [0.0; 6]);
    assert_eq!(as_array(&r.wrench), [0.0; 6], "zero after the box's bias");
    // A change after the tare reads as the change alone.
    emu.set_wrench(&wrench([2.5, -3.0, 4.5], [0.1, 0.25, -0.2]));
    let want = expected_from_counts(&emu, CPF, CPT);
    let r = read_until(&shared, |r| close(&as_array(&r.wrench), &want, 1e-12));
    assert!(
        close(&as_array(&r.wrench), &want, 1e-12),
        "{r:?} vs {want:?}"
    );
    assert!((r.wrench.force.x - 0.5).abs() < 1e-5 && (r.wrench.force.z + 1.0).abs() < 1e-5);
}

// ---------------------------------------------------------------------------------------------
// Faults mid-run: the watchdogs
// ---------------------------------------------------------------------------------------------

/// Runs the 10 s slow move, makes a device go silent after 1 s (`silence`), and checks the
/// protective stop: the tree fails within 3 s, the reason names the device, the arm's last
/// command is a stop, and the reason is on the failing leaf.
fn slow_move_with_silence(
    shared: &SharedCell,
    world: &mut dyn World,
    mock: &MockCell,
    silence: impl FnOnce() + Send,
    reason: &str,
) {
    let started = Instant::now();
    let ran = std::thread::scope(|s| {
        s.spawn(|| {
            std::thread::sleep(Duration::from_secs(1));
            silence();
        });
        run_tree(&trees_dir().join("examples/slow_move.yaml"), shared, world)
    });
    assert_eq!(ran.status, Status::Failure, "{:#?}", ran.log);
    assert!(
        started.elapsed() < Duration::from_secs(4),
        "stopped at the fault, not at the end of the move: {:?}",
        started.elapsed()
    );
    let stops = lock_cell(shared).protective_stops();
    assert!(
        stops
            .iter()
            .any(|(role, why)| role == "left" && why.contains(reason)),
        "{stops:?}"
    );
    let last = mock.arm(Side::Left).last_command().expect("the arm moved");
    assert!(
        matches!(last.command, driver_mock::ArmCommand::Stop),
        "{last:?}"
    );
    assert!(
        ran.errors()
            .iter()
            .any(|e| e.contains("protective stop on `left`") && e.contains(reason)),
        "{:?}",
        ran.errors()
    );
}

#[test]
fn an_ft_stream_that_stops_mid_run_ends_in_a_protective_stop() {
    let _one_at_a_time = wall_clock_test();
    let emu = netft_emulator();
    let file = netft_cell_file(&emu, "auto");
    let (shared, mut world, _clock, mock) = netft_host_cell_with_mock(&file, true);
    slow_move_with_silence(
        &shared,
        &mut world,
        &mock,
        || emu.set_silent(true),
        "F/T sensor `left`",
    );
}

#[test]
fn a_gripper_that_stops_answering_mid_run_ends_in_a_protective_stop() {
    let _one_at_a_time = wall_clock_test();
    let emu = gripper_emulator();
    let file = gripper_cell_file(emu.local_addr());
    let cell_assembly::GripperBackend::Robotiq(settings) = &file.devices.left.gripper else {
        panic!("the left gripper is robotiq");
    };
    // The cell CellFile::build makes, by hand, to keep the mock arm for inspection.
    let mock = MockCell::new();
    let clock = Arc::new(WallClock::new());
    let mut cell = Cell::new(clock.clone());
    for (role, side) in [("left", Side::Left), ("right", Side::Right)] {
        cell.add_ft(role, mock.boxed_ft(side));
        cell.add_arm(
            role,
            mock.boxed_arm(side),
            MockCell::base_pose(side),
            Workspace::vs060_default(),
        );
    }
    cell.add_gripper(
        "left",
        settings
            .connect(clock.clone())
            .expect("the gripper answers"),
    );
    cell.add_gripper("right", mock.boxed_gripper(Side::Right));
    cell.set_tracker(mock.boxed_tracker());
    let shared: SharedCell = Arc::new(Mutex::new(cell));
    let mut world = WallWorld::new(clock, Some(mock.clone()));
    slow_move_with_silence(
        &shared,
        &mut world,
        &mock,
        || emu.set_silent(true),
        "gripper `left`",
    );
}

// ---------------------------------------------------------------------------------------------
// The arm over b-CAP and the tracker over NatNet, selected in a cell file
// ---------------------------------------------------------------------------------------------

#[test]
fn a_tree_moves_an_arm_over_bcap_and_reads_the_tracker_over_natnet() {
    let _one_at_a_time = wall_clock_test();
    use driver_bcap::emulator::{EmulatorConfig as Rc8EmulatorConfig, Rc8Emulator};
    use driver_natnet::emulator::{EmulatedBody, NatNetEmulator};
    let rc8 =
        Rc8Emulator::start(Rc8EmulatorConfig::ephemeral()).expect("RC8 emulator on 127.0.0.1");
    let motive = NatNetEmulator::start().expect("NatNet emulator on 127.0.0.1");
    // The pin 0.4 m ahead, 0.1 m to the side, on a table 0.02 m high, in Motive's y-up frame.
    motive.set_body(EmulatedBody::at("pin", 7, [0.4, 0.02, -0.1]));
    let text = format!(
        "name: b-CAP and NatNet bench (loopback)
devices:
  left:
    # Tests share a loaded machine: a slvMove reply may take longer than a controller's 16 ms.
    arm: {{bcap: {{address: 127.0.0.1, port: {}, slave_call_timeout_ms: 250, stale_after_ms: 500}}}}
    ft: mock
    gripper: mock
  right: {{arm: mock, ft: mock, gripper: mock}}
  tracker: {{natnet: {{server: 127.0.0.1, command_port: {}, data_port: {}}}}}
",
        rc8.port(),
        motive.command_addr().port(),
        motive.data_port()
    );
    let file = CellFile::parse(&text, "bcap_natnet.yaml").unwrap_or_else(|e| panic!("{e}"));
    assert!(file.has_hardware());
    let mut built = file.build(1).unwrap_or_else(|e| panic!("{e}"));
    assert!(built.wall_clock);
    assert!(rc8.arm_taken() && rc8.motor_on(), "the RC8 session is up");
    let before = lock_cell(&built.shared)
        .arm_tool_pose("left")
        .expect("the tool pose from the RC8's joints");
    // The tracker: Motive's y-up pose comes out in the cell's z-up frame.
    let pin = lock_cell(&built.shared)
        .tracker_pose("pin")
        .expect("the pin over NatNet");
    let p = pin.pose.translation.vector;
    assert!(
        (p - Vector3::new(0.4, 0.1, 0.02)).norm() < 1e-6, // f32 on the wire
        "y-up (0.4, 0.02, -0.1) is z-up (0.4, 0.1, 0.02): {p:?}"
    );
    // A 50 mm lift at 25 mm/s through the standard Approach primitive, streamed in slave mode.
    let tree = std::env::temp_dir().join(format!("bcap-lift-{}.yaml", std::process::id()));
    std::fs::write(
        &tree,
        "trees:\n  Main:\n    root:\n      Approach: {name: lift, arm: left, from_current: true, offset: {position: [0.0, 0.0, 0.05]}, speed: 0.025}\n",
    )
    .expect("write the tree");
    let ran = run_tree(&tree, &built.shared, built.world.as_mut());
    assert_eq!(ran.status, Status::Success, "{:#?}", ran.errors());
    let after = lock_cell(&built.shared)
        .arm_tool_pose("left")
        .expect("pose");
    let lift = after.translation.vector - before.translation.vector;
    assert!(
        (lift - Vector3::new(0.0, 0.0, 0.05)).norm() < 0.002,
        "the tool rose 50 mm: {lift:?}"
    );
    assert!(
        rc8.slv_moves() > 100,
        "streamed: {} slvMove calls",
        rc8.slv_moves()
    );
}
