//! The randomised scene (tolerances drawn per seed).

use driver_api::*;
use driver_sim::scenario::{ForceSlide, PIN_PROTRUSION, stick_pose_for_left_arm, tool_for_tip};
use driver_sim::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Duration;

/// FNV-1a over the bit patterns of everything a run can observe.
struct Fingerprint(u64);

impl Fingerprint {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn f(&mut self, v: f64) {
        for b in v.to_bits().to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn pose(&mut self, p: &Pose) {
        for v in p.to_homogeneous().iter() {
            self.f(*v);
        }
    }

    /// One millisecond: both sensors every period; poses, joints and widths every 10 ms.
    fn step(&mut self, cell: &SimCell, k: u64) {
        cell.advance(Duration::from_millis(1));
        for side in Side::BOTH {
            let r = cell.ft(side).read().expect("read");
            for v in r.wrench.to_vector6().iter() {
                self.f(*v);
            }
        }
        if k.is_multiple_of(10) {
            let tracker = cell.tracker();
            for id in ObjectId::ALL {
                self.pose(&cell.object_pose(id));
                self.pose(&tracker.pose(id.name()).expect("tracked").pose);
            }
            for side in Side::BOTH {
                self.pose(&cell.actual_tool_pose(side));
                for q in cell
                    .arm(side)
                    .joint_state()
                    .expect("joints")
                    .positions
                    .iter()
                {
                    self.f(*q);
                }
                self.f(cell.gripper(side).state().expect("gripper").width);
            }
        }
    }

    fn run(&mut self, cell: &SimCell, ms: u64) {
        for k in 0..ms {
            self.step(cell, k);
        }
    }

    fn until_done(&mut self, cell: &SimCell, done: impl Fn() -> bool, max_ms: u64) {
        for k in 0..max_ms {
            self.step(cell, k);
            if done() {
                return;
            }
        }
    }
}

fn tool_at(cell: &SimCell, side: Side, world: Vector3<f64>) -> Pose {
    cell.base_pose(side).inverse()
        * pose_from_xyz_rpy([world.x, world.y, world.z], [PI, 0.0, FRAC_PI_2])
}

fn move_to(fp: &mut Fingerprint, cell: &SimCell, side: Side, target: &Pose, speed: f64) {
    let mut arm = cell.arm(side);
    let id = arm
        .move_cartesian(target, &CartesianProfile::with_speed(&arm.limits(), speed))
        .expect("move accepted");
    fp.until_done(cell, || arm.status(id).is_finished(), 10_000);
}

fn close(fp: &mut Fingerprint, cell: &SimCell, side: Side) {
    let mut g = cell.gripper(side);
    let id = g.move_to(0.0, 0.1, 40.0).expect("close accepted");
    fp.until_done(cell, || g.status(id).is_finished(), 3_000);
}

/// A scripted run through the paths the scene's tolerances enter: the left arm grasps the lying
/// pin and lifts it, the right arm grasps the stick across its width and lifts it, then, on a
/// second cell of the same configuration and seed, the pin (put in the hand pointing down)
/// slides along the stick's middle axis at 3 N into hole 1 and is pushed down at 5 N.
/// The left arm grasps the lying pin at its middle and lifts it 5 cm, then the right arm
/// grasps the stick 70 mm from its centre and lifts it 5 cm.
fn grasp_both(fp: &mut Fingerprint, cell: &SimCell) {
    let pin = cell.object_pose(ObjectId::Pin) * nalgebra::Point3::new(0.0, 0.0, 0.015);
    let up = Vector3::new(0.0, 0.0, 0.05);
    move_to(
        fp,
        cell,
        Side::Left,
        &tool_at(cell, Side::Left, pin.coords + up),
        0.25,
    );
    move_to(
        fp,
        cell,
        Side::Left,
        &tool_at(cell, Side::Left, pin.coords),
        0.05,
    );
    close(fp, cell, Side::Left);
    assert_eq!(cell.holder(ObjectId::Pin), Some(Side::Left));
    move_to(
        fp,
        cell,
        Side::Left,
        &tool_at(cell, Side::Left, pin.coords + up),
        0.1,
    );
    let stick = cell.object_pose(ObjectId::Stick).translation.vector;
    let grasp = stick + Vector3::new(-0.07, 0.0, -0.004);
    move_to(
        fp,
        cell,
        Side::Right,
        &tool_at(cell, Side::Right, grasp + up),
        0.25,
    );
    move_to(
        fp,
        cell,
        Side::Right,
        &tool_at(cell, Side::Right, grasp),
        0.05,
    );
    close(fp, cell, Side::Right);
    assert_eq!(cell.holder(ObjectId::Stick), Some(Side::Right));
    move_to(
        fp,
        cell,
        Side::Right,
        &tool_at(cell, Side::Right, grasp + up),
        0.1,
    );
}

fn fingerprint(config: &SimConfig, seed: u64) -> u64 {
    let mut fp = Fingerprint::new();
    let cell = SimCell::new(config.clone(), seed).expect("valid");
    grasp_both(&mut fp, &cell);
    fp.run(&cell, 200);

    let cell = SimCell::new(config.clone(), seed).expect("valid");
    cell.set_object_pose(ObjectId::Stick, &stick_pose_for_left_arm());
    let in_tool = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, PIN_PROTRUSION),
        UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
    );
    cell.place_in_gripper(Side::Left, ObjectId::Pin, &in_tool, 40.0);
    let hole = cell.hole_position(1).expect("hole 1");
    let mut s = ForceSlide::new(
        cell.clone(),
        tool_for_tip(&cell, hole + Vector3::new(-0.01, 0.0, 0.003)),
    );
    s.move_to_start();
    // Settle on the top at 3 N, slide along x until the tool drops 0.3 mm (the hole), push at 5 N.
    let record = |fp: &mut Fingerprint| {
        fp.pose(&cell.object_pose(ObjectId::Pin));
        fp.pose(&cell.actual_tool_pose(Side::Left));
        for v in cell.true_wrench(Side::Left).to_vector6().iter() {
            fp.f(*v);
        }
    };
    for k in 0..1000u64 {
        s.tick(3.0, Vector3::zeros());
        if k.is_multiple_of(10) {
            record(&mut fp);
        }
    }
    let z0 = s.setpoint.translation.z;
    for k in 0..4000u64 {
        s.tick(3.0, Vector3::new(0.006 * 0.001, 0.0, 0.0));
        if k.is_multiple_of(10) {
            record(&mut fp);
        }
        if z0 - s.setpoint.translation.z > 0.0003 {
            break;
        }
    }
    for k in 0..2000u64 {
        s.tick(5.0, Vector3::zeros());
        if k.is_multiple_of(10) {
            record(&mut fp);
        }
    }
    fp.f(cell.pin_tip().z - hole.z);
    fp.0
}

