//! The simulated world: arms, compliant tool bodies, grippers, objects, contact, sensors,
//! tracker, stepped one control period at a time. Everything behind one mutex.

// Two bodies, two arms: index loops over `0..2` read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::arm::ArmSim;
use crate::config::{ConfigError, SimConfig};
use crate::geometry::{LocalContact, PinGeom, StickGeom, TableGeom, fingertip_advance};
use crate::materials::{ContactPair, Material};
use crate::scene::{GraspOffset, Scene};
use driver_api::{
    AxisMask, CommandId, CommandStatus, DeviceError, ForceTorqueSpec, GripperLimits,
    ObjectDetection, SensorStatus, SimClock, Wrench, clip_to_range, quantize, saturated_axes,
};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use parry3d_f64::math::{Pose as GPose, Vector as V3};
use parry3d_f64::shape::Shape;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::time::Duration;

mod contact;
mod grasp;
mod sensors;

pub(crate) const GRAVITY: f64 = 9.81;

/// The two movable objects of the cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ObjectId {
    Pin,
    Stick,
}

impl ObjectId {
    pub const ALL: [ObjectId; 2] = [ObjectId::Pin, ObjectId::Stick];

    pub(crate) fn index(self) -> usize {
        self as usize
    }

    /// The tracker's rigid-body name.
    pub fn name(self) -> &'static str {
        match self {
            ObjectId::Pin => "pin",
            ObjectId::Stick => "stick",
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum Holder {
    Free,
    Held { side: usize, in_body: GPose },
}

#[derive(Debug, Clone)]
pub(crate) struct Object {
    pub pose: GPose,
    pub holder: Holder,
    pub mass: f64,
    /// Centre of mass in the object frame.
    pub com: V3,
}

/// The tool-side body hanging on the series compliance.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    pub x: V3,
    pub v: V3,
    pub rot: glamx::DQuat,
    /// Nominal tool point (FK) at the start and end of the period, and its velocity.
    pub xn0: V3,
    pub xn: V3,
    pub vn: V3,
    /// Kinematic: rigidly at the nominal pose (no contact near, spring relaxed).
    pub free: bool,
    /// Period averages: contact force on the body, the contacts' torque about `x` (a couple
    /// shows here, where a net force at a mean point would lose it), force on the held
    /// object's probes.
    pub f_contact: V3,
    pub t_contact: V3,
    pub f_object: V3,
    /// Period average: torque of the contact forces on the held object about `x`.
    pub t_object: V3,
}

impl Body {
    pub fn pose(&self) -> GPose {
        GPose::from_parts(self.x, self.rot)
    }
}

#[derive(Debug, Clone)]
pub(crate) struct GripperSim {
    pub limits: GripperLimits,
    pub width: f64,
    pub target: f64,
    pub speed: f64,
    pub force: f64,
    pub moving: bool,
    pub closing: bool,
    pub object: ObjectDetection,
    pub held: Option<ObjectId>,
    /// Objects this command found but could not grasp (they slipped out).
    pub rejected: [bool; 2],
    pub next_id: u64,
    pub current: Option<u64>,
    pub statuses: BTreeMap<u64, CommandStatus>,
}

impl GripperSim {
    pub fn status(&self, id: CommandId) -> CommandStatus {
        self.statuses
            .get(&id.0)
            .cloned()
            .unwrap_or(CommandStatus::Failed(DeviceError::UnknownCommand(id)))
    }

    fn finish(&mut self, s: CommandStatus) {
        if let Some(id) = self.current.take() {
            self.statuses.insert(id, s);
        }
    }

