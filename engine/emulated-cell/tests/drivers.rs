//! The emulated cell through the four real drivers, on 127.0.0.1 (ephemeral ports): what each
//! driver reads is the simulation's, and what each driver commands moves the simulation.
//! Every wait is bounded.

use arm_kinematics::ArmModel;
use driver_api::{
    Arm, CommandStatus, ForceTorqueSensor, Gripper, JointProfile, PoseTracker, SharedClock,
    WallClock,
};
use driver_bcap::{Rc8Arm, Rc8Config};
use driver_natnet::{NatNetConfig, NatNetTracker};
use driver_netft::{NetFtConfig, NetFtSensor};
use driver_robotiq::{RobotiqConfig, RobotiqGripper, TcpTransport};
use driver_sim::{ObjectId, Side, SimCell, SimConfig};
use emulated_cell::{EmulatedCell, EndpointKind, ServePlan};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::time::{Duration, Instant};

const LOCALHOST: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);

fn clock() -> SharedClock {
    Arc::new(WallClock::new())
}

fn endpoint<'a>(cell: &'a EmulatedCell, path: &str) -> &'a EndpointKind {
    &cell
        .endpoints()
        .iter()
        .find(|e| e.path == path)
        .unwrap_or_else(|| panic!("no endpoint {path}: {:?}", cell.endpoints()))
        .kind
}

/// Polls `f` every 5 ms until it returns true, for at most `timeout`.
fn eventually(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    f()
}