/// The fingerprints of `SimConfig::paper()` with no tolerances, on x86_64 Linux, seeds 1 and 2.
/// First pinned at commit 1172384, before the scene could vary; re-pinned when the wrist sensor
/// began to measure the contacts' couple and held objects began to pivot in the pads (issue
/// 9 §2), which changes the physics of every contact on purpose; and again when the sensor
/// began to measure the end-effector's inertial load as the arm moves (issue 14 §1), which
/// changes every reading in motion and so the force controller's path, with the tool body's
/// spring anchored at the start of each substep (it had settled one substep ahead of the tool
/// and read a drag of k·v·h); and when a dynamic tool body's inertial share came to be taken
/// out as a point mass at the tool point rather than as mass at the end-effector's centre of
/// mass (the sensor then reads one rigid body's wrench in free motion, issue 14 §3).
const BEFORE_TOLERANCES: [(u64, u64); 2] = [(1, 0x3725_ba7a_caaf_dd89), (2, 0x72ce_102f_6b3b_98be)];

fn without_tolerances() -> SimConfig {
    let mut c = SimConfig::paper_varied();
    c.tolerances = TolerancesConfig::none();
    c
}

#[test]
fn without_tolerances_a_run_is_bit_identical_to_before_the_scene_varied() {
    assert_eq!(SimConfig::paper(), without_tolerances());
    for (seed, before) in BEFORE_TOLERANCES {
        let now = fingerprint(&without_tolerances(), seed);
        assert_eq!(
            now, before,
            "seed {seed}: {now:#018x}, before {before:#018x}"
        );
    }
}

