//! The paper's pin insertion end to end on the simulated cell: `trees/pin_insertion.yaml` with the
//! standard primitives, registered the way `bt-run` registers them.
//!
//! Each full run is ~35 s of simulated time; in a debug build that is a few seconds of wall
//! time, so the default set keeps to a handful of runs. `--ignored` has the heavier ones.

use bt_core::{RecordedKind, Recorder, Registry, Status, Value};
use bt_host::{PluginSet, RunConfig, SafetyLimits, SharedCell, World};
use driver_sim::Side;
use driver_sim::{ObjectId, SimCell, SimConfig};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use workspace_tests::event_line;

fn trees() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../trees")
}

fn test_trees() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("trees")
}

/// The standard primitives, linked in through the C ABI as in `bt-run`.
fn registry(cell: &SharedCell) -> Registry {
    let mut set = bt_host::PluginSearch::only(&[]).load().expect("empty set");
    add_standard(&mut set);
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, Some(cell.clone()))
        .expect("register");
    registry
}

fn add_standard(set: &mut PluginSet) {
    for (table, name) in primitives_standard::tables() {
        set.add_static(table, name).expect("add");
    }
}

/// The simulator as the run's world; with `PROBE_MS` set it prints the ground truth.
struct Probe {
    sim: SimCell,
    every: Option<u64>,
    from: f64,
}

impl World for Probe {
    fn now(&self) -> Duration {
        World::now(&self.sim)
    }
    fn advance(&mut self, dt: Duration) {
        World::advance(&mut self.sim, dt);
        let now = World::now(&self.sim);
        if let Some(ms) = self.every
            && now.as_secs_f64() >= self.from
            && (now.as_millis() as u64).is_multiple_of(ms)
        {
            {
                let pin = self.sim.object_pose(ObjectId::Pin);
                let stick = self.sim.object_pose(ObjectId::Stick);
                let a = pin.rotation * nalgebra::Vector3::z();
                let h = stick.rotation * nalgebra::Vector3::z();
                let tool = self.sim.actual_tool_pose(Side::Left).rotation;
                let (r, p, y) = tool.euler_angles();
                println!(
                    "   pin axis {:.4} {:.4} {:.4} hole axis {:.4} {:.4} {:.4} angle {:.4} tool rpy {:.4} {:.4} {:.4} tip {:?}",
                    a.x,
                    a.y,
                    a.z,
                    h.x,
                    h.y,
                    h.z,
                    a.angle(&h).min(std::f64::consts::PI - a.angle(&h)),
                    r,
                    p,
                    y,
                    self.sim.pin_tip()
                );
            }
            for side in [Side::Left, Side::Right] {
                let w = self.sim.true_wrench(side);
                let p = self.sim.actual_tool_pose(side).translation.vector;
                println!(
                    "{:8.3} {side:?} F {:7.2} {:7.2} {:7.2} T {:6.3} {:6.3} {:6.3} tool {:.4} {:.4} {:.4}",
                    now.as_secs_f64(),
                    w.force.x,
                    w.force.y,
                    w.force.z,
                    w.torque.x,
                    w.torque.y,
                    w.torque.z,
                    p.x,
                    p.y,
                    p.z
                );
            }
        }
    }
}

/// One run's result: outcome, the event log as text, and the simulator for ground truth.
struct Trial {
    status: Status,
    time: Duration,
    /// When the insertion began: both parts in the hands, the stick in place.
    insertion_started: Option<Duration>,
    log: Vec<String>,
    errors: Vec<String>,
    sim: SimCell,
}

/// Runs `tree` (a file under `trees/`) on a simulated cell built from `config` and `seed`, with
/// `sets` applied to the root blackboard (like `bt-run --set`).
fn run_with(tree: &Path, config: SimConfig, seed: u64, sets: &[(&str, Value)]) -> Trial {
    let sim = SimCell::new(config, seed).expect("sim config");
    let mut cell = cell_assembly::cell_from_sim(&sim);
    // The paper cell file's limits (trees/cells/paper_sim.yaml).
    cell.set_limits(SafetyLimits {
        max_force: 30.0,
        max_torque: 2.0,
    });
    let shared: SharedCell = Arc::new(Mutex::new(cell));
    let registry = registry(&shared);
    let mut loaded =
        bt_yaml::load_file(tree, &registry).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    for (k, v) in sets {
        let bb = loaded.tree.blackboard_mut();
        bb.set_root(k, v.clone()).expect("set");
    }
    let mut rec = Recorder::default();
    let mut world = Probe {
        sim: sim.clone(),
        every: std::env::var("PROBE_MS").ok().and_then(|s| s.parse().ok()),
        from: std::env::var("PROBE_FROM")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(0.0),
    };
    let cfg = RunConfig {
        control_period: Duration::from_millis(1),
        tick_period: Duration::from_millis(10),
        max_ticks: Some(20_000),
        max_time: None,
        ..RunConfig::default()
    };
    let out = bt_host::run(&mut loaded.tree, &shared, &mut world, &cfg, &mut rec);
    let log: Vec<String> = rec.events.iter().map(event_line).collect();
    let insertion_started = rec
        .events
        .iter()
        .find(|e| {
            e.path == "pin_insertion/compliant_insertion"
                && matches!(
                    e.kind,
                    RecordedKind::Status {
                        to: Status::Running,
                        ..
                    }
                )
        })
        .map(|e| e.time);
    let errors = log
        .iter()
        .filter(|l| l.starts_with("log ") && l.contains(" error: "))
        .cloned()
        .collect();
    Trial {
        status: out.status,
        time: World::now(&world),
        insertion_started,
        log,
        errors,
        sim,
    }
}

