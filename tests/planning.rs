//! Planning in the tree: the pin insertion on `trees/cells/cluttered.yaml`, whose wall blocks
//! the straight line that carries the pin to the stick. With `plan: auto` the host plans around
//! it and the pin goes in; with `plan: never` the host refuses the move and the task fails with
//! nothing touched. Either way every state the arms passed through, read from the simulator
//! every millisecond, is checked against the wall by a collision model built here, not by the
//! host's guard.

use arm_collision::{CellCollisionModel, FixedObject, HeldPart, PartShape, Scope};
use bt_core::{Recorder, Status, Value};
use bt_host::{RunConfig, World};
use cell_assembly::CellFile;
use driver_api::{Arm, JointVector, Pose};
use driver_sim::{ObjectId, Side, SimCell};
use std::path::PathBuf;
use std::time::Duration;
use workspace_tests::{event_line, standard_registry};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The world of a built cell, recording both arms' joints after every advance.
struct Recording {
    inner: Box<dyn World>,
    sim: SimCell,
    states: Vec<[JointVector; 2]>,
}

impl World for Recording {
    fn now(&self) -> Duration {
        self.inner.now()
    }
    fn advance(&mut self, dt: Duration) {
        self.inner.advance(dt);
        let q = |side| {
            self.sim
                .arm(side)
                .joint_state()
                .expect("a simulated arm reports its joints")
                .positions
        };
        self.states.push([q(Side::Left), q(Side::Right)]);
    }
}

struct Outcome {
    status: Status,
    log: Vec<String>,
    sim: SimCell,
    states: Vec<[JointVector; 2]>,
}

fn run(cell: &str, seed: u64, plan: &str) -> Outcome {
    let file = CellFile::load(&root().join("trees/cells").join(cell)).expect("cell file");
    let built = file.build(seed).expect("cell");
    let sim = built.sim.clone().expect("a simulated cell");
    let registry = standard_registry(&built.shared);
    let mut loaded = bt_yaml::load_file(&root().join("trees/pin_insertion.yaml"), &registry)
        .unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    loaded
        .tree
        .blackboard_mut()
        .set_root("plan", Value::string(plan))
        .expect("the tree takes plan");
    let mut world = Recording {
        inner: built.world,
        sim: sim.clone(),
        states: Vec::new(),
    };
    let mut rec = Recorder::default();
    let cfg = RunConfig {
        control_period: Duration::from_millis(1),
        tick_period: Duration::from_millis(10),
        max_ticks: Some(20_000),
        max_time: None,
        ..RunConfig::default()
    };
    let out = bt_host::run(&mut loaded.tree, &built.shared, &mut world, &cfg, &mut rec);
    Outcome {
        status: out.status,
        log: rec.events.iter().map(event_line).collect(),
        sim,
        states: world.states,
    }
}

/// The paper's arms, the wall of `cluttered.yaml` and the parts the grippers carry: this
/// test's own model of the cell, to judge the run by.
fn judge() -> [CellCollisionModel; 4] {
    let mut base = CellCollisionModel::paper();
    base.add_obstacle(FixedObject::aabb(
        "wall",
        [0.20, 0.30, 0.0],
        [0.55, 0.36, 0.14],
    ))
    .expect("wall");
    let tcp = Pose::translation(0.0, 0.0, 0.183);
    let parts = [
        HeldPart {
            name: "pin".into(),
            shape: PartShape::Box {
                size: [0.062, 0.010, 0.010],
            },
            in_flange: tcp,
        },
        HeldPart {
            name: "stick".into(),
            shape: PartShape::Box {
                size: [0.280, 0.060, 0.030],
            },
            in_flange: tcp,
        },
    ];
    std::array::from_fn(|bits| {
        let mut m = base.clone();
        for (arm, part) in parts.iter().enumerate() {
            if bits & (1 << arm) != 0 {
                m.set_held_part(arm, Some(part.clone())).expect("part");
            }
        }
        m
    })
}

/// Every recorded state clear of the wall (links, tools and held parts; the held parts
/// counted as held all along, the conservative choice), and how close the arms came.
fn assert_clear_of_the_wall(states: &[[JointVector; 2]]) {
    let models = judge();
    let zero = JointVector::zeros();
    for (k, [l, r]) in states.iter().enumerate() {
        for (arm, q) in [(0, l), (1, r)] {
            if let Some(c) = models[3]
                .arm_collision_swept(arm, q, &zero, &[], Scope::EnvironmentOnly)
                .expect("query")
                && matches!(c.b, arm_collision::Where::Obstacle(_))
            {
                panic!("at {} ms arm {arm} hit the wall: {c:?}", k + 1);
            }
        }
    }
}

#[test]
fn the_wall_is_planned_around_and_the_pin_goes_in() {
    let out = run("cluttered.yaml", 1, "auto");
    assert_eq!(
        out.status,
        Status::Success,
        "{:#?}",
        out.log.iter().rev().take(20).collect::<Vec<_>>()
    );
    let planned: Vec<_> = out.log.iter().filter(|l| l.contains("planned:")).collect();
    assert_eq!(planned.len(), 1, "one move planned: {planned:#?}");
    assert!(planned[0].contains("move_above_stick"), "{planned:?}");
    // The simulator's truth, not the tree's verdict.
    let hole = out.sim.hole_position(1).expect("middle hole");
    let tip = out.sim.pin_tip();
    assert!(((tip.x - hole.x).powi(2) + (tip.y - hole.y).powi(2)).sqrt() < 0.0005);
    assert!(tip.z < hole.z - 0.010, "tip {tip:?}, hole {hole:?}");
    assert_eq!(out.sim.holder(ObjectId::Pin), None, "released");
    assert_clear_of_the_wall(&out.states);
}

#[test]
fn with_plan_never_the_blocked_move_is_refused_and_nothing_touches_the_wall() {
    let out = run("cluttered.yaml", 1, "never");
    assert_eq!(out.status, Status::Failure);
    let refusal = out
        .log
        .iter()
        .find(|l| l.contains("straight motion to the target collides"))
        .expect("the refusal is logged");
    assert!(
        refusal.contains("move_above_stick") && refusal.contains("`wall`"),
        "{refusal}"
    );
    assert_clear_of_the_wall(&out.states);
    // The arm stopped where it was asked to wait: the pin still in the hand, above the table.
    assert!(out.sim.holder(ObjectId::Pin).is_some());
}

#[test]
fn planned_moves_keep_the_paper_task_whole() {
    // Every Approach planned (and time-optimal): the task still succeeds by the truth.
    let out = run("paper_sim.yaml", 2, "always");
    assert_eq!(
        out.status,
        Status::Success,
        "{:#?}",
        out.log.iter().rev().take(20).collect::<Vec<_>>()
    );
    let planned = out.log.iter().filter(|l| l.contains("planned:")).count();
    assert!(planned >= 10, "{planned} planned moves");
    let hole = out.sim.hole_position(1).expect("middle hole");
    assert!(out.sim.pin_tip().z < hole.z - 0.010);
}