/// `SimConfig::paper()` with one tolerance at its `TolerancesConfig::paper()` bound.
fn each_tolerance_alone() -> Vec<(&'static str, SimConfig)> {
    let p = TolerancesConfig::paper();
    let one = |name, set: &dyn Fn(&mut TolerancesConfig)| {
        let mut c = SimConfig::paper();
        set(&mut c.tolerances);
        (name, c)
    };
    vec![
        one("holes.along", &|t| t.holes.along = p.holes.along),
        one("holes.across", &|t| t.holes.across = p.holes.across),
        one("holes.diameter", &|t| t.holes.diameter = p.holes.diameter),
        one("pin.radius", &|t| t.pin.radius = p.pin.radius),
        one("pin.length", &|t| t.pin.length = p.pin.length),
        one("pin.placement_position", &|t| {
            t.pin.placement_position = p.pin.placement_position
        }),
        one("pin.placement_yaw", &|t| {
            t.pin.placement_yaw = p.pin.placement_yaw
        }),
        one("pin.grasp_yaw", &|t| t.pin.grasp_yaw = p.pin.grasp_yaw),
        one("pin.grasp_tilt", &|t| t.pin.grasp_tilt = p.pin.grasp_tilt),
        one("stick.size", &|t| t.stick.size = p.stick.size),
        one("stick.placement_position", &|t| {
            t.stick.placement_position = p.stick.placement_position
        }),
        one("stick.placement_yaw", &|t| {
            t.stick.placement_yaw = p.stick.placement_yaw
        }),
        one("stick.grasp_yaw", &|t| {
            t.stick.grasp_yaw = p.stick.grasp_yaw
        }),
        one("stick.grasp_pitch", &|t| {
            t.stick.grasp_pitch = p.stick.grasp_pitch
        }),
    ]
}

/// The fingerprint sees every tolerance, so the bit-identity above is not vacuous.
#[test]
fn every_tolerance_alone_changes_the_run() {
    let (seed, before) = BEFORE_TOLERANCES[0];
    let all = each_tolerance_alone();
    assert_eq!(all.len(), 14, "one row per tolerance");
    for (name, config) in all {
        let scene = SimCell::new(config.clone(), seed).expect("valid").scene();
        assert_ne!(
            scene,
            Scene {
                hole_offsets: vec![[0.0; 2]; 3],
                ..Scene::default()
            },
            "{name}"
        );
        assert_ne!(
            fingerprint(&config, seed),
            before,
            "{name} does not change the run"
        );
    }
}

#[test]
fn the_varied_scene_is_deterministic_per_seed_and_differs_between_seeds() {
    let varied = SimConfig::paper_varied();
    let scene = |seed| SimCell::new(varied.clone(), seed).expect("valid").scene();
    assert_eq!(scene(5), scene(5));
    assert_ne!(scene(5), scene(6));
    let truth = |seed| {
        SimCell::new(varied.clone(), seed)
            .expect("valid")
            .true_config()
    };
    assert_eq!(truth(5), truth(5));
    assert_ne!(truth(5), SimConfig::paper_varied());
    let (a, b, c) = (
        fingerprint(&varied, 5),
        fingerprint(&varied, 5),
        fingerprint(&varied, 6),
    );
    assert_eq!(a, b, "same seed, same run");
    assert_ne!(a, c, "another seed, another run");
}

/// The scene has streams of its own: the sensors' offsets and noise and the tracker's errors
/// of a seed are the same in the perfect and the varied scene.
#[test]
fn the_varied_scene_leaves_the_perception_draws_alone() {
    for seed in [1, 2, 3] {
        let perfect = SimCell::new(SimConfig::paper(), seed).expect("valid");
        let varied = SimCell::new(SimConfig::paper_varied(), seed).expect("valid");
        for id in ObjectId::ALL {
            assert_eq!(
                perfect.tracker_error(id),
                varied.tracker_error(id),
                "{id:?}"
            );
        }
        for _ in 0..100 {
            perfect.advance(Duration::from_millis(1));
            varied.advance(Duration::from_millis(1));
            for side in Side::BOTH {
                // Nothing is held or touched yet: the same truth, so the same readings.
                let (a, b) = (
                    perfect.ft(side).read().unwrap(),
                    varied.ft(side).read().unwrap(),
                );
                assert_eq!(a.wrench.to_vector6(), b.wrench.to_vector6());
            }
        }
    }
}

