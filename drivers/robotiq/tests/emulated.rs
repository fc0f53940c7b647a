//! The driver against the emulator over an in-memory duplex. No network, no serial port; every
//! wait is bounded (3 s at most) and each test drops its gripper and emulator.

use driver_api::{
    Clock, CommandStatus, DeviceError, Gripper, GripperFault, ObjectDetection, SharedClock,
    SimClock, WallClock,
};
use driver_robotiq::emulator::{EmulatorConfig, GripperEmulator};
use driver_robotiq::{
    ActionRequest, DuplexEnd, ExceptionCode, FrameError, LinkError, Request, RobotiqConfig,
    RobotiqGripper, StatusRead, duplex,
};
use std::sync::Arc;
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(3);
const FAST: f64 = 0.15;
const FORCE: f64 = 40.0;

fn wall() -> SharedClock {
    Arc::new(WallClock::new())
}

fn config() -> RobotiqConfig {
    RobotiqConfig {
        // Generous where staleness is not under test: a loaded machine may pause us.
        stale_after: Duration::from_millis(500),
        activation_timeout: WAIT,
        ..RobotiqConfig::default()
    }
}

fn setup_with(
    emu: EmulatorConfig,
    cfg: RobotiqConfig,
) -> (GripperEmulator, RobotiqGripper<DuplexEnd>) {
    let (a, b) = duplex();
    let emu = GripperEmulator::with_config(b, emu);
    let gripper = RobotiqGripper::connect(a, cfg, wall()).expect("connect");
    (emu, gripper)
}

/// A connected, activated gripper.
fn activated() -> (GripperEmulator, RobotiqGripper<DuplexEnd>) {
    let (emu, mut g) = setup_with(EmulatorConfig::default(), config());
    g.activate().expect("activation");
    (emu, g)
}

fn mm(w: f64) -> f64 {
    w * 1e3
}

#[test]
fn activation_runs_the_sequence_and_waits_for_gsta_3() {
    let (emu, mut g) = setup_with(EmulatorConfig::default(), config());
    // Before activation: moves are refused, the state is readable.
    assert!(matches!(
        g.move_to(0.04, FAST, FORCE),
        Err(DeviceError::Refused(_))
    ));
    assert!(!g.raw_status().unwrap().0.is_activated());
    g.activate().unwrap();
    assert_eq!(
        emu.writes(),
        vec![ActionRequest::clear(), ActionRequest::activate()]
    );
    let (s, _) = g.raw_status().unwrap();
    assert!(s.is_activated());
    let st = g.state().unwrap();
    assert!((st.width - 0.085).abs() < 1e-9, "open after activation");
    assert_eq!(st.fault, None);
    // The driver reads with FC04 at 0x07D0, three registers.
    assert!(emu.requests().contains(&Request::ReadInput {
        address: 0x07D0,
        count: 3
    }));
}

#[test]
fn activation_is_bounded() {
    let emu = EmulatorConfig {
        activation_time: Duration::from_secs(60),
        ..EmulatorConfig::default()
    };
    let cfg = RobotiqConfig {
        activation_timeout: Duration::from_millis(100),
        ..config()
    };
    let (_emu, mut g) = setup_with(emu, cfg);
    assert_eq!(
        g.activate(),
        Err(DeviceError::Timeout {
            waited: Duration::from_millis(100)
        })
    );
}

#[test]
fn move_without_object_ends_at_target() {
    let (emu, mut g) = activated();
    let id = g.move_to(0.040, FAST, FORCE).unwrap();
    assert!(matches!(
        g.status(id),
        CommandStatus::Running | CommandStatus::Done
    ));
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::AtTargetNoObject);
    assert!(st.at_target);
    assert!((mm(st.width) - 40.0).abs() < 0.4, "{} mm", mm(st.width));
    assert!((mm(emu.width()) - 40.0).abs() < 0.4);
    // The request on the wire: action 0x09, the calibrated count, speed and force bytes.
    let w = *emu.writes().last().unwrap();
    assert_eq!(w.action_byte(), 0x09);
    let cal = g.config().calibration;
    assert_eq!(w.position, cal.width_to_count(0.040));
    assert_eq!((w.speed, w.force), (255, cal.force_to_byte(FORCE)));
}

#[test]
fn closing_onto_an_object_reports_contact_at_its_width() {
    let (emu, mut g) = activated();
    emu.set_object_width(Some(0.025));
    let id = g.move_to(0.0, FAST, FORCE).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::ContactWhileClosing);
    assert!(!st.at_target);
    assert!((mm(st.width) - 25.0).abs() < 0.4, "{} mm", mm(st.width));
    assert!(
        g.raw_status().unwrap().0.current > 0,
        "gripping draws current"
    );

    // Losing the object: the next close goes through to the target.
    emu.set_object_width(None);
    let id = g.move_to(0.010, FAST, FORCE).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    assert_eq!(g.state().unwrap().object, ObjectDetection::AtTargetNoObject);
}

