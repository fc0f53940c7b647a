//! The deterministic simulated bimanual cell of the paper (`driver-sim`).
//!
//! Two Denso VS060 arms 1.042 m apart, two Robotiq 2F-85 grippers, two ATI Gamma SI-32-2.5
//! sensors, an OptiTrack-like tracker, a table, a pin and a wooden stick with holes. Every
//! device implements its `driver-api` trait. Contact is a penalty model on parry point queries,
//! substepped for stability, with the series compliance of the sensor and fingers. The same
//! configuration and seed give bit-identical readings: the only randomness is one seeded
//! `ChaCha8Rng`, drawn in a fixed order inside [`SimCell::advance`], and nothing reads the wall
//! clock. See `docs/simulation.md` for the model, its parameters and its limits.
//!
//! ```
//! use driver_api::*;
//! use driver_sim::*;
//! use std::time::Duration;
//!
//! let cell = SimCell::new(SimConfig::paper(), 7)?;
//! let mut arm = cell.boxed_arm(Side::Left);
//! let mut target = arm.tool_pose()?;
//! target.translation.z -= 0.05;
//! let id = arm.move_cartesian(&target, &CartesianProfile::with_speed(&arm.limits(), 0.1))?;
//! cell.advance(Duration::from_secs(2));
//! assert_eq!(arm.status(id), CommandStatus::Done);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod arm;
mod config;
mod devices;
mod geometry;
mod materials;
mod overlay;
pub mod scenario;
mod scene;
mod world;

pub use config::*;
pub use devices::{SimArm, SimForceTorque, SimGripper, SimTracker};
pub use materials::{
    ContactPair, MAX_CONTACT_STIFFNESS, Material, MaterialConfig, MaterialsConfig, PairConfig,
    PairParams, PairsConfig,
};
pub use scene::{GraspOffset, PlacementOffset, Scene};
pub use world::ObjectId;

use driver_api::{
    Arm, Clock, ForceTorqueSensor, Gripper, Pose, PoseTracker, SharedClock, SimClock, Wrench,
};
use nalgebra::{Isometry3, Vector3};
use parry3d_f64::math::Pose as GPose;
use std::fmt;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;
use world::{Holder, World};

/// Which arm of the bimanual cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    pub(crate) fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

pub(crate) type Shared = Arc<Mutex<World>>;

pub(crate) fn lock(w: &Shared) -> MutexGuard<'_, World> {
    // A panic while holding the lock cannot leave the world half-stepped in a way a reader
    // could misuse more than a poisoned error would; keep serving.
    w.lock().unwrap_or_else(|p| p.into_inner())
}

fn to_iso(p: &GPose) -> Pose {
    Isometry3::from(*p)
}

/// The simulated cell. Cloning gives another handle to the same cell.
///
/// Device handles ([`SimCell::arm`], ...) share the cell's state; box one for a host and keep
/// the cell to step time and inspect the ground truth.
#[derive(Clone)]
pub struct SimCell {
    world: Shared,
    clock: SimClock,
}

impl fmt::Debug for SimCell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SimCell")
            .field("now", &self.clock.now())
            .finish_non_exhaustive()
    }
}

impl driver_api::World for SimCell {
    fn now(&self) -> Duration {
        SimCell::now(self)
    }

    fn advance(&mut self, dt: Duration) {
        SimCell::advance(self, dt);
    }
}

impl SimCell {
    /// Builds the cell at t = 0: arms at their home poses, grippers open, objects at their
    /// configured poses. Per-trial random figures are drawn from `seed` here: the sensor
    /// offsets and tracker errors, and the true scene within the configuration's tolerances
    /// ([`Scene`], each quantity from its own stream of the seed).
    pub fn new(config: SimConfig, seed: u64) -> Result<Self, ConfigError> {
        let w = World::new(config, seed)?;
        let clock = w.clock.clone();
        Ok(Self {
            world: Arc::new(Mutex::new(w)),
            clock,
        })
    }

    /// The paper's cell ([`SimConfig::paper`]).
    pub fn paper(seed: u64) -> Self {
        Self::new(SimConfig::paper(), seed).expect("the paper's configuration is valid")
    }

    /// The configuration the cell was built with (the nominal scene).
    pub fn config(&self) -> SimConfig {
        lock(&self.world).cfg.clone()
    }

    /// This seed's drawn deviations from the configured scene (all 0 without tolerances).
    pub fn scene(&self) -> Scene {
        lock(&self.world).scene.clone()
    }

    /// The true scene as a configuration: the configured one with the drawn dimensions, holes
    /// and placements (the grasp offsets act when an object is grasped).
    pub fn true_config(&self) -> SimConfig {
        lock(&self.world).truth.clone()
    }