fn run(seed: u64) -> Trial {
    run_with(
        &trees().join("pin_insertion.yaml"),
        SimConfig::paper(),
        seed,
        &[],
    )
}

/// The pin is in the middle hole: its tip below the top face, its axis on the hole's; released
/// unless `held`.
fn assert_inserted(t: &Trial, held: bool) {
    let hole = t.sim.hole_position(1).expect("middle hole");
    let tip = t.sim.pin_tip();
    let lateral = ((tip.x - hole.x).powi(2) + (tip.y - hole.y).powi(2)).sqrt();
    assert!(lateral < 0.0005, "pin tip {tip:?} vs hole {hole:?}");
    assert!(
        tip.z < hole.z - 0.010,
        "pin tip {tip:?} only at hole mouth {hole:?}"
    );
    if !held {
        assert_eq!(t.sim.holder(ObjectId::Pin), None, "released");
    }
}

/// The paper's perception error (the default cell): several seeds succeed, within the time.
#[test]
fn fixed_seeds_succeed_on_the_paper_cell() {
    for seed in [1, 2, 3] {
        let t = run(seed);
        assert_eq!(t.status, Status::Success, "seed {seed}: {:?}", t.errors);
        assert_inserted(&t, false);
        assert!(
            t.time < Duration::from_secs(83),
            "seed {seed}: {:?}",
            t.time
        );
    }
}

/// Both arms at once (`coordinated: true`, the paper's future work): same result, the parts in
/// place sooner. (The whole task's time also depends on how long the hole search takes, which
/// differs between the two runs as any contact does.)
#[test]
fn coordinated_arms_insert_the_pin_sooner() {
    let one_after = run(1);
    assert_eq!(one_after.status, Status::Success, "{:?}", one_after.errors);
    let both = run_with(
        &trees().join("pin_insertion.yaml"),
        SimConfig::paper(),
        1,
        &[("coordinated", Value::Bool(true))],
    );
    assert_eq!(both.status, Status::Success, "{:?}", both.errors);
    assert_inserted(&both, false);
    let (both_ready, one_ready) = (
        both.insertion_started.expect("the insertion started"),
        one_after.insertion_started.expect("the insertion started"),
    );
    assert!(
        both_ready + Duration::from_secs(3) < one_ready,
        "coordinated: the insertion starts at {both_ready:?}, one after the other at {one_ready:?}"
    );
}

/// Same seed, same events (ticks, status changes, every log line with its numbers), byte for
/// byte.
#[test]
fn same_seed_gives_byte_identical_event_logs() {
    let a = run(7).log.join("\n");
    let b = run(7).log.join("\n");
    assert!(a.len() > 10_000, "a real log: {} bytes", a.len());
    assert!(a == b, "event logs differ");
}

/// The paper cell with a perfect tracker (no error, no jitter).
fn perfect_tracker() -> SimConfig {
    let mut c = SimConfig::paper();
    c.tracker.position_error_max = 0.0;
    c.tracker.orientation_error_max = 0.0;
    c.tracker.position_jitter = 0.0;
    c.tracker.orientation_jitter = 0.0;
    c
}

/// Direct insertion (no exploration) aimed `error` off the hole along the stick's axis: the
/// paper's "plain insertion fails above 0.5 mm". The tracker is perfect and the aim is moved by
/// exactly `error`, so the pin lands that far from the hole.
fn direct(error: f64) -> Trial {
    let sim = perfect_tracker();
    let aim = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(error, -0.0041, 0.055),
        nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
    );
    run_with(
        &test_trees().join("direct_insert.yaml"),
        sim,
        1,
        &[("aim", Value::Pose(aim))],
    )
}

#[test]
fn direct_insertion_succeeds_at_0_2_mm() {
    let t = direct(0.0002);
    assert_eq!(t.status, Status::Success, "{:?}", t.errors);
    assert_inserted(&t, true);
}

