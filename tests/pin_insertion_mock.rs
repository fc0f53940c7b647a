//! `trees/pin_insertion.yaml` with the real primitives against the *mocks*, scripted like the
//! paper's cell: a table, a lying pin and the stick with its three holes, where `SimConfig::paper`
//! puts them, seen by the tracker with a fixed perception error.
//!
//! The mocks have no physics. A watcher (`MockCell::every_step`) plays the world instead: the
//! fingers catch the pin or the stick when they close around it, held objects follow the tool,
//! the tracker reports each object where it is (plus the error), and the left wrist sensor feels
//! a spring wherever the probe (the fingertips, or the held pin's lower end face, a disc) is
//! below the surface under it: the table, the stick's top face, or a hole's bottom; the right
//! one feels its open fingertips on the table beside the stick. The holes
//! capture the pin when its axis is within 1 mm of theirs (a chamfer the real stick does not
//! have: a point-perfect mock arm needs no search tolerance to be tested here; the simulator's
//! tests check the real 0.5 mm behaviour).

use bt_core::{Recorder, Registry, Status};
use bt_host::{PluginSet, RunConfig, SharedCell, Workspace};
use driver_api::{ObjectDetection, Pose, Wrench, pose_from_xyz_rpy};
use driver_mock::{ArmCommand, MockCell, Side, WrenchScript};
use driver_sim::SimConfig;
use nalgebra::{Point3, Vector3};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use workspace_tests::event_line;

/// Contact stiffness of the scripted surfaces (N/m): the sensor and fingers' series compliance.
const STIFFNESS: f64 = 2.0e4;
/// A hole captures the pin when the axes are this close (m).
const CAPTURE: f64 = 0.001;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Holder {
    Free,
    Held(Side, Pose),
}

/// The scripted world: where the pin and the stick are, and who holds them.
struct World {
    pin: Pose,
    pin_holder: Holder,
    stick: Pose,
    stick_holder: Holder,
    /// Drop the pin as soon as it is carried over the stick (the "lost pin" script).
    lose_pin_over_stick: bool,
    pin_lost: bool,
}

struct Geometry {
    pin_radius: f64,
    pin_length: f64,
    stick_size: [f64; 3],
    holes: Vec<[f64; 2]>,
    hole_depth: f64,
}

fn geometry() -> Geometry {
    let c = SimConfig::paper();
    Geometry {
        pin_radius: c.pin.radius,
        pin_length: c.pin.length,
        stick_size: c.stick.size,
        holes: c.stick.holes.iter().map(|h| [h.x, h.y]).collect(),
        hole_depth: c.stick.hole_depth,
    }
}

fn tool_world(mock: &MockCell, side: Side) -> Pose {
    MockCell::base_pose(side) * mock.arm(side).current_pose()
}

/// How far the fingertips sit behind (above) the tool point at `width`: 0 closed, 13.9 mm open.
fn tips_behind(width: f64) -> f64 {
    let f = ((width - 0.025) / 0.06).clamp(0.0, 1.0);
    0.0139 * f * f
}

impl World {
    fn pose_of(&self, holder: Holder, rest: Pose, mock: &MockCell) -> Pose {
        match holder {
            Holder::Free => rest,
            Holder::Held(side, in_tool) => tool_world(mock, side) * in_tool,
        }
    }

    fn pin_now(&self, mock: &MockCell) -> Pose {
        self.pose_of(self.pin_holder, self.pin, mock)
    }

    fn stick_now(&self, mock: &MockCell) -> Pose {
        self.pose_of(self.stick_holder, self.stick, mock)
    }

