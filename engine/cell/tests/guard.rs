//! The host's collision check of every motion (`collision:` in a cell file, `CellGuard`):
//! a straight move into an obstacle is refused before the arm moves, a move that crosses the
//! other arm's running motion is refused (the coordinated mode), a planned move goes around,
//! and a bad `collision:` section is a located error.

use bt_host::{MotionTarget, SafetyError, SharedCell, lock_cell};
use cell_assembly::CellFile;
use driver_api::{CartesianProfile, CommandStatus, JointVector, Pose, World, pose_from_xyz_rpy};
use std::time::Duration;

const CLUTTERED: &str = "
name: test cell with a wall
collision:
  obstacles:
    - {name: wall, min: [0.20, 0.30, 0.0], max: [0.55, 0.36, 0.14]}
";

const OPEN: &str = "name: test cell\n";

fn cell(text: &str) -> (SharedCell, Box<dyn World>) {
    let built = CellFile::parse(text, "test.yaml")
        .expect("cell file")
        .build(1)
        .expect("cell");
    (built.shared, built.world)
}

/// A tool pose pointing down at world (x, y, z), in `role`'s base frame.
fn down_at(role: &str, x: f64, y: f64, z: f64) -> Pose {
    let base_y = if role == "left" { 0.521 } else { -0.521 };
    pose_from_xyz_rpy([x, y - base_y, z], [std::f64::consts::PI, 0.0, 0.0])
}

fn profile() -> CartesianProfile {
    CartesianProfile::with_speed(&driver_api::ArmLimits::denso_vs060(), 0.2)
}

/// Steps the world and the cell for `ms` milliseconds.
fn run_for(shared: &SharedCell, world: &mut Box<dyn World>, ms: u64) {
    for _ in 0..ms {
        world.advance(Duration::from_millis(1));
        let now = world.now();
        lock_cell(shared).step(now);
    }
}

fn joints(shared: &SharedCell, role: &str) -> JointVector {
    lock_cell(shared)
        .arm_joint_state(role)
        .expect("joints")
        .positions
}