    pub fn clock(&self) -> SimClock {
        self.clock.clone()
    }

    pub fn shared_clock(&self) -> SharedClock {
        self.clock.shared()
    }

    pub fn now(&self) -> Duration {
        self.clock.now()
    }

    /// Runs the simulation for `dt` (whole control periods; the clock reads exactly now + dt).
    pub fn advance(&self, dt: Duration) -> Duration {
        let t = self.clock.now() + dt;
        self.advance_to(t)
    }

    /// Alias of [`SimCell::advance`].
    pub fn step(&self, dt: Duration) -> Duration {
        self.advance(dt)
    }

    /// Runs the simulation until the clock reads `t` (never backwards).
    pub fn advance_to(&self, t: Duration) -> Duration {
        let mut w = lock(&self.world);
        w.advance_to(t.max(self.clock.now()));
        self.clock.now()
    }

    pub fn arm(&self, side: Side) -> SimArm {
        SimArm::new(self.world.clone(), side.index())
    }

    pub fn gripper(&self, side: Side) -> SimGripper {
        SimGripper::new(self.world.clone(), side.index())
    }

    pub fn ft(&self, side: Side) -> SimForceTorque {
        SimForceTorque::new(self.world.clone(), side.index())
    }

    pub fn tracker(&self) -> SimTracker {
        SimTracker::new(self.world.clone())
    }

    pub fn boxed_arm(&self, side: Side) -> Box<dyn Arm> {
        Box::new(self.arm(side))
    }

    pub fn boxed_gripper(&self, side: Side) -> Box<dyn Gripper> {
        Box::new(self.gripper(side))
    }

    pub fn boxed_ft(&self, side: Side) -> Box<dyn ForceTorqueSensor> {
        Box::new(self.ft(side))
    }

    pub fn boxed_tracker(&self) -> Box<dyn PoseTracker> {
        Box::new(self.tracker())
    }

    // ------------------------------------------------------------ ground truth and set-up

    /// Pose of an arm's base in the world.
    pub fn base_pose(&self, side: Side) -> Pose {
        lock(&self.world).arms[side.index()].base
    }

    /// The simulator's workspace box (world frame) as the axis-aligned box around its corners in
    /// `side`'s base frame: (min, max). A host cell and a cell file for the emulated cell state
    /// this box for the arm.
    pub fn workspace_in_base(&self, side: Side) -> (Vector3<f64>, Vector3<f64>) {
        let ws = self.config().workspace;
        box_in_frame(&self.base_pose(side), ws.min, ws.max)
    }

    /// True world pose of an object (the tracker adds its error to this).
    pub fn object_pose(&self, id: ObjectId) -> Pose {
        to_iso(&lock(&self.world).object_pose(id))
    }

    /// Which gripper holds `id`, if any.
    pub fn holder(&self, id: ObjectId) -> Option<Side> {
        match lock(&self.world).objects[id.index()].holder {
            Holder::Free => None,
            Holder::Held { side, .. } => Some(Side::BOTH[side]),
        }
    }

    /// Actual pose of the compliant tool body (fingertips' reference point, deflected by
    /// contact), in the world. The arm's `tool_pose()` is the nominal (commanded-joint) pose.
    pub fn actual_tool_pose(&self, side: Side) -> Pose {
        to_iso(&lock(&self.world).bodies[side.index()].pose())
    }

    /// Nominal tool pose (FK of the actual joints) in the world.
    pub fn nominal_tool_pose(&self, side: Side) -> Pose {
        let w = lock(&self.world);
        let a = &w.arms[side.index()];
        a.base * a.tool_pose()
    }

    /// Sensor frame in the arm's base frame (for gravity compensation and `tcp_in_sensor`).
    pub fn sensor_pose_in_base(&self, side: Side) -> Pose {
        let w = lock(&self.world);
        let a = &w.arms[side.index()];
        a.base.inverse() * to_iso(&w.sensor_pose(side.index()))
    }

    /// Tool point in the sensor frame (constant).
    pub fn tcp_in_sensor(&self) -> Pose {
        let w = lock(&self.world);
        let t = w.cfg.tool.transform();
        Isometry3::translation(0.0, 0.0, -w.cfg.ft.sensor_offset) * t
    }

    /// The true (noise-free, unclipped, offset-free) wrench on a sensor, sensor frame.
    pub fn true_wrench(&self, side: Side) -> Wrench {
        lock(&self.world).sensors[side.index()].truth
    }

    /// Total contact force on the compliant tool body (world frame), averaged over the last
    /// period.
    pub fn contact_force(&self, side: Side) -> Vector3<f64> {
        let f = lock(&self.world).bodies[side.index()].f_contact;
        Vector3::new(f.x, f.y, f.z)
    }

