//! The driver over TCP (RTU frames tunnelled, as through a serial-device server) and over a pty
//! named by path, against the emulator. Loopback only; every wait is bounded.

use driver_api::{CommandStatus, DeviceError, Gripper, GripperFault, ObjectDetection, WallClock};
use driver_robotiq::emulator::{EmulatorConfig, GripperEmulator};
use driver_robotiq::{
    ActivationStatus, RobotiqConfig, RobotiqGripper, TcpEmulatorServer, TcpTransport,
};
use std::net::{Ipv4Addr, SocketAddr, TcpListener};
use std::sync::Arc;
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(3);

fn config() -> RobotiqConfig {
    RobotiqConfig {
        stale_after: Duration::from_millis(500),
        activation_timeout: WAIT,
        ..RobotiqConfig::default()
    }
}

fn serve() -> TcpEmulatorServer {
    GripperEmulator::serve_tcp((Ipv4Addr::LOCALHOST, 0).into(), EmulatorConfig::default())
        .expect("emulator on 127.0.0.1")
}

fn connect(addr: SocketAddr) -> RobotiqGripper<TcpTransport> {
    let t = TcpTransport::connect(addr, Duration::from_secs(1)).expect("tcp connect");
    RobotiqGripper::connect(t, config(), Arc::new(WallClock::new())).expect("first status")
}

#[test]
fn activate_move_and_read_status_over_tcp() {
    let server = serve();
    assert!(server.local_addr().ip().is_loopback());
    assert_ne!(server.local_addr().port(), 0);
    server.set_object_width(Some(0.030));

    let mut g = connect(server.local_addr());
    g.activate().unwrap();
    assert_eq!(server.status().activation, ActivationStatus::Activated);
    let id = g.move_to(0.0, 0.15, 40.0).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::ContactWhileClosing);
    assert!((st.width - 0.030).abs() < 0.0005);

    let info = g.info(Duration::from_millis(300));
    assert_eq!(info.slave_id, 9);
    let status = info.status.expect("a status");
    assert!(status.activated);
    assert_eq!(status.activation, ActivationStatus::Activated);
    assert_eq!(status.object, ObjectDetection::ContactWhileClosing);
    assert_eq!(info.fault, None);
    assert!(info.statuses > 0 && info.polls >= info.statuses, "{info:?}");
    // Polled every 10 ms: at most 100 Hz; a loaded host may be far slower.
    assert!(
        info.status_rate_hz > 5.0 && info.status_rate_hz <= 110.0,
        "{info:?}"
    );
    assert_eq!(server.connections(), 1);

    // A fault shows in the info.
    server.set_fault(Some(0x0E));
    assert!(g.wait_for_polls(2, WAIT));
    let info = g.info(Duration::from_millis(30));
    assert_eq!(info.fault, Some(GripperFault::Overcurrent));
}

#[test]
fn a_new_connection_after_a_drop_finds_the_same_gripper() {
    let server = serve();
    let mut g = connect(server.local_addr());
    g.activate().unwrap();
    let id = g.move_to(0.05, 0.15, 40.0).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    drop(g);

    // The gripper stays activated across the TCP link dropping, as behind a gateway.
    let mut g = connect(server.local_addr());
    let st = g.state().unwrap();
    assert!((st.width - 0.05).abs() < 0.0005);
    let id = g.move_to(0.085, 0.15, 40.0).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    assert_eq!(server.connections(), 2);

    // A client that vanishes without closing does not lock the next one out.
    let stale = TcpTransport::connect(server.local_addr(), Duration::from_secs(1)).unwrap();
    let start = Instant::now();
    while server.connections() < 3 {
        assert!(start.elapsed() < WAIT, "third connection not accepted");
        std::thread::sleep(Duration::from_millis(1));
    }
    drop(g);
    let g = connect(server.local_addr());
    assert!(g.state().is_ok());
    drop(stale);
}

#[test]
fn the_emulator_serves_a_chosen_port_and_stops_when_dropped() {
    let (server, port) = (0..20)
        .find_map(|_| {
            let port = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
                .and_then(|l| l.local_addr())
                .ok()?
                .port();
            GripperEmulator::serve_tcp(
                (Ipv4Addr::LOCALHOST, port).into(),
                EmulatorConfig::default(),
            )
            .ok()
            .map(|s| (s, port))
        })
        .expect("a free port in 20 tries");
    assert_eq!(server.local_addr().port(), port);
    // The port is taken while it runs.
    assert!(GripperEmulator::serve_tcp(server.local_addr(), EmulatorConfig::default()).is_err());
    let g = connect(server.local_addr());
    assert!(g.wait_for_polls(3, WAIT));
    let addr = server.local_addr();
    drop(server);

    // Gone: the link fails and a new connection is refused.
    let start = Instant::now();
    while !matches!(
        g.state(),
        Err(DeviceError::StaleData { .. } | DeviceError::NotConnected)
    ) {
        assert!(start.elapsed() < WAIT, "the driver did not notice");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(g.last_error().is_some());
    assert!(TcpTransport::connect(addr, Duration::from_millis(300)).is_err());
}

#[test]
fn a_silent_gripper_over_tcp_times_out() {
    let server = serve();
    server.set_silent(true);
    let t = TcpTransport::connect(server.local_addr(), Duration::from_secs(1)).unwrap();
    let started = Instant::now();
    let r = RobotiqGripper::connect(
        t,
        RobotiqConfig {
            connect_timeout: Duration::from_millis(300),
            ..config()
        },
        Arc::new(WallClock::new()),
    );
    assert!(matches!(r, Err(DeviceError::Timeout { .. })));
    assert!(started.elapsed() < WAIT);
}

#[cfg(unix)]
#[test]
fn the_emulator_on_a_pty_is_opened_by_path_again_and_again() {
    use driver_robotiq::serial::{ROBOTIQ_BAUD, SerialTransport};
    let server = match GripperEmulator::serve_pty(ROBOTIQ_BAUD, EmulatorConfig::default()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("no pty here ({e}); skipped");
            return;
        }
    };
    let path = server.slave_path().to_path_buf();
    assert!(path.exists(), "{path:?}");
    server.set_object_width(Some(0.040));
    let open = || {
        let t = SerialTransport::open(&path, ROBOTIQ_BAUD).expect("open the slave by path");
        RobotiqGripper::connect(t, config(), Arc::new(WallClock::new())).expect("first status")
    };
    let mut g = open();
    g.activate().unwrap();
    let id = g.move_to(0.0, 0.15, 60.0).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    drop(g);
    // Closing the driver's descriptor does not end the emulator.
    std::thread::sleep(Duration::from_millis(50));
    let g = open();
    assert_eq!(
        g.state().unwrap().object,
        ObjectDetection::ContactWhileClosing
    );
}