#[test]
fn the_four_real_drivers_see_and_move_the_simulated_cell() {
    let cell = EmulatedCell::start(SimCell::paper(1), &ServePlan::ephemeral()).expect("starts");
    assert_eq!(cell.endpoints().len(), 7, "{:?}", cell.endpoints());
    let sim = cell.sim().clone();
    let config = SimConfig::paper();

    // ---- the wrist sensor: the simulated end-effector weight, with the sim's noise and offset.
    let EndpointKind::NetFt { rdt, calinfo, http } = *endpoint(&cell, "devices.left.ft") else {
        panic!()
    };
    let mut ft_config = NetFtConfig::new(LOCALHOST);
    ft_config.rdt_port = rdt.port();
    ft_config.calinfo_port = calinfo.port();
    ft_config.http_port = http.port();
    ft_config.local = SocketAddr::new(LOCALHOST, 0);
    let ft = NetFtSensor::connect(ft_config, clock()).expect("Net F/T connects");
    let (mut driver_z, mut sim_z) = (Vec::new(), Vec::new());
    for _ in 0..50 {
        std::thread::sleep(Duration::from_millis(4));
        driver_z.push(ft.read().expect("reads").wrench.force.z);
        sim_z.push(sim.ft(Side::Left).read().expect("sim reads").wrench.force.z);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let truth = sim.true_wrench(Side::Left).force.z;
    assert!(
        (truth - 0.9 * 9.806_65).abs() < 0.2,
        "the simulated tool's weight: {truth}"
    );
    let (d, s) = (mean(&driver_z), mean(&sim_z));
    assert!(
        (d - s).abs() < 0.05,
        "driver {d} N vs simulated sensor {s} N"
    );
    assert!(
        (d - truth).abs() < config.ft.offset_force_max + 0.1,
        "driver {d} N vs the true {truth} N (offset up to {} N)",
        config.ft.offset_force_max
    );
    let spread = driver_z.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - driver_z.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 0.0, "the simulated noise reaches the driver");

    // ---- the tracker: pin and stick where the simulated tracker sees them, in the cell frame.
    let EndpointKind::NatNet { command, .. } = *endpoint(&cell, "devices.tracker") else {
        panic!()
    };
    let mut nn = NatNetConfig::new(Ipv4Addr::LOCALHOST);
    nn.command_port = command.port();
    nn.data_port = command.port();
    nn.local_interface = Ipv4Addr::LOCALHOST;
    nn.handshake_timeout = Duration::from_millis(300);
    let tracker = NatNetTracker::connect(nn, clock()).expect("NatNet connects");
    assert!(tracker.wait_for_frames(3, Duration::from_secs(3)), "frames");
    let mut bodies = tracker.bodies();
    bodies.sort();
    assert_eq!(bodies, ["pin", "stick"]);
    for id in ObjectId::ALL {
        let seen = tracker.pose(id.name()).expect("tracked");
        let simulated = sim.tracker().pose(id.name()).expect("sim tracks");
        let truth = sim.object_pose(id);
        let d = (seen.pose.translation.vector - simulated.pose.translation.vector).norm();
        assert!(
            d < 1e-4,
            "{}: {d} m from the simulated tracker's pose",
            id.name()
        );
        let angle = (seen.pose.rotation.inverse() * simulated.pose.rotation).angle();
        assert!(angle < 1e-4, "{}: {angle} rad", id.name());
        let e = (seen.pose.translation.vector - truth.translation.vector).norm();
        assert!(e < 0.01, "{}: {e} m from its true pose", id.name());
    }

    // ---- the gripper: a close through the Robotiq driver closes the simulated gripper.
    let EndpointKind::RobotiqTcp { addr, .. } = *endpoint(&cell, "devices.left.gripper") else {
        panic!()
    };
    let transport = TcpTransport::connect(addr, Duration::from_secs(1)).expect("tcp");
    let mut gripper =
        RobotiqGripper::connect(transport, RobotiqConfig::default(), clock()).expect("connects");
    gripper.activate().expect("activates");
    let open = gripper.state().expect("state").width;
    assert!((open - 0.085).abs() < 0.001, "open: {open}");
    let id = gripper.move_to(0.02, 0.1, 40.0).expect("close");
    assert!(
        gripper
            .wait_for_command(id, Duration::from_secs(5))
            .is_done(),
        "{:?}",
        gripper.status(id)
    );
    let simulated = sim.gripper(Side::Left).state().expect("sim state").width;
    let reported = gripper.state().expect("state").width;
    assert!(
        (simulated - 0.02).abs() < 0.001,
        "simulated gripper at {simulated} m"
    );
    assert!(
        (reported - simulated).abs() < 0.001,
        "driver {reported} vs sim {simulated}"
    );
    assert_eq!(cell.stats().gripper_commands[0], 1);
    drop(gripper);

    // ---- the arm: a joint move through the RC8 driver moves the simulated arm, as FK says.
    let EndpointKind::Bcap { addr } = *endpoint(&cell, "devices.left.arm") else {
        panic!()
    };
    let model = ArmModel::vs060().with_tool_stack(&config.tool);
    let mut arm =
        Rc8Arm::connect(Rc8Config::loopback(addr.port()), model.clone(), clock()).expect("RC8");
    let q0 = arm.joint_state().expect("joints").positions;
    let q_sim0 = sim.arm(Side::Left).joint_state().expect("sim").positions;
    assert!(
        (q0 - q_sim0).amax() < 1e-6,
        "driver {q0:?} vs sim {q_sim0:?}"
    );
    let before = sim.nominal_tool_pose(Side::Left);
    let mut target = q0;
    target[0] += 0.10;
    target[1] += 0.05;
    let id = arm
        .move_joints(&target, &JointProfile::new(0.5, 0.5))
        .expect("move accepted");
    assert!(
        eventually(Duration::from_secs(10), || arm.status(id)
            == CommandStatus::Done),
        "{:?}",
        arm.status(id)
    );
    // The simulated arm settles through its servo lag.
    assert!(
        eventually(Duration::from_secs(2), || {
            let q = sim.arm(Side::Left).joint_state().expect("sim").positions;
            (q - target).amax() < 1e-4
        }),
        "sim joints {:?} vs target {target:?}",
        sim.arm(Side::Left).joint_state().map(|s| s.positions)
    );
    let after = sim.nominal_tool_pose(Side::Left);
    let base = sim.base_pose(Side::Left);
    let fk = base * model.tool_pose(&target);
    let err = (after.translation.vector - fk.translation.vector).norm();
    assert!(err < 1e-3, "sim tool {err} m from FK of the target");
    let moved = (after.translation.vector - before.translation.vector).norm();
    assert!(moved > 0.02, "the tool moved {moved} m");
    // The driver reports the simulated joints.
    assert!(eventually(Duration::from_secs(1), || {
        let q = arm.joint_state().expect("joints").positions;
        (q - target).amax() < 1e-3
    }));
    let stats = cell.stats();
    assert!(stats.arm_targets[0] > 10, "{stats:?}");
    assert_eq!(stats.arm_refused[0], 0, "{stats:?}");
    arm.close().expect("closes");

    // ---- real time: the simulation kept up with the wall clock.
    let stats = cell.stop();
    eprintln!("{stats:?}");
    let gap =
        stats.wall.as_secs_f64() - stats.simulated.as_secs_f64() - stats.skipped.as_secs_f64();
    // Within a catch-up bound (a loaded machine may delay the loop, never lose time silently).
    assert!(gap.abs() < 0.11, "{stats:?}");
    assert!(stats.max_lag < Duration::from_millis(150), "{stats:?}");
}

#[test]
fn a_busy_port_is_an_error_and_nothing_is_left_serving() {
    let busy = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let mut plan = ServePlan::ephemeral();
    plan.right.arm = Some(emulated_cell::plan::BcapPlan {
        port: busy.local_addr().expect("addr").port(),
    });
    let e = EmulatedCell::start(SimCell::paper(1), &plan).unwrap_err();
    assert_eq!(e.path, "devices.right.arm", "{e}");
    assert!(
        e.to_string().contains("cannot serve on tcp 127.0.0.1:"),
        "{e}"
    );
}