    /// Catches, carries and releases the objects, and tells the tracker where they are.
    fn step(&mut self, mock: &MockCell, g: &Geometry, error: &Pose) {
        let pin = self.pin_now(mock);
        let stick = self.stick_now(mock);
        // Left fingers and the pin: the pin is between the pads if its centre is within 12 mm
        // of the tool point across the fingers and the tips are level with it.
        let left = tool_world(mock, Side::Left);
        let pin_centre = pin * Point3::new(0.0, 0.0, g.pin_length / 2.0);
        let rel = left.inverse_transform_point(&pin_centre);
        let straddles = rel.x.abs() < 0.012 && rel.y.abs() < 0.02 && rel.z.abs() < 0.015;
        let lg = mock.gripper(Side::Left);
        match self.pin_holder {
            Holder::Free => {
                lg.set_object_width(straddles.then_some(2.0 * g.pin_radius));
                let s = mock
                    .boxed_gripper(Side::Left)
                    .state()
                    .expect("mock gripper");
                if straddles && s.object == ObjectDetection::ContactWhileClosing {
                    self.pin_holder = Holder::Held(Side::Left, left.inverse() * pin);
                }
            }
            Holder::Held(..) => {
                let over_stick = {
                    let p = stick.inverse_transform_point(&pin_centre);
                    p.x.abs() < g.stick_size[0] / 2.0 && p.y.abs() < g.stick_size[1] / 2.0
                };
                if self.lose_pin_over_stick && over_stick && !self.pin_lost {
                    // The pin slips out of the fingers: it falls onto the stick.
                    self.pin_lost = true;
                    self.pin = pin_on(&stick, &pin, g);
                    self.pin_holder = Holder::Free;
                    lg.set_object_width(None);
                } else if lg.current_width() > 2.0 * g.pin_radius + 0.003 {
                    // Released: the pin stays where the hand left it (in the hole, or on a face).
                    self.pin = pin;
                    self.pin_holder = Holder::Free;
                    lg.set_object_width(None);
                }
            }
        }
        // Right fingers and the stick (grasped across its 50 mm width).
        let right = tool_world(mock, Side::Right);
        let rel = right.inverse_transform_point(&Point3::from(stick.translation.vector));
        let straddles = rel.x.abs() < 0.01 && rel.y.abs() < 0.12 && rel.z.abs() < 0.02;
        let rg = mock.gripper(Side::Right);
        match self.stick_holder {
            Holder::Free => {
                rg.set_object_width(straddles.then_some(g.stick_size[1]));
                let s = mock
                    .boxed_gripper(Side::Right)
                    .state()
                    .expect("mock gripper");
                if straddles && s.object == ObjectDetection::ContactWhileClosing {
                    self.stick_holder = Holder::Held(Side::Right, right.inverse() * stick);
                }
            }
            Holder::Held(..) => {
                if rg.current_width() > g.stick_size[1] + 0.003 {
                    self.stick = stick;
                    self.stick_holder = Holder::Free;
                    rg.set_object_width(None);
                }
            }
        }
        let tracker = mock.tracker();
        tracker.set_body("pin", self.pin_now(mock) * error);
        tracker.set_body("stick", self.stick_now(mock) * error);
    }

    /// The height of the surface under a disc of radius `r` centred at `p` (world), and whether
    /// a hole captures it. The table is z = 0.
    fn surface_under(&self, mock: &MockCell, g: &Geometry, p: &Point3<f64>, r: f64) -> f64 {
        let stick = self.stick_now(mock);
        let s = stick.inverse_transform_point(p);
        let (hx, hy) = (g.stick_size[0] / 2.0, g.stick_size[1] / 2.0);
        let top = stick.translation.vector.z + g.stick_size[2] / 2.0;
        if s.x.abs() > hx + r || s.y.abs() > hy + r || p.z < top - g.stick_size[2] - 0.001 {
            return 0.0;
        }
        let captured = g
            .holes
            .iter()
            .any(|h| ((s.x - h[0]).powi(2) + (s.y - h[1]).powi(2)).sqrt() < CAPTURE);
        if captured && r > 0.0 {
            top - g.hole_depth
        } else {
            top
        }
    }

    /// The wrench the left sensor reads: the probe pressed into the surface under it.
    fn left_wrench(&self, mock: &MockCell, g: &Geometry) -> Wrench {
        let tool = tool_world(mock, Side::Left);
        let (probe, r) = match self.pin_holder {
            Holder::Held(Side::Left, _) => {
                let pin = self.pin_now(mock);
                let ends = [
                    pin * Point3::origin(),
                    pin * Point3::new(0.0, 0.0, g.pin_length),
                ];
                let low = if ends[0].z < ends[1].z {
                    ends[0]
                } else {
                    ends[1]
                };
                (low, g.pin_radius)
            }
            _ => {
                let w = mock.gripper(Side::Left).current_width();
                (tool * Point3::new(0.0, 0.0, -tips_behind(w)), 0.0)
            }
        };
        let depth = self.surface_under(mock, g, &probe, r) - probe.z;
        if depth <= 0.0 {
            return Wrench::ZERO;
        }
        let f_world = Vector3::new(0.0, 0.0, STIFFNESS * depth);
        Wrench::new(tool.rotation.inverse() * f_world, Vector3::zeros())
    }
}

impl World {
    /// The wrench the right sensor reads: its open fingertips pressed into the table beside the
    /// stick (they straddle it, so only the table is under them).
    fn right_wrench(&self, mock: &MockCell) -> Wrench {
        if matches!(self.stick_holder, Holder::Held(Side::Right, _)) {
            return Wrench::ZERO;
        }
        let tool = tool_world(mock, Side::Right);
        let w = mock.gripper(Side::Right).current_width();
        let tips = tool * Point3::new(0.0, 0.0, -tips_behind(w));
        let depth = -tips.z;
        if depth <= 0.0 {
            return Wrench::ZERO;
        }
        let f_world = Vector3::new(0.0, 0.0, STIFFNESS * depth);
        Wrench::new(tool.rotation.inverse() * f_world, Vector3::zeros())
    }
}

/// Where a dropped pin comes to rest on the stick's top face.
fn pin_on(stick: &Pose, pin: &Pose, g: &Geometry) -> Pose {
    let top = stick.translation.vector.z + g.stick_size[2] / 2.0;
    let mut p = *pin;
    p.translation.vector.z = top + g.pin_radius;
    p
}

