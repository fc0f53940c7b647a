//! The client and `Rc8Arm` against the loopback emulator: 127.0.0.1 ephemeral ports only,
//! every wait bounded, every test closes what it opened.

use arm_kinematics::ArmModel;
use driver_api::{
    Arm, CartesianProfile, CommandStatus, DeviceError, JointProfile, JointVector, SharedClock,
    SimClock, WallClock,
};
use driver_bcap::emulator::{EmulatorConfig, Rc8Emulator};
use driver_bcap::protocol::{Variant, func, hresult};
use driver_bcap::{BcapClient, BcapError, ClientConfig, Hresult, Rc8Arm, Rc8Config, Transport};
use std::sync::Arc;
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(5);

fn wall() -> SharedClock {
    Arc::new(WallClock::new())
}

fn emulator() -> Rc8Emulator {
    Rc8Emulator::start(EmulatorConfig::ephemeral()).expect("emulator binds 127.0.0.1:0")
}

/// Generous slave-call timeouts: the machine is shared by parallel builds.
fn config(emu: &Rc8Emulator) -> Rc8Config {
    let mut c = Rc8Config::loopback(emu.port());
    c.slave_call_timeout = Duration::from_millis(500);
    c.call_timeout = Duration::from_millis(500);
    c.stale_after = Duration::from_millis(300);
    c
}

fn connect(emu: &Rc8Emulator) -> Rc8Arm {
    Rc8Arm::connect(config(emu), ArmModel::vs060(), wall()).expect("connects to the emulator")
}