    pub fn at_target(&self) -> bool {
        (self.width - self.target).abs() <= self.limits.width_resolution / 2.0
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct FtSample {
    /// Raw reading after clipping and quantisation (sensor frame, before the software bias).
    pub raw: Wrench,
    pub status: SensorStatus,
    pub stamp: Duration,
}

#[derive(Debug, Clone)]
pub(crate) struct FtSim {
    pub spec: ForceTorqueSpec,
    pub offset: Wrench,
    pub sample: FtSample,
    pub software_bias: Wrench,
    /// True (noise-free, unclipped, unbiased) wrench of the last sample, for tests.
    pub truth: Wrench,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct TrackedSample {
    pub pose: GPose,
    pub stamp: Duration,
}

#[derive(Debug, Clone)]
struct ActiveProbe {
    body: usize,
    /// Centre in the body frame.
    p: V3,
    rho: f64,
    obstacle: Obstacle,
    /// True for a probe on the held object (else a fingertip probe).
    on_object: bool,
    /// The surfaces in contact, for the stiffness and friction.
    pair: ContactPair,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Obstacle {
    Table,
    Stick,
    Pin,
}

impl Obstacle {
    fn material(self) -> Material {
        match self {
            Obstacle::Table => Material::Table,
            Obstacle::Stick => Material::Stick,
            Obstacle::Pin => Material::Pin,
        }
    }
}

pub(crate) struct World {
    /// The configured (nominal) scene.
    pub cfg: SimConfig,
    /// This seed's deviations from it, and the true scene they make (the geometry, the
    /// objects' poses and ground truth are the true scene's).
    pub scene: Scene,
    pub truth: SimConfig,
    /// Per object: its grasp offset has been applied (once per trial, at its first grasp).
    grasp_offset_applied: [bool; 2],
    /// Per object: the turn (tool frame) waiting for the held object to be clear of every
    /// support before it settles in the pads.
    pub pending_grasp_turn: [Option<GPose>; 2],
    /// Per object: where the pads hold it (meaningful while it is held).
    pub pad_contact: [PadContact; 2],
    /// Each sensor frame's motion, for the end-effector's inertial load on it.
    sensor_kin: [sensors::SensorKinematics; 2],
    pub clock: SimClock,
    period_ns: u64,
    pub periods: u64,
    rng: ChaCha8Rng,
    gauss: Normal,
    pub arms: [ArmSim; 2],
    pub bodies: [Body; 2],
    pub grippers: [GripperSim; 2],
    pub sensors: [FtSim; 2],
    pub objects: [Object; 2],
    pub tracker_error: [GPose; 2],
    pub tracked: [TrackedSample; 2],
    tracker_every: u64,
    pub table: TableGeom,
    pub stick: StickGeom,
    pub pin: PinGeom,
    pin_probes: Vec<(V3, f64)>,
    stick_probes: Vec<(V3, f64)>,
    active: Vec<ActiveProbe>,
    scratch: Vec<LocalContact>,
    /// Statistics: substeps run in total.
    pub substeps: u64,
}

fn n(v: V3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn gpose(p: &driver_api::Pose) -> GPose {
    GPose::from(*p)
}

/// Standard normal draws (Box–Muller, both outputs used), from one seeded stream.
struct Normal {
    spare: Option<f64>,
}

impl Normal {
    fn draw(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// The turn of a grasp offset about `pivot` (tool frame): tilt about tool x, then yaw about
/// tool z.
fn grasp_turn(offset: &GraspOffset, pivot: V3) -> GPose {
    let turn =
        glamx::DQuat::from_rotation_z(offset.yaw) * glamx::DQuat::from_rotation_x(offset.tilt);
    turn_about(pivot, turn)
}

/// The rigid motion that turns by `turn` about the point `pivot`.
fn turn_about(pivot: V3, turn: glamx::DQuat) -> GPose {
    GPose::translation(pivot.x, pivot.y, pivot.z)
        * GPose::from_parts(V3::ZERO, turn)
        * GPose::translation(-pivot.x, -pivot.y, -pivot.z)
}

/// The largest in-hand pivot per control period (rad): a bound on a step the quasi-static
/// pivot model takes when many contacts stiffen it at once.
const MAX_PIVOT_STEP: f64 = 0.002;

/// Where the pads hold an object: the middle of their contact with it (tool frame), about
/// which it pivots, and the mean radius of that contact, which sets the friction torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PadContact {
    pub pivot: V3,
    pub radius: f64,
}

impl PadContact {
    /// The pads' contact with an object spanning `along_width` of the pad width and
    /// `along_length` of its length: a line along the axis of a cylinder (mean radius a
    /// quarter of its length), a patch on a flat face (mean radius of a rectangle about its
    /// centre, ≈ 0.38·√((a²+b²)/2)).
    fn new(id: ObjectId, pivot: V3, along_width: f64, along_length: f64) -> Self {
        let radius = match id {
            ObjectId::Pin => along_width / 4.0,
            ObjectId::Stick => 0.3826 * ((along_width.powi(2) + along_length.powi(2)) / 2.0).sqrt(),
        };
        Self {
            pivot,
            radius: radius.max(1e-4),
        }
    }
}

fn uniform(rng: &mut ChaCha8Rng, max: f64) -> f64 {
    (rng.random::<f64>() * 2.0 - 1.0) * max
}

fn random_rotation(rng: &mut ChaCha8Rng, angle: f64) -> glamx::DQuat {
    // Uniform axis on the sphere, then the angle.
    let z = rng.random::<f64>() * 2.0 - 1.0;
    let phi = rng.random::<f64>() * std::f64::consts::TAU;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let axis = V3::new(r * phi.cos(), r * phi.sin(), z);
    glamx::DQuat::from_axis_angle(axis, angle)
}

impl World {
    pub fn new(cfg: SimConfig, seed: u64) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let scene = Scene::draw(&cfg, seed);
        let truth = scene.apply(&cfg);
        // The worst cases were validated with the tolerances; this is the drawn scene itself.
        truth.validate().map_err(|e| ConfigError::Invalid {
            field: "tolerances",
            reason: format!("seed {seed} draws a scene that is not valid: {e}"),
        })?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let arm = |side: &'static str, a| {
            ArmSim::new(&cfg, a).map_err(|reason| ConfigError::HomeUnreachable { side, reason })
        };
        let arms = [arm("left", &cfg.left)?, arm("right", &cfg.right)?];
        let bodies = [0, 1].map(|s| {
            let p = gpose(&(arms[s].base * arms[s].tool_pose()));
            Body {
                x: p.translation,
                v: V3::ZERO,
                rot: p.rotation,
                xn0: p.translation,
                xn: p.translation,
                vn: V3::ZERO,
                free: true,
                f_contact: V3::ZERO,
                t_contact: V3::ZERO,
                f_object: V3::ZERO,
                t_object: V3::ZERO,
            }
        });
        let limits = GripperLimits::robotiq_2f85();
        let gripper = GripperSim {
            limits,
            width: cfg.gripper.initial_width,
            target: cfg.gripper.initial_width,
            speed: limits.min_speed,
            force: limits.min_force,
            moving: false,
            closing: false,
            object: ObjectDetection::AtTargetNoObject,
            held: None,
            rejected: [false; 2],
            next_id: 0,
            current: None,
            statuses: BTreeMap::new(),
        };
        let spec = ForceTorqueSpec::ati_gamma_si_32_2_5();
        let mut sensor = || {
            let f = cfg.ft.offset_force_max;
            let t = cfg.ft.offset_torque_max;
            let offset = Wrench::new(
                Vector3::new(
                    uniform(&mut rng, f),
                    uniform(&mut rng, f),
                    uniform(&mut rng, f),
                ),
                Vector3::new(
                    uniform(&mut rng, t),
                    uniform(&mut rng, t),
                    uniform(&mut rng, t),
                ),
            );
            FtSim {
                spec,
                offset,
                sample: FtSample {
                    raw: Wrench::ZERO,
                    status: SensorStatus::Ok,
                    stamp: Duration::ZERO,
                },
                software_bias: Wrench::ZERO,
                truth: Wrench::ZERO,
            }
        };
        let sensors = [sensor(), sensor()];
        let tr = cfg.tracker;
        let mut err = || {
            let p = tr.position_error_max;
            let t = V3::new(
                uniform(&mut rng, p),
                uniform(&mut rng, p),
                uniform(&mut rng, p),
            );
            let angle = uniform(&mut rng, tr.orientation_error_max);
            GPose::from_parts(t, random_rotation(&mut rng, angle))
        };
        let tracker_error = [err(), err()];
        let pin = PinGeom::new(&truth.pin);
        let stick = StickGeom::new(&truth.stick);
        let objects = [
            Object {
                pose: gpose(&truth.pin.pose.pose()),
                holder: Holder::Free,
                mass: truth.pin.mass,
                com: V3::new(0.0, 0.0, truth.pin.length / 2.0),
            },
            Object {
                pose: gpose(&truth.stick.pose.pose()),
                holder: Holder::Free,
                mass: truth.stick.mass,
                com: V3::ZERO,
            },
        ];
        let hs = stick.cuboid.half_extents - V3::splat(0.001);
        let mut stick_probes = Vec::new();
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    stick_probes.push((V3::new(sx * hs.x, sy * hs.y, sz * hs.z), 0.001));
                }
            }
        }
        let period_ns = (cfg.control_period * 1e9).round() as u64;
        let tracker_every = ((1.0 / tr.rate_hz) / cfg.control_period).round().max(1.0) as u64;
        let mut w = Self {
            table: TableGeom::new(&cfg.table),
            pin_probes: pin.probes(16),
            stick_probes,
            pin,
            stick,
            clock: SimClock::new(),
            period_ns,
            periods: 0,
            arms,
            bodies,
            grippers: [gripper.clone(), gripper],
            sensors,
            objects,
            tracker_error,
            tracked: [TrackedSample {
                pose: GPose::IDENTITY,
                stamp: Duration::ZERO,
            }; 2],
            tracker_every,
            active: Vec::new(),
            scratch: Vec::new(),
            substeps: 0,
            rng,
            gauss: Normal { spare: None },
            cfg,
            scene,
            truth,
            grasp_offset_applied: [false; 2],
            pending_grasp_turn: [None; 2],
            pad_contact: [PadContact {
                pivot: V3::ZERO,
                radius: 1e-4,
            }; 2],
            sensor_kin: [sensors::SensorKinematics::default(); 2],
        };
        for s in 0..2 {
            let p = w.sensor_pose(s);
            w.sensor_kin[s].update(&p, w.period());
        }
        w.sample_tracker();
        w.sample_sensors();
        Ok(w)
    }

    pub fn now(&self) -> Duration {
        Duration::from_nanos(self.periods * self.period_ns)
    }

    pub fn period(&self) -> f64 {
        self.period_ns as f64 * 1e-9
    }

    /// World pose of an object.
    pub fn object_pose(&self, id: ObjectId) -> GPose {
        let o = &self.objects[id.index()];
        match o.holder {
            Holder::Free => o.pose,
            Holder::Held { side, in_body } => self.bodies[side].pose() * in_body,
        }
    }

    /// Sensor frame in the world: the flange frame shifted along its z by the sensor offset.
    pub fn sensor_pose(&self, side: usize) -> GPose {
        let a = &self.arms[side];
        let f = gpose(&(a.base * a.flange));
        f * GPose::translation(0.0, 0.0, self.cfg.ft.sensor_offset)
    }

    /// Runs whole control periods until the simulated time reaches `t`; the clock then reads
    /// `t` exactly.
    pub fn advance_to(&mut self, t: Duration) {
        let target = u64::try_from(t.as_nanos()).unwrap_or(u64::MAX);
        while (self.periods + 1) * self.period_ns <= target {
            self.step_period();
        }
        self.clock.advance_to(t);
    }

    fn step_period(&mut self) {
        let dt = self.period();
        for s in 0..2 {
            self.arms[s].step(dt);
        }
        for s in 0..2 {
            let a = &self.arms[s];
            let b = &mut self.bodies[s];
            b.xn0 = b.xn;
            if a.moved {
                let p = gpose(&(a.base * a.tool_pose()));
                b.xn = p.translation;
                b.rot = p.rotation;
            }
            b.vn = (b.xn - b.xn0) / dt;
        }
        for s in 0..2 {
            let p = self.sensor_pose(s);
            self.sensor_kin[s].update(&p, dt);
        }
        for s in 0..2 {
            self.step_gripper(s, dt);
        }
        self.physics(dt);
        self.settle_grasps();
        self.check_slip();
        self.pivot_grasps();
        self.periods += 1;
        self.clock.advance_to(self.now());
        self.sample_sensors();
        if self.periods.is_multiple_of(self.tracker_every) {
            self.sample_tracker();
        }
    }

    // ---------------------------------------------------------------- grippers

    /// Fingertip probes of one side, in the body (tool) frame.
    fn finger_probes(&self, side: usize, out: &mut Vec<(V3, f64)>) {
        let gc = &self.cfg.gripper;
        let w = self.grippers[side].width;
        let r = gc.tip_probe_radius;
        let z = fingertip_advance(
            w,
            gc.advance_peak_width,
            gc.advance_peak,
            self.grippers[side].limits.fingertip_advance,
        ) - r;
        let y = gc.pad_width / 2.0 - r;
        for sx in [-1.0, 1.0] {
            for yy in [-y, 0.0, y] {
                out.push((V3::new(sx * (w / 2.0 + r), yy, z), r));
            }
        }
    }

    pub fn fingertip_z(&self, side: usize) -> f64 {
        let gc = &self.cfg.gripper;
        fingertip_advance(
            self.grippers[side].width,
            gc.advance_peak_width,
            gc.advance_peak,
            self.grippers[side].limits.fingertip_advance,
        )
    }

    fn object_shape_aabb(
        &self,
        id: ObjectId,
        in_tool: &GPose,
    ) -> parry3d_f64::bounding_volume::Aabb {
        match id {
            ObjectId::Pin => {
                // Pin frame → parry cylinder frame (y along the axis, centred).
                let to_parry = GPose::from_parts(
                    V3::new(0.0, 0.0, self.pin.length / 2.0),
                    glamx::DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
                );
                self.pin.cylinder.compute_aabb(&(*in_tool * to_parry))
            }
            ObjectId::Stick => self.stick.cuboid.compute_aabb(in_tool),
        }
    }

    pub fn gripper_limits(&self) -> GripperLimits {
        self.grippers[0].limits
    }
}