/// The paper's cell as mocks, with the scripted world; `lose_pin` drops the pin over the stick.
fn scripted_cell(lose_pin: bool) -> (MockCell, Arc<Mutex<World>>) {
    let c = SimConfig::paper();
    let mock = MockCell::new();
    let g = geometry();
    let world = Arc::new(Mutex::new(World {
        pin: c.pin.pose.pose(),
        pin_holder: Holder::Free,
        stick: c.stick.pose.pose(),
        stick_holder: Holder::Free,
        lose_pin_over_stick: lose_pin,
        pin_lost: false,
    }));
    // The tracker's error, fixed for the run: 2 mm, -1.5 mm, 1 mm and 0.02 rad of yaw.
    let error = pose_from_xyz_rpy([0.002, -0.0015, 0.001], [0.0, 0.0, 0.02]);
    {
        let w = world.clone();
        let g = geometry();
        mock.every_step(move |m| w.lock().expect("world").step(m, &g, &error));
    }
    {
        let w = world.clone();
        let m = mock.clone();
        mock.ft(Side::Left)
            .set_script(WrenchScript::Custom(Box::new(move |_| {
                w.lock().expect("world").left_wrench(&m, &g)
            })));
    }
    {
        let w = world.clone();
        let m = mock.clone();
        mock.ft(Side::Right)
            .set_script(WrenchScript::Custom(Box::new(move |_| {
                w.lock().expect("world").right_wrench(&m)
            })));
    }
    mock.advance(Duration::from_millis(1));
    (mock, world)
}

fn registry(cell: &SharedCell) -> Registry {
    let mut set = PluginSet::default();
    for (table, name) in primitives_standard::tables() {
        set.add_static(table, name).expect("add");
    }
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, Some(cell.clone()))
        .expect("register");
    registry
}

struct Outcome {
    status: Status,
    time: Duration,
    errors: Vec<String>,
}

fn run(mock: &MockCell) -> Outcome {
    let mut cell = cell_assembly::cell_from_mock(mock);
    // The arms' reach in their base frames, with room below the table top for the fingertips
    // pressed onto it (the simulator's box, moved into each base frame).
    for role in ["left", "right"] {
        cell.set_workspace(
            role,
            Workspace {
                min: Vector3::new(-0.3, -1.6, -0.02),
                max: Vector3::new(1.0, 1.6, 1.2),
            },
        )
        .expect("arm");
    }
    let shared: SharedCell = Arc::new(Mutex::new(cell));
    let registry = registry(&shared);
    let tree = Path::new(env!("CARGO_MANIFEST_DIR")).join("../trees/pin_insertion.yaml");
    let mut loaded =
        bt_yaml::load_file(&tree, &registry).unwrap_or_else(|d| panic!("{}", bt_yaml::render(&d)));
    let mut rec = Recorder::default();
    let cfg = RunConfig {
        max_ticks: Some(20_000),
        ..RunConfig::default()
    };
    let mut world = mock.clone();
    let out = bt_host::run(&mut loaded.tree, &shared, &mut world, &cfg, &mut rec);
    let errors = rec
        .events
        .iter()
        .map(event_line)
        .filter(|l| l.starts_with("log ") && l.contains(" error: "))
        .collect();
    Outcome {
        status: out.status,
        time: out.time,
        errors,
    }
}

#[test]
fn the_pin_insertion_tree_succeeds_on_mocks_scripted_like_the_paper() {
    let (mock, world) = scripted_cell(false);
    let out = run(&mock);
    assert_eq!(out.status, Status::Success, "errors: {:#?}", out.errors);
    assert!(out.time < Duration::from_secs(83), "{:?}", out.time);
    let w = world.lock().expect("world");
    let g = geometry();
    // The pin was released in the middle hole, 12 mm down.
    assert_eq!(w.pin_holder, Holder::Free);
    let stick = w.stick_now(&mock);
    let tip_low = {
        let ends = [
            w.pin * Point3::origin(),
            w.pin * Point3::new(0.0, 0.0, g.pin_length),
        ];
        if ends[0].z < ends[1].z {
            ends[0]
        } else {
            ends[1]
        }
    };
    let in_stick = stick.inverse_transform_point(&tip_low);
    let top = g.stick_size[2] / 2.0;
    assert!(
        in_stick.x.abs() < CAPTURE && in_stick.y.abs() < CAPTURE,
        "{in_stick:?}"
    );
    assert!(in_stick.z < top - 0.010, "the pin went in: {in_stick:?}");
    // The right hand still holds the stick where it put it.
    assert!(matches!(w.stick_holder, Holder::Held(Side::Right, _)));
}

#[test]
fn losing_the_pin_fails_with_a_clear_reason_and_leaves_the_arm_safe() {
    let (mock, world) = scripted_cell(true);
    let out = run(&mock);
    assert_eq!(out.status, Status::Failure);
    assert!(
        world.lock().expect("world").pin_lost,
        "the script dropped the pin"
    );
    assert!(
        out.errors
            .iter()
            .any(|e| e.contains("gripper `left` no longer holds an object")),
        "{:#?}",
        out.errors
    );
    // The running primitive was halted: its last command stopped the arm, and nothing moved it
    // afterwards.
    let last = mock.arm(Side::Left).last_command().expect("commands");
    assert!(matches!(last.command, ArmCommand::Stop), "{last:?}");
}