#[test]
fn opening_onto_an_obstacle_reports_contact_while_opening() {
    let (emu, mut g) = activated();
    let id = g.move_to(0.020, FAST, FORCE).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    emu.set_opening_obstacle(Some(0.050));
    let id = g.move_to(0.085, FAST, FORCE).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
    let st = g.state().unwrap();
    assert_eq!(st.object, ObjectDetection::ContactWhileOpening);
    assert!((mm(st.width) - 50.0).abs() < 0.4);
}

#[test]
fn a_scripted_fault_fails_the_command_and_blocks_moves_until_reactivation() {
    let (emu, mut g) = activated();
    let id = g.move_to(0.0, 0.02, FORCE).unwrap(); // slow: still moving when the fault comes
    assert!(g.wait_for_polls(2, WAIT));
    emu.set_fault(Some(0x0E));
    assert_eq!(
        g.wait_for_command(id, WAIT),
        CommandStatus::Failed(DeviceError::GripperFault(GripperFault::Overcurrent))
    );
    let st = g.state().unwrap();
    assert_eq!(st.fault, Some(GripperFault::Overcurrent));
    assert!(st.width > 0.01, "the fingers halted");
    assert_eq!(
        g.move_to(0.04, FAST, FORCE),
        Err(DeviceError::GripperFault(GripperFault::Overcurrent))
    );
    // 0x0E clears on a rising edge of rACT: activation again.
    g.activate().unwrap();
    assert_eq!(g.state().unwrap().fault, None);
    let id = g.move_to(0.04, FAST, FORCE).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
}

#[test]
fn a_fault_that_activation_does_not_clear_is_reported_by_activate() {
    let (emu, mut g) = setup_with(EmulatorConfig::default(), config());
    emu.set_fault(Some(0x08));
    assert_eq!(
        g.activate(),
        Err(DeviceError::GripperFault(GripperFault::Overtemperature))
    );
}

#[test]
fn stop_cancels_and_a_new_move_supersedes() {
    let (emu, mut g) = activated();
    let first = g.move_to(0.0, 0.02, FORCE).unwrap();
    let second = g.move_to(0.060, 0.02, FORCE).unwrap();
    assert_eq!(g.status(first), CommandStatus::Cancelled);
    assert!(g.wait_for_polls(2, WAIT));
    g.stop().unwrap();
    assert_eq!(g.status(second), CommandStatus::Cancelled);
    assert!(!emu.action_request().go_to);
    let w = emu.width();
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(emu.width(), w, "the fingers stay where they stopped");
    assert_eq!(
        g.status(driver_api::CommandId(99)),
        CommandStatus::Failed(DeviceError::UnknownCommand(driver_api::CommandId(99)))
    );
}

#[test]
fn out_of_limit_commands_are_refused_and_not_sent() {
    let (emu, mut g) = activated();
    let writes = emu.writes().len();
    for (w, s, f) in [
        (0.09, FAST, FORCE),
        (-0.001, FAST, FORCE),
        (0.04, 0.01, FORCE),
        (0.04, 0.2, FORCE),
        (0.04, FAST, 10.0),
        (0.04, FAST, 300.0),
        (f64::NAN, FAST, FORCE),
    ] {
        assert!(
            matches!(g.move_to(w, s, f), Err(DeviceError::OutOfLimits { .. })),
            "{w} {s} {f}"
        );
    }
    assert_eq!(emu.writes().len(), writes);
}

#[test]
fn corrupted_replies_are_typed_errors_and_the_driver_recovers() {
    let (emu, mut g) = activated();
    emu.corrupt_next_replies(3);
    assert!(g.wait_for_polls(1, WAIT), "polling goes on after bad CRCs");
    assert!(g.stats().crc_errors >= 1);
    assert!(matches!(
        g.last_error(),
        Some((_, LinkError::Frame(FrameError::BadCrc { .. })))
    ));
    assert!(g.state().is_ok());

    // A write whose reply is corrupt is an error, not a command.
    emu.corrupt_next_replies(1_000_000);
    let err = g.move_to(0.04, FAST, FORCE).unwrap_err();
    assert!(
        matches!(&err, DeviceError::Protocol(m) if m.contains("bad CRC")),
        "{err:?}"
    );
    // Nothing good for longer than stale_after: the state is stale.
    std::thread::sleep(Duration::from_millis(600));
    assert!(matches!(g.state(), Err(DeviceError::StaleData { .. })));
    emu.corrupt_next_replies(0);
    assert!(g.wait_for_polls(1, WAIT));
    assert!(g.state().is_ok());
}