/// Grasped, each object sits in the hand turned by its drawn offset (about the pads' contact),
/// once it is lifted clear of the table.
#[test]
fn a_grasped_object_is_turned_in_the_hand_by_the_drawn_offset() {
    let mut varied = SimConfig::paper();
    let p = TolerancesConfig::paper();
    varied.tolerances.pin.grasp_yaw = p.pin.grasp_yaw;
    varied.tolerances.pin.grasp_tilt = p.pin.grasp_tilt;
    varied.tolerances.stick.grasp_yaw = p.stick.grasp_yaw;
    varied.tolerances.stick.grasp_pitch = p.stick.grasp_pitch;
    for seed in [1, 2] {
        let in_hand = |config: &SimConfig| {
            let cell = SimCell::new(config.clone(), seed).expect("valid");
            grasp_both(&mut Fingerprint::new(), &cell);
            let get = |id, side| cell.actual_tool_pose(side).inverse() * cell.object_pose(id);
            (
                get(ObjectId::Pin, Side::Left),
                get(ObjectId::Stick, Side::Right),
                cell.scene(),
            )
        };
        let (pin0, stick0, _) = in_hand(&SimConfig::paper());
        let (pin1, stick1, scene) = in_hand(&varied);
        for (name, a, b, offset) in [
            ("pin", pin0, pin1, scene.pin_grasp),
            ("stick", stick0, stick1, scene.stick_grasp),
        ] {
            assert!(offset.yaw != 0.0 && offset.tilt != 0.0);
            let expected = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), offset.yaw)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), offset.tilt);
            let turn = b.rotation * a.rotation.inverse();
            assert!(
                turn.angle_to(&expected) < 1e-9,
                "{name}: {turn:?} vs {expected:?}"
            );
        }
    }
}

/// The contact model sees the tilted pin: lowered to where the square pin stays 0.3 mm above
/// the table, a pin tilted by more than 0.04 rad in the hand presses one end into it.
#[test]
fn the_contact_model_sees_a_tilted_pin() {
    let mut tilted = SimConfig::paper();
    tilted.tolerances.pin.grasp_tilt = TolerancesConfig::paper().pin.grasp_tilt;
    let seed = (0..)
        .find(|&s| Scene::draw(&tilted, s).pin_grasp.tilt.abs() > 0.04)
        .expect("a seed with a large tilt");
    let lowered = |config: &SimConfig| {
        let cell = SimCell::new(config.clone(), seed).expect("valid");
        let mut fp = Fingerprint::new();
        let pin = cell.object_pose(ObjectId::Pin) * nalgebra::Point3::new(0.0, 0.0, 0.015);
        let up = Vector3::new(0.0, 0.0, 0.05);
        move_to(
            &mut fp,
            &cell,
            Side::Left,
            &tool_at(&cell, Side::Left, pin.coords + up),
            0.25,
        );
        move_to(
            &mut fp,
            &cell,
            Side::Left,
            &tool_at(&cell, Side::Left, pin.coords),
            0.05,
        );
        close(&mut fp, &cell, Side::Left);
        move_to(
            &mut fp,
            &cell,
            Side::Left,
            &tool_at(&cell, Side::Left, pin.coords + up),
            0.1,
        );
        let low = pin.coords + Vector3::new(0.0, 0.0, 0.0003);
        move_to(
            &mut fp,
            &cell,
            Side::Left,
            &tool_at(&cell, Side::Left, low),
            0.01,
        );
        fp.run(&cell, 100);
        // The lowest point of its axis (the square pin's is 4.3 mm up: its side 0.3 mm).
        let lowest_axis = (0..=10)
            .map(|k| {
                (cell.object_pose(ObjectId::Pin)
                    * nalgebra::Point3::new(0.0, 0.0, 0.003 * k as f64))
                .z
            })
            .fold(f64::INFINITY, f64::min);
        (cell.contact_force(Side::Left).z, lowest_axis)
    };
    let (square_force, square_low) = lowered(&SimConfig::paper());
    let (tilted_force, tilted_low) = lowered(&tilted);
    assert!(
        square_force.abs() < 1e-9,
        "the square pin touches: {square_force} N"
    );
    assert!(
        tilted_force > 2.0,
        "the tilted pin's end is not pushed up: {tilted_force} N"
    );
    assert!(
        tilted_low < square_low - 0.0003,
        "{tilted_low} vs {square_low}"
    );
}