#[test]
fn a_straight_move_through_a_wall_is_refused_before_the_arm_moves() {
    let (shared, mut world) = cell(CLUTTERED);
    // From above the pin's place, low, to the stick's side: the line crosses the wall.
    let start = down_at("left", 0.40, 0.52, 0.06);
    let id = lock_cell(&shared)
        .arm_move_cartesian("left", &start, &profile())
        .expect("the first move is free");
    run_for(&shared, &mut world, 3000);
    assert_eq!(
        lock_cell(&shared).arm_status("left", id).expect("status"),
        CommandStatus::Done
    );
    let before = joints(&shared, "left");
    let across = down_at("left", 0.35, 0.05, 0.06);
    let e = lock_cell(&shared)
        .arm_move_cartesian("left", &across, &profile())
        .expect_err("the wall is in the way");
    assert!(matches!(e, SafetyError::Refused { .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("`wall`") && text.contains("of the way"),
        "{text}"
    );
    run_for(&shared, &mut world, 200);
    assert!(
        (joints(&shared, "left") - before).amax() < 1e-9,
        "the arm stayed"
    );
    // The same target as a joint move is refused too.
    let q_across = {
        let c = lock_cell(&shared);
        drop(c);
        let model = arm_kinematics::ArmModel::vs060()
            .with_tool_stack(&arm_kinematics::ToolStack::lab_default());
        model
            .inverse_kinematics(&across, &before, &arm_kinematics::IkParams::default())
            .expect("reachable")
            .q
    };
    let e = lock_cell(&shared)
        .arm_move_joints("left", &q_across.into(), 0.5, 0.5)
        .expect_err("the wall is in the way of the joint line too");
    assert!(e.to_string().contains("`wall`"), "{e}");
}

#[test]
fn a_planned_move_goes_around_the_wall_and_arrives() {
    let (shared, mut world) = cell(CLUTTERED);
    let start = down_at("left", 0.40, 0.52, 0.06);
    lock_cell(&shared)
        .arm_move_cartesian("left", &start, &profile())
        .expect("free");
    run_for(&shared, &mut world, 3000);
    let target = down_at("left", 0.35, 0.05, 0.06);
    let prepared = lock_cell(&shared)
        .prepare_motion("left", MotionTarget::Tool(target), 0.2)
        .expect("prepare")
        .expect("the cell has a collision model");
    assert!(!prepared.check().is_free());
    let planned = prepared.plan().expect("a way around");
    let id = lock_cell(&shared)
        .arm_run_trajectory("left", planned.clone())
        .expect("run");
    let mut ms = 0;
    while lock_cell(&shared).arm_status("left", id).expect("status") == CommandStatus::Running {
        run_for(&shared, &mut world, 10);
        ms += 10;
        assert!(ms < 20_000, "the trajectory never ended");
    }
    assert_eq!(
        lock_cell(&shared).arm_status("left", id).expect("status"),
        CommandStatus::Done
    );
    let reached = lock_cell(&shared).arm_tool_pose("left").expect("pose");
    assert!(
        (reached.translation.vector - target.translation.vector).norm() < 1e-3,
        "{reached:?}"
    );
    // Run at the planned pace: the trajectory's duration plus the settling.
    assert!(ms as f64 / 1000.0 >= planned.duration());
}

/// A tool pose at world (x, y, z) pointing along −y (`toward_minus_y`) or +y, in `role`'s base
/// frame.
fn sideways(role: &str, x: f64, y: f64, z: f64, toward_minus_y: bool) -> Pose {
    let base_y = if role == "left" { 0.521 } else { -0.521 };
    let roll = if toward_minus_y { 1.0 } else { -1.0 } * std::f64::consts::FRAC_PI_2;
    pose_from_xyz_rpy([x, y - base_y, z], [roll, 0.0, 0.0])
}

#[test]
fn a_move_onto_the_other_arms_running_motion_is_refused() {
    // The tools reach past each other over the middle: the left's to y = −0.10, the right's
    // to y = +0.10, each one's wrist in the other's tool.
    let left_to = sideways("left", 0.30, -0.10, 0.35, true);
    let right_to = sideways("right", 0.30, 0.10, 0.35, false);
    // With the right arm standing at home, the left arm's move is free.
    let (shared, _world) = cell(OPEN);
    lock_cell(&shared)
        .arm_move_cartesian("left", &left_to, &profile())
        .expect("free while the right arm stands at home");
    // With the right arm on its way there, the same move is refused: the host checks it
    // against every state the right arm's running motion will pass through.
    let (shared, mut world) = cell(OPEN);
    lock_cell(&shared)
        .arm_move_cartesian("right", &right_to, &profile())
        .expect("the right arm's move is free");
    run_for(&shared, &mut world, 50);
    let e = lock_cell(&shared)
        .arm_move_cartesian("left", &left_to, &profile())
        .expect_err("the arms would meet");
    assert!(e.to_string().contains("right "), "{e}");
    // Once the right arm is back home, it is free again.
    run_for(&shared, &mut world, 5000);
    let home = down_at("right", 0.35, -0.521, 0.30);
    let id = lock_cell(&shared)
        .arm_move_cartesian("right", &home, &profile())
        .expect("back home");
    while lock_cell(&shared).arm_status("right", id).expect("status") == CommandStatus::Running {
        run_for(&shared, &mut world, 10);
    }
    lock_cell(&shared)
        .arm_move_cartesian("left", &left_to, &profile())
        .expect("free again");
}

#[test]
fn a_bad_collision_section_is_located() {
    for (text, field) in [
        (
            "name: x\ncollision:\n  resolution: -1\n",
            "collision.resolution",
        ),
        (
            "name: x\ncollision:\n  obstacles:\n    - {name: w, min: [0, 0, 0], max: [0, 1, 1]}\n",
            "collision.obstacles[0]",
        ),
        (
            "name: x\ncollision:\n  planner: {joint_limit_scale: 2}\n",
            "collision.planner.joint_limit_scale",
        ),
        (
            "name: x\ncollision:\n  held:\n    left: {name: p, in_flange: {xyz: [0, 0, 0]}}\n",
            "collision.held.left",
        ),
    ] {
        let e = CellFile::parse(text, "bad.yaml").expect_err(text);
        let shown = e.to_string();
        assert!(shown.contains(field), "{shown}");
        assert!(e.location.is_some(), "{shown} has no line");
    }
}

#[test]
fn a_cell_names_its_arms_urdf_and_a_wrong_one_is_refused_on_a_simulated_cell() {
    let dir = std::env::temp_dir().join(format!("bt-guard-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let vs060 = arm_kinematics::VS060_URDF;
    std::fs::write(dir.join("vs060.urdf"), vs060).expect("write");
    // The same arm with its upper arm 5 cm longer: the second joint origin moved.
    let longer = vs060.replacen(
        r#"<origin xyz="0 0 0.305""#,
        r#"<origin xyz="0 0 0.355""#,
        1,
    );
    assert_ne!(longer, vs060, "the URDF has the figure to change");
    std::fs::write(dir.join("longer.urdf"), &longer).expect("write");
    let cell_with = |urdf: &str| {
        let path = dir.join(format!("cell-{urdf}.yaml"));
        std::fs::write(
            &path,
            format!("name: urdf test\ncollision:\n  arms: {{left: {urdf}}}\n"),
        )
        .expect("write");
        CellFile::load(&path).expect("cell file").build(1)
    };
    assert!(cell_with("vs060.urdf").is_ok());
    let e = cell_with("longer.urdf").err().expect("refused");
    assert!(
        e.to_string().contains("arms.left") && e.to_string().contains("not the simulated arm"),
        "{e}"
    );
    let e = cell_with("missing.urdf").err().expect("refused");
    assert!(e.to_string().contains("missing.urdf"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_planned_move_stops_on_arm_stop_and_a_new_move_replaces_it() {
    let (shared, mut world) = cell(CLUTTERED);
    lock_cell(&shared)
        .arm_move_cartesian("left", &down_at("left", 0.40, 0.52, 0.06), &profile())
        .expect("free");
    run_for(&shared, &mut world, 3000);
    let plan = |shared: &SharedCell| {
        lock_cell(shared)
            .prepare_motion(
                "left",
                MotionTarget::Tool(down_at("left", 0.35, 0.05, 0.06)),
                0.2,
            )
            .expect("prepare")
            .expect("a collision model")
            .plan()
            .expect("a way around")
    };
    let planned = plan(&shared);
    let id = lock_cell(&shared)
        .arm_run_trajectory("left", planned)
        .expect("run");
    run_for(&shared, &mut world, 300);
    lock_cell(&shared).arm_stop("left").expect("stop");
    assert_eq!(
        lock_cell(&shared).arm_status("left", id).expect("status"),
        CommandStatus::Cancelled
    );
    run_for(&shared, &mut world, 500);
    let q = joints(&shared, "left");
    run_for(&shared, &mut world, 500);
    assert!(
        (joints(&shared, "left") - q).amax() < 1e-9,
        "the arm is at rest"
    );
    // Planned again from where it stopped; a straight move then replaces the trajectory.
    let planned = plan(&shared);
    let id = lock_cell(&shared)
        .arm_run_trajectory("left", planned)
        .expect("run");
    run_for(&shared, &mut world, 100);
    lock_cell(&shared)
        .arm_move_cartesian("left", &down_at("left", 0.40, 0.52, 0.10), &profile())
        .expect("back up is free");
    assert_eq!(
        lock_cell(&shared).arm_status("left", id).expect("status"),
        CommandStatus::Cancelled
    );
}

#[test]
fn the_live_check_stops_an_arm_driven_into_the_wall_behind_the_hosts_back() {
    let built = CellFile::parse(CLUTTERED, "test.yaml")
        .expect("cell file")
        .build(1)
        .expect("cell");
    let (shared, mut world) = (built.shared, built.world);
    let sim = built.sim.expect("simulated");
    lock_cell(&shared)
        .arm_move_cartesian("left", &down_at("left", 0.40, 0.52, 0.06), &profile())
        .expect("free");
    run_for(&shared, &mut world, 3000);
    // Straight through the wall, commanded on the simulated arm itself: the host never saw
    // this command (as a real arm moved by something else), only its joints.
    use driver_api::Arm;
    sim.arm(driver_sim::Side::Left)
        .move_cartesian(&down_at("left", 0.35, 0.05, 0.06), &profile())
        .expect("the simulator takes it");
    let mut ms = 0;
    while lock_cell(&shared).protective_stops().is_empty() {
        run_for(&shared, &mut world, 1);
        ms += 1;
        assert!(ms < 5000, "never stopped");
    }
    let stops = lock_cell(&shared).protective_stops();
    assert!(
        stops
            .iter()
            .any(|(_, why)| why.contains("collision") && why.contains("`wall`")),
        "{stops:?}"
    );
    // Both arms stopped, and the left one refuses motion until the stop is cleared.
    assert!(
        lock_cell(&shared)
            .arm_move_cartesian("left", &down_at("left", 0.40, 0.52, 0.10), &profile())
            .is_err()
    );
}