#[test]
fn direct_insertion_fails_at_1_mm() {
    let t = direct(0.001);
    assert_eq!(t.status, Status::Failure, "1 mm should jam");
    assert!(
        t.errors.iter().any(|e| e.contains("jammed")),
        "{:?}",
        t.errors
    );
    let tip = t.sim.pin_tip();
    let hole = t.sim.hole_position(1).unwrap();
    assert!(
        tip.z > hole.z - 0.002,
        "the pin stays on the surface: {tip:?}"
    );
}

/// A grasp that misses (the pregrasp shifted 25 mm along the pin's axis, past its end) fails
/// with the grasp's reason.
#[test]
fn a_missed_grasp_fails_with_a_clear_reason() {
    let t = run_with(
        &test_trees().join("missed_grasp.yaml"),
        SimConfig::paper(),
        1,
        &[],
    );
    assert_eq!(t.status, Status::Failure);
    assert!(
        t.errors.iter().any(|e| e.contains("object not detected")),
        "{:?}",
        t.errors
    );
    assert_eq!(t.sim.holder(ObjectId::Pin), None);
}

/// Debug aid: `SEED=5 cargo test -p workspace-tests --test pin_insertion -- --ignored --nocapture probe`
/// prints the ground truth every 50 ms.
#[test]
#[ignore]
fn probe() {
    let seed = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let t = run(seed);
    for l in &t.log {
        if l.starts_with("log ") || l.contains("->success") || l.contains("->failure") {
            println!("{l}");
        }
    }
    println!("{:?} at {:?}", t.status, t.time);
    println!("pin tip {:?}", t.sim.pin_tip());
    println!("hole {:?}", t.sim.hole_position(1));
}

/// The paper cell with one group of tolerances at its `paper_varied` bound, the rest 0.
fn paper_with(set: impl Fn(&mut driver_sim::TolerancesConfig)) -> SimConfig {
    let mut c = SimConfig::paper();
    set(&mut c.tolerances);
    c
}

/// A pin held tilted and yawed by up to 0.05 rad: the insertion's couple about the tip turns
/// it into line (issue 9). The seeds are checked to draw a tilt the old tree jammed on.
#[test]
fn a_pin_held_tilted_is_inserted() {
    let config = paper_with(|t| {
        t.pin.grasp_tilt = 0.05;
        t.pin.grasp_yaw = 0.05;
    });
    for seed in [2, 3] {
        let scene = SimCell::new(config.clone(), seed).expect("cell").scene();
        let tilt = scene.pin_grasp.tilt.abs().max(scene.pin_grasp.yaw.abs());
        assert!(tilt > 0.02, "seed {seed} draws only {tilt} rad");
        let t = run_with(
            &trees().join("pin_insertion.yaml"),
            config.clone(),
            seed,
            &[],
        );
        assert_eq!(t.status, Status::Success, "seed {seed}: {:?}", t.errors);
        assert_inserted(&t, false);
    }
}

/// The middle hole drilled 0.5 mm off the stick's midline: the band search finds it.
#[test]
fn a_hole_off_the_midline_is_inserted() {
    let mut config = SimConfig::paper();
    config.stick.holes[1].y = 0.0005;
    for seed in [1, 2] {
        let t = run_with(
            &trees().join("pin_insertion.yaml"),
            config.clone(),
            seed,
            &[],
        );
        assert_eq!(t.status, Status::Success, "seed {seed}: {:?}", t.errors);
        assert_inserted(&t, false);
    }
}

/// ±8 mm of perception error on the varied scene: with the declared error the tree's windows
/// (approach heights, contact travel, where the edges are felt, the search's length) grow and
/// the task succeeds; with the paper's ±3 mm windows it fails. Seeds 1, 5 and 9 failed with
/// the ±3 mm windows in three different places (no hole in the search, the pin's approach
/// hitting the stick, the stick grasped on its top edge).
#[test]
fn the_search_windows_follow_the_declared_perception_error() {
    let mut config = SimConfig::paper_varied();
    config.tracker.position_error_max = 0.008;
    let tree = trees().join("pin_insertion.yaml");
    for seed in [1, 5, 9] {
        let t = run_with(
            &tree,
            config.clone(),
            seed,
            &[("perception_error", Value::Float(0.008))],
        );
        assert_eq!(t.status, Status::Success, "seed {seed}: {:?}", t.errors);
        assert_inserted(&t, false);
    }
    let t = run_with(
        &tree,
        config,
        1,
        &[("perception_error", Value::Float(0.003))],
    );
    assert_eq!(t.status, Status::Failure, "seed 1 with the ±3 mm windows");
    assert!(t.sim.pin_inserted().is_none());
}