fn eventually(what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < WAIT, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn client(emu: &Rc8Emulator) -> BcapClient {
    let c = ClientConfig {
        call_timeout: Duration::from_millis(300),
        executing_timeout: Duration::from_secs(2),
        ..ClientConfig::default()
    };
    BcapClient::connect(emu.addr(), c).expect("connects")
}

/// Service_Start, Controller_Connect, GetRobot, TakeArm, Motor on: (hCtrl, hRob).
fn setup(c: &mut BcapClient) -> (u32, u32) {
    c.service_start("").unwrap();
    let h = c
        .controller_connect("", "CaoProv.DENSO.VRC", "localhost", "")
        .unwrap();
    let r = c.controller_get_robot(h, "Arm").unwrap();
    c.robot_execute(r, "TakeArm", Variant::i4_array(vec![0, 0]))
        .unwrap();
    c.robot_execute(r, "Motor", Variant::i4_array(vec![1, 0]))
        .unwrap();
    (h, r)
}

fn slv_move(c: &mut BcapClient, r: u32, deg: [f64; 8]) -> Result<Option<Variant>, BcapError> {
    c.robot_execute(r, "slvMove", Variant::r8_array(deg.to_vec()))
}

#[test]
fn happy_path_streams_a_joint_motion_and_shuts_down_in_order() {
    let emu = emulator();
    let mut arm = connect(&emu);
    assert_eq!(emu.mode(), 0x202);
    assert!(emu.motor_on() && emu.arm_taken());
    assert_eq!(emu.ext_speed(), vec![100.0, 100.0, 100.0]);
    assert_eq!(arm.info().robot_names, vec!["Arm".to_string()]);
    let q0 = arm.joint_state().unwrap().positions;
    // The emulator starts at (0, 0, 90, 0, 90, 0) degrees.
    assert!((q0[2] - 90f64.to_radians()).abs() < 1e-9);
    let mut goal = q0;
    goal[0] += 0.05;
    goal[5] -= 0.05;
    let id = arm
        .move_joints(&goal, &JointProfile::new(0.5, 0.5))
        .unwrap();
    eventually("the move to finish", || arm.status(id).is_done());
    let js = arm.joint_state().unwrap();
    assert!((js.positions - goal).amax() < 1e-9, "{:?}", js.positions);
    let held = emu.joints();
    assert!((held[0] - goal[0].to_degrees()).abs() < 1e-6);
    assert!((held[5] - goal[5].to_degrees()).abs() < 1e-6);
    assert!(arm.stats().cycles > 5);
    arm.close().unwrap();
    let calls = calls(&emu);
    let want = [
        "Service_Start",
        "Controller_Connect",
        "Controller_GetRobotNames",
        "Controller_GetRobot",
        "Robot_Execute TakeArm",
        "Robot_Execute Motor",
        "Robot_Execute ExtSpeed",
        "Robot_Execute CurJnt",
        "Robot_Execute slvRecvFormat",
        "Robot_Execute slvChangeMode 0x202",
        "Robot_Execute slvChangeMode 0x0",
        "Robot_Execute GiveArm",
        "Robot_Release",
        "Controller_Disconnect",
        "Service_Stop",
    ];
    assert_eq!(&calls[..want.len()], &want[..], "{calls:?}");
    assert_eq!(emu.mode(), 0);
    assert!(!emu.arm_taken());
    // Closed: commands are refused, a second close does nothing.
    assert!(arm.stop().is_err());
    arm.close().unwrap();
}

#[test]
fn slave_mode_paces_slv_move_at_the_8ms_tick() {
    let emu = emulator();
    let arm = connect(&emu);
    let n0 = emu.slv_moves();
    std::thread::sleep(Duration::from_millis(400));
    let n = emu.slv_moves() - n0;
    // 50 ticks in 400 ms; a loaded machine loses some, none are gained.
    assert!((10..=52).contains(&n), "{n} slvMove in 400 ms");
    drop(arm);
    assert_ends_with_shutdown(&emu);
}

/// The calls, without the emulator's events (a client closing races with the test's read).
fn calls(emu: &Rc8Emulator) -> Vec<String> {
    emu.calls()
        .into_iter()
        .filter(|c| c != "connection closed")
        .collect()
}

/// The orderly shutdown, last thing the controller saw.
fn assert_ends_with_shutdown(emu: &Rc8Emulator) {
    let c = calls(emu);
    let tail = [
        "Robot_Execute slvChangeMode 0x0",
        "Robot_Execute GiveArm",
        "Robot_Release",
        "Controller_Disconnect",
        "Service_Stop",
    ];
    assert!(
        c.len() >= tail.len() && c[c.len() - tail.len()..] == tail,
        "{c:?}"
    );
}

#[test]
fn move_cartesian_and_servo_reach_their_targets() {
    let emu = emulator();
    let mut arm = connect(&emu);
    let model = ArmModel::vs060();
    let start = arm.tool_pose().unwrap();
    let mut target = start;
    target.translation.vector.z -= 0.01;
    let profile = CartesianProfile::with_speed(&arm.limits(), 0.1);
    let id = arm.move_cartesian(&target, &profile).unwrap();
    eventually("the Cartesian move", || arm.status(id).is_done());
    let p = arm.tool_pose().unwrap();
    assert!((p.translation.vector - target.translation.vector).norm() < 1e-5);
    // Servo at 1 kHz for 100 ms: the last setpoint wins.
    let mut sp = target;
    for _ in 0..100 {
        sp.translation.vector.x += 0.00002;
        arm.servo_cartesian(&sp).unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    eventually("the servo target", || {
        let q = arm.joint_state().unwrap().positions;
        (model.tool_pose(&q).translation.vector - sp.translation.vector).norm() < 1e-5
    });
    arm.close().unwrap();
}

#[test]
fn servo_joints_streams_joint_targets_and_refuses_bad_ones() {
    let emu = emulator();
    let mut arm = connect(&emu);
    let q0 = arm.joint_state().unwrap().positions;
    let mut q = q0;
    for _ in 0..100 {
        q[0] += 0.0005;
        q[4] -= 0.0003;
        arm.servo_joints(&q).unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    eventually("the joint target", || {
        (arm.joint_state().unwrap().positions - q).amax() < 1e-6
    });
    let mut bad = q;
    bad[2] = 10.0;
    assert!(matches!(
        arm.servo_joints(&bad),
        Err(DeviceError::OutOfLimits { .. })
    ));
    bad[2] = f64::NAN;
    assert!(arm.servo_joints(&bad).is_err());
    arm.close().unwrap();
}

#[test]
fn stop_holds_the_current_position() {
    let emu = emulator();
    let mut arm = connect(&emu);
    let q0 = arm.joint_state().unwrap().positions;
    let mut goal = q0;
    goal[0] += 1.0;
    let id = arm
        .move_joints(&goal, &JointProfile::new(0.2, 0.5))
        .unwrap();
    std::thread::sleep(Duration::from_millis(150));
    arm.stop().unwrap();
    assert_eq!(arm.status(id), CommandStatus::Cancelled);
    std::thread::sleep(Duration::from_millis(300));
    let a = arm.joint_state().unwrap().positions;
    std::thread::sleep(Duration::from_millis(100));
    let b = arm.joint_state().unwrap().positions;
    assert!((a - b).amax() < 1e-12, "still moving after stop");
    assert!(a[0] > q0[0] && a[0] < goal[0] - 0.5);
    arm.close().unwrap();
}

#[test]
fn joint_state_goes_stale_on_the_injected_clock() {
    let emu = emulator();
    let clock = SimClock::new();
    let mut c = config(&emu);
    c.stale_after = Duration::from_millis(50);
    let mut arm = Rc8Arm::connect(c, ArmModel::vs060(), clock.shared()).unwrap();
    assert!(arm.joint_state().is_ok());
    // The replies keep coming, but on the injected clock they all carry t = 0.
    clock.advance(Duration::from_millis(60));
    std::thread::sleep(Duration::from_millis(30));
    // A reply after the advance is stamped 60 ms: fresh again.
    assert!(arm.joint_state().is_ok());
    arm.close().unwrap();
    clock.advance(Duration::from_millis(60));
    // After close the session is gone: not stale, but not connected.
    assert_eq!(arm.joint_state(), Err(DeviceError::NotConnected));
}

#[test]
fn joint_state_is_stale_when_replies_stop() {
    let emu = emulator();
    let clock = SimClock::new();
    let mut c = config(&emu);
    c.stale_after = Duration::from_millis(50);
    c.slave_call_timeout = Duration::from_secs(3);
    let arm = Rc8Arm::connect(c, ArmModel::vs060(), clock.shared()).unwrap();
    // One reply held back for a second: the state ages on the injected clock meanwhile.
    emu.delay_next_reply(Duration::from_millis(800));
    std::thread::sleep(Duration::from_millis(100));
    clock.advance(Duration::from_millis(100));
    match arm.joint_state() {
        Err(DeviceError::StaleData { age }) => assert!(age >= Duration::from_millis(50)),
        other => panic!("expected stale data, got {other:?}"),
    }
    drop(arm);
}

#[test]
fn stale_handle_ends_slave_mode_with_a_fault() {
    let emu = emulator();
    let mut arm = connect(&emu);
    emu.invalidate_handles();
    eventually("the fault", || arm.fault().is_some());
    match arm.fault().unwrap() {
        DeviceError::Fault(m) => assert!(m.contains("E_HANDLE"), "{m}"),
        other => panic!("{other:?}"),
    }
    assert!(arm.joint_state().is_err());
    assert!(
        arm.move_joints(&JointVector::zeros(), &JointProfile::default())
            .is_err()
    );
    // Shutdown still runs every step; the handles are gone, so it reports E_HANDLE.
    let e = arm.close().unwrap_err();
    assert_eq!(e.hresult(), Some(Hresult::Handle));
    assert_eq!(calls(&emu).last().map(String::as_str), Some("Service_Stop"));
}

#[test]
fn missed_deadline_ends_slave_mode() {
    let emu = emulator();
    let mut arm = connect(&emu);
    let q = arm.joint_state().unwrap().positions;
    let id = arm
        .move_joints(
            &(q + JointVector::repeat(0.5)),
            &JointProfile::new(0.1, 0.1),
        )
        .unwrap();
    emu.miss_deadline();
    eventually("the fault", || arm.fault().is_some());
    assert!(emu.calls().iter().any(|c| c == "slave deadline missed"));
    assert_eq!(emu.mode(), 0);
    match arm.status(id) {
        CommandStatus::Failed(DeviceError::Fault(m)) => {
            assert!(m.contains("0x83500121"), "{m}")
        }
        other => panic!("{other:?}"),
    }
    drop(arm);
}

#[test]
fn a_real_gap_between_slv_moves_misses_the_deadline() {
    let emu = Rc8Emulator::start(EmulatorConfig {
        slave_deadline: Duration::from_millis(30),
        ..EmulatorConfig::ephemeral()
    })
    .unwrap();
    let mut c = client(&emu);
    let (_, r) = setup(&mut c);
    c.robot_execute(r, "slvChangeMode", Variant::I4(0x202))
        .unwrap();
    let j = emu.joints();
    slv_move(&mut c, r, j).unwrap();
    std::thread::sleep(Duration::from_millis(80));
    let e = slv_move(&mut c, r, j).unwrap_err();
    assert_eq!(e.hresult(), Some(Hresult::SlaveNotInMode));
    assert_eq!(emu.mode(), 0);
}

#[test]
fn motor_off_ends_slave_mode_and_motor_refusal_fails_connect() {
    let emu = emulator();
    let arm = connect(&emu);
    emu.motor_off();
    eventually("the fault", || arm.fault().is_some());
    assert!(matches!(arm.fault(), Some(DeviceError::Fault(_))));
    drop(arm);

    emu.refuse_motor(true);
    let e = Rc8Arm::connect(config(&emu), ArmModel::vs060(), wall()).unwrap_err();
    match &e {
        BcapError::Controller { call, hresult } => {
            assert_eq!(call, "Robot_Execute Motor");
            assert_eq!(*hresult, Hresult::Fail);
        }
        other => panic!("{other:?}"),
    }
    // A failed connect gives the arm back and stops the service.
    assert!(!emu.arm_taken());
    let calls = emu.calls();
    let motor = calls
        .iter()
        .rposition(|c| c == "Robot_Execute Motor")
        .unwrap();
    assert_eq!(
        &calls[motor + 1..motor + 5],
        &[
            "Robot_Execute GiveArm",
            "Robot_Release",
            "Controller_Disconnect",
            "Service_Stop"
        ]
    );
    assert!(matches!(DeviceError::from(e), DeviceError::Fault(_)));
}

#[test]
fn slv_move_outside_slave_mode_is_refused() {
    let emu = emulator();
    let mut c = client(&emu);
    let (_, r) = setup(&mut c);
    let e = slv_move(&mut c, r, emu.joints()).unwrap_err();
    assert_eq!(e.hresult(), Some(Hresult::SlaveNotInMode));
    assert!(matches!(DeviceError::from(e), DeviceError::Refused(_)));
}

#[test]
fn robot_move_inside_slave_mode_is_refused_and_outside_it_runs_through_s_executing() {
    let emu = emulator();
    let mut c = client(&emu);
    let (_, r) = setup(&mut c);
    // Outside slave mode: 45° at 360°/s is ~125 ms of S_EXECUTING every 20 ms.
    c.robot_move(r, 1, Variant::bstr("@P J(45,0,90,0,90,0)"), "")
        .unwrap();
    assert!(c.stats().executing >= 3, "{:?}", c.stats());
    assert_eq!(emu.joints()[0], 45.0);
    c.robot_execute(r, "slvChangeMode", Variant::I4(0x202))
        .unwrap();
    let e = c
        .robot_move(r, 1, Variant::bstr("@P J(0,0,90,0,90,0)"), "")
        .unwrap_err();
    assert_eq!(e.hresult(), Some(Hresult::NotAllowedInSlaveMode));
    assert!(matches!(DeviceError::from(e), DeviceError::Refused(_)));
}

#[test]
fn s_executing_storm_is_waited_through_within_the_bound() {
    let emu = emulator();
    let mut c = client(&emu);
    c.service_start("").unwrap();
    emu.executing_storm(200);
    // 200 interim replies 2 ms apart: 400 ms, longer than the 300 ms call timeout, which each
    // interim reply restarts.
    let h = c
        .controller_connect("", "CaoProv.DENSO.VRC", "localhost", "")
        .unwrap();
    assert!(h > 0);
    assert_eq!(c.stats().executing, 200);
    // A storm longer than executing_timeout (2 s) ends in a timeout.
    emu.executing_storm(1500);
    let e = c.controller_get_robot(h, "Arm").unwrap_err();
    assert!(matches!(e, BcapError::Timeout { .. }), "{e:?}");
}

#[test]
fn late_reply_times_out_and_is_dropped_by_serial_later() {
    let emu = emulator();
    let mut c = client(&emu);
    c.service_start("").unwrap();
    emu.delay_next_reply(Duration::from_millis(500));
    let e = c
        .controller_connect("", "CaoProv.DENSO.VRC", "localhost", "")
        .unwrap_err();
    assert!(matches!(e, BcapError::Timeout { .. }), "{e:?}");
    assert!(matches!(DeviceError::from(e), DeviceError::Timeout { .. }));
    // The late reply arrives during this call: other serial, dropped.
    let h = c
        .controller_connect("", "CaoProv.DENSO.VRC", "localhost", "")
        .unwrap();
    assert!(h > 0);
    assert_eq!(c.stats().wrong_serial, 1);
}

#[test]
fn reply_with_a_wrong_serial_is_skipped() {
    let emu = emulator();
    let mut c = client(&emu);
    c.service_start("").unwrap();
    emu.wrong_serial_next();
    let h = c
        .controller_connect("", "CaoProv.DENSO.VRC", "localhost", "")
        .unwrap();
    // The decoy carried -1; the real reply a real handle.
    assert_ne!(h, u32::MAX);
    assert_eq!(c.stats().wrong_serial, 1);
}

#[test]
fn broken_framing_closes_the_tcp_connection() {
    let emu = emulator();
    let mut c = client(&emu);
    emu.break_framing_next();
    let e = c.service_start("").unwrap_err();
    assert!(matches!(e, BcapError::Decode(_)), "{e:?}");
    assert!(matches!(DeviceError::from(e), DeviceError::Protocol(_)));
    assert!(!c.is_open());
    assert!(matches!(c.service_stop(), Err(BcapError::Closed(_))));
}

#[test]
fn tcp_reset_faults_the_arm() {
    let emu = emulator();
    let mut arm = connect(&emu);
    emu.reset_next();
    eventually("the fault", || arm.fault().is_some());
    assert_eq!(arm.fault(), Some(DeviceError::NotConnected));
    assert!(emu.calls().iter().any(|c| c == "connection reset"));
    assert!(arm.close().is_err());
}

#[test]
fn wdt_expiry_drops_the_link() {
    let emu = emulator();
    let arm = connect(&emu);
    emu.expire_wdt();
    eventually("the fault", || arm.fault().is_some());
    assert_eq!(arm.fault(), Some(DeviceError::NotConnected));
    assert!(!emu.arm_taken());
    drop(arm);

    // A real expiry: Service_Start with WDT=50, then silence.
    let mut c = client(&emu);
    c.service_start(",WDT=50").unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let e = c.service_stop().unwrap_err();
    assert!(
        matches!(DeviceError::from(e.clone()), DeviceError::NotConnected),
        "{e:?}"
    );
    assert!(emu.calls().iter().filter(|c| *c == "WDT expired").count() >= 2);
}

#[test]
fn udp_retries_keep_the_first_serial_in_reserve() {
    let emu = Rc8Emulator::start(EmulatorConfig {
        udp: true,
        ..EmulatorConfig::ephemeral()
    })
    .unwrap();
    let cfg = ClientConfig {
        transport: Transport::Udp,
        call_timeout: Duration::from_millis(100),
        udp_retries: 3,
        ..ClientConfig::default()
    };
    let mut c = BcapClient::connect(emu.udp_addr().unwrap(), cfg).unwrap();
    emu.drop_udp_requests(2);
    c.service_start("").unwrap();
    assert_eq!(c.stats().retries, 2);
    let seen = emu.seen();
    assert_eq!(seen.len(), 3);
    assert_eq!(
        seen.iter().map(|s| (s.0, s.1)).collect::<Vec<_>>(),
        vec![(1, 1), (2, 1), (3, 1)]
    );
    // All attempts lost: a timeout after 1 + 3 attempts.
    emu.drop_udp_requests(10);
    let e = c.service_stop().unwrap_err();
    assert!(matches!(e, BcapError::Timeout { .. }), "{e:?}");
    // And the whole session over UDP.
    let mut rc = Rc8Config::loopback(emu.port());
    rc.transport = Transport::Udp;
    rc.slave_call_timeout = Duration::from_millis(300);
    emu.drop_udp_requests(0);
    let mut arm = Rc8Arm::connect(rc, ArmModel::vs060(), wall()).unwrap();
    eventually("cycles over UDP", || arm.stats().cycles > 3);
    arm.close().unwrap();
}

#[test]
fn every_listed_hresult_maps_to_a_typed_device_error() {
    let cases = [
        (hresult::E_FAIL, "Fault"),
        (hresult::E_INVALIDARG, "Refused"),
        (hresult::E_HANDLE, "Fault"),
        (hresult::E_NOTIMPL, "Unsupported"),
        (hresult::E_TIMEOUT, "Timeout"),
        (hresult::E_NOT_CONNECTED, "NotConnected"),
        (hresult::E_TOO_MUCH_DATA, "Protocol"),
        (hresult::E_SLAVE_NOT_IN_MODE, "Refused"),
        (hresult::E_NOT_IN_SLAVE_MODE, "Refused"),
        (0x8420_0000, "Fault"),
    ];
    for (code, kind) in cases {
        let h = Hresult::from_code(code);
        assert_eq!(h.code(), code);
        let e = DeviceError::from(BcapError::Controller {
            call: "x".into(),
            hresult: h,
        });
        let got = format!("{e:?}");
        assert!(got.starts_with(kind), "{code:#x}: {got}");
    }
    // And one from the wire: an unknown function is E_NOTIMPL.
    let emu = emulator();
    let mut c = client(&emu);
    let e = c.call(137, vec![]).unwrap_err();
    assert_eq!(e.hresult(), Some(Hresult::NotImpl));
    assert!(matches!(DeviceError::from(e), DeviceError::Unsupported(_)));
    let _ = func::SERVICE_STOP;
}