    /// The world point of the pin's end that points most downwards (its insertion tip).
    pub fn pin_tip(&self) -> Vector3<f64> {
        let w = lock(&self.world);
        let p = w.object_pose(ObjectId::Pin);
        let a = p.transform_point(parry3d_f64::math::Vector::ZERO);
        let b = p.transform_point(parry3d_f64::math::Vector::new(0.0, 0.0, w.pin.length));
        let t = if a.z <= b.z { a } else { b };
        Vector3::new(t.x, t.y, t.z)
    }

    /// World position of stick hole `i`'s mouth centre (top-face level), in the true scene.
    pub fn hole_position(&self, i: usize) -> Option<Vector3<f64>> {
        let w = lock(&self.world);
        let &(x, y) = w.stick.holes.get(i)?;
        let p = w
            .object_pose(ObjectId::Stick)
            .transform_point(parry3d_f64::math::Vector::new(x, y, w.stick.top()));
        Some(Vector3::new(p.x, p.y, p.z))
    }

    /// The ground truth of the paper's task: the hole the pin is inserted in, if any. Inserted
    /// means its tip is inside the hole's (true) diameter and at least 10 mm (or half the hole's
    /// depth, if less) below its mouth, and no gripper holds it.
    pub fn pin_inserted(&self) -> Option<usize> {
        if self.holder(ObjectId::Pin).is_some() {
            return None;
        }
        let truth = self.true_config();
        let (radius, depth) = (truth.stick.hole_diameter / 2.0, truth.stick.hole_depth);
        let tip = self.pin_tip();
        (0..truth.stick.holes.len()).find(|&i| {
            self.hole_position(i).is_some_and(|h| {
                let lateral = ((tip.x - h.x).powi(2) + (tip.y - h.y).powi(2)).sqrt();
                lateral < radius && tip.z < h.z - (depth / 2.0).min(0.010)
            })
        })
    }

    /// Puts `id` into `side`'s closed gripper at `in_tool` (pose of the object frame in the tool
    /// frame), as if it had been grasped there with `force`: a test and set-up shortcut. The
    /// fingers close on the object's width across the tool x axis. The pose is taken exactly:
    /// the scene's grasp offset is not applied.
    pub fn place_in_gripper(&self, side: Side, id: ObjectId, in_tool: &Pose, force: f64) {
        let mut w = lock(&self.world);
        let s = side.index();
        if let Some(old) = w.grippers[s].held {
            w.release(old);
        }
        if let Holder::Held { side: other, .. } = w.objects[id.index()].holder {
            w.grippers[other].held = None;
        }
        w.pending_grasp_turn[id.index()] = None;
        let in_body = GPose::from(*in_tool);
        let width = match id {
            ObjectId::Pin => 2.0 * w.pin.radius,
            ObjectId::Stick => 2.0 * w.stick.cuboid.half_extents.y,
        };
        w.objects[id.index()].holder = Holder::Held { side: s, in_body };
        let g = &mut w.grippers[s];
        g.width = width;
        g.target = width;
        g.moving = false;
        g.held = Some(id);
        g.force = force;
        g.object = driver_api::ObjectDetection::ContactWhileClosing;
        w.pad_contact[id.index()] = w.pad_contact_at(id, &in_body, s);
    }

    /// Moves a free object to `pose` (world). Ignored for a held object.
    pub fn set_object_pose(&self, id: ObjectId, pose: &Pose) {
        let mut w = lock(&self.world);
        if matches!(w.objects[id.index()].holder, Holder::Free) {
            w.objects[id.index()].pose = GPose::from(*pose);
        }
    }

    /// Clears an arm's protective stop (collision fault).
    pub fn clear_arm_fault(&self, side: Side) {
        lock(&self.world).arms[side.index()].fault = None;
    }

    /// The tracker's per-trial error of `id` (body frame): measured = true · error · jitter.
    pub fn tracker_error(&self, id: ObjectId) -> Pose {
        to_iso(&lock(&self.world).tracker_error[id.index()])
    }

    /// Physics substeps run so far (for cost measurements).
    pub fn substeps(&self) -> u64 {
        lock(&self.world).substeps
    }
}

/// The world-frame box `[min, max]` as the axis-aligned box around its eight corners in `frame`
/// (exact when `frame` is not rotated): (min, max).
pub fn box_in_frame(frame: &Pose, min: [f64; 3], max: [f64; 3]) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for i in 0..8 {
        let c = nalgebra::Point3::new(
            if i & 1 == 0 { min[0] } else { max[0] },
            if i & 2 == 0 { min[1] } else { max[1] },
            if i & 4 == 0 { min[2] } else { max[2] },
        );
        let p = frame.inverse_transform_point(&c).coords;
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    (lo, hi)
}