#[test]
fn silence_times_out_and_fails_the_running_command() {
    let cfg = RobotiqConfig {
        reply_timeout: Duration::from_millis(20),
        stale_after: Duration::from_millis(200),
        ..config()
    };
    let (emu, mut g) = setup_with(EmulatorConfig::default(), cfg);
    g.activate().unwrap();
    let id = g.move_to(0.0, 0.02, FORCE).unwrap();
    emu.set_silent(true);
    assert!(matches!(
        g.wait_for_command(id, WAIT),
        CommandStatus::Failed(DeviceError::Timeout { .. })
    ));
    assert!(matches!(g.state(), Err(DeviceError::StaleData { .. })));
    assert!(matches!(
        g.last_error(),
        Some((_, LinkError::Timeout { .. }))
    ));
    assert!(g.stats().timeouts >= 1);
    assert!(
        matches!(
            g.move_to(0.04, FAST, FORCE),
            Err(DeviceError::StaleData { .. })
        ),
        "refused while stale"
    );
    // The gripper comes back.
    emu.set_silent(false);
    assert!(g.wait_for_polls(1, WAIT));
    assert!(g.state().is_ok());
    assert!(
        g.status(id).is_finished(),
        "a failed command stays failed after recovery"
    );
}

#[test]
fn staleness_is_measured_on_the_injected_clock() {
    let clock = SimClock::new();
    let (a, b) = duplex();
    let emu = GripperEmulator::start(b);
    let cfg = RobotiqConfig {
        stale_after: Duration::from_millis(100),
        reply_timeout: Duration::from_millis(20),
        ..config()
    };
    let g = RobotiqGripper::connect(a, cfg, clock.shared()).unwrap();
    clock.advance(Duration::from_secs(1));
    assert!(g.wait_for_polls(1, WAIT));
    let st = g.state().unwrap();
    assert_eq!(st.stamp, Duration::from_secs(1), "stamped on the sim clock");
    emu.set_silent(true);
    std::thread::sleep(Duration::from_millis(60)); // let an in-flight poll finish
    clock.advance(Duration::from_millis(250));
    let stamp = g.raw_status().unwrap().1;
    assert_eq!(
        g.state(),
        Err(DeviceError::StaleData {
            age: clock.now() - stamp
        })
    );
}

#[test]
fn connect_to_a_silent_gripper_is_a_timeout() {
    let (a, b) = duplex();
    let emu = GripperEmulator::start(b);
    emu.set_silent(true);
    let cfg = RobotiqConfig {
        connect_timeout: Duration::from_millis(100),
        reply_timeout: Duration::from_millis(20),
        ..config()
    };
    assert!(matches!(
        RobotiqGripper::connect(a, cfg, wall()),
        Err(DeviceError::Timeout { .. })
    ));
}

#[test]
fn an_exception_reply_is_a_protocol_error() {
    let (a, b) = duplex();
    let _emu = GripperEmulator::start(b);
    let cfg = RobotiqConfig {
        input_base: 0x0100, // not the status block: exception 02
        connect_timeout: Duration::from_millis(200),
        ..config()
    };
    let err = RobotiqGripper::connect(a, cfg, wall()).err().unwrap();
    let expected: DeviceError = LinkError::Frame(FrameError::Exception {
        function: 0x04,
        code: ExceptionCode::IllegalAddress,
    })
    .into();
    assert_eq!(err, expected);
}

#[test]
fn fc03_status_reads_work_too() {
    let cfg = RobotiqConfig {
        status_read: StatusRead::HoldingRegisters,
        ..config()
    };
    let (emu, mut g) = setup_with(EmulatorConfig::default(), cfg);
    g.activate().unwrap();
    assert!(emu.requests().contains(&Request::ReadHolding {
        address: 0x07D0,
        count: 3
    }));
    let id = g.move_to(0.070, FAST, FORCE).unwrap();
    assert_eq!(g.wait_for_command(id, WAIT), CommandStatus::Done);
}

#[test]
fn a_closed_link_is_not_connected() {
    let (emu, mut g) = activated();
    drop(emu); // the far end goes away
    assert_eq!(
        g.move_to(0.04, FAST, FORCE).map_err(|e| {
            // Stale first or not connected, depending on timing; either way a value.
            matches!(e, DeviceError::NotConnected | DeviceError::StaleData { .. })
        }),
        Err(true)
    );
    assert!(g.wait_for_polls(0, WAIT));
    std::thread::sleep(Duration::from_millis(50));
    assert!(matches!(g.last_error(), Some((_, LinkError::Io { .. }))));
    let _ = g.close();
}

#[test]
fn a_write_with_a_garbled_reply_is_retried_then_fails_naming_the_attempts() {
    let (emu, mut g) = activated();
    // Two bad replies: the default two retries absorb them, and the command is written once
    // more each time (idempotent).
    let before = emu.writes().len();
    emu.corrupt_next_write_replies(2);
    g.move_to(0.04, FAST, FORCE)
        .expect("the third attempt is answered well");
    assert_eq!(emu.writes().len() - before, 3, "sent three times");
    assert_eq!(g.stats().crc_errors, 2);
    // Three bad replies: every attempt fails; the error says so and names the last cause.
    emu.corrupt_next_write_replies(3);
    let err = g.move_to(0.05, FAST, FORCE).unwrap_err();
    assert!(
        matches!(&err, DeviceError::Protocol(m) if m.contains("3 attempts failed") && m.contains("bad CRC")),
        "{err:?}"
    );
}
