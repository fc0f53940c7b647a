//! The simulated world: arms, compliant tool bodies, grippers, objects, contact, sensors,
//! tracker, stepped one control period at a time. Everything behind one mutex.

// Two bodies, two arms: index loops over `0..2` read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::arm::ArmSim;
use crate::config::{ConfigError, SimConfig};
use crate::geometry::{LocalContact, PinGeom, StickGeom, TableGeom, fingertip_advance};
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
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Obstacle {
    Table,
    Stick,
    Pin,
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
        };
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

    fn step_gripper(&mut self, side: usize, dt: f64) {
        if !self.grippers[side].moving {
            return;
        }
        let (width, target, speed) = {
            let gr = &self.grippers[side];
            (gr.width, gr.target, gr.speed)
        };
        let dir = (target - width).signum();
        let mut new_w = width + dir * speed * dt;
        if (new_w - target) * dir >= 0.0 {
            new_w = target;
        }
        if self.grippers[side].closing && self.grippers[side].held.is_none() {
            let body = self.bodies[side].pose();
            let inv = body.inverse();
            let gc = self.cfg.gripper;
            for id in ObjectId::ALL {
                if self.grippers[side].rejected[id.index()]
                    || !matches!(self.objects[id.index()].holder, Holder::Free)
                {
                    continue;
                }
                let in_tool = inv * self.objects[id.index()].pose;
                let bb = self.object_shape_aabb(id, &in_tool);
                let half = width / 2.0 + 1e-4;
                if bb.mins.x < -half || bb.maxs.x > half {
                    continue; // not between the pads (or under a pad)
                }
                let Some((middle, oy, oz)) = self.pad_overlap(id, &in_tool, side) else {
                    continue;
                };
                // The first pad touches the object when the half-opening reaches its far side
                // from the tool axis (an off-centre object is touched before the fingers are
                // at its width). Waiting for `wc` would press the pad into the static free
                // object, a force build-up the real pad avoids by pushing it over.
                let reach = 2.0 * bb.maxs.x.max(-bb.mins.x);
                if new_w > reach {
                    continue;
                }
                if oy < gc.min_grasp_overlap || oz < gc.min_grasp_depth {
                    // Touched at the edge of the pads: the object squeezes out.
                    self.grippers[side].rejected[id.index()] = true;
                    continue;
                }
                // The pads turn the object square to them about the middle of their contact
                // with it, unless its support holds it; then the width is its true width.
                let squared = self.squared_in_pads(id, &in_tool, middle, oy, side);
                let (in_tool, bb) = match squared {
                    Some(sq) => (sq, self.object_shape_aabb(id, &sq)),
                    None => (in_tool, bb),
                };
                // The first pad pushes the object to the middle; then both hold it.
                let wc = bb.maxs.x - bb.mins.x;
                let shift = -(bb.maxs.x + bb.mins.x) / 2.0;
                let moved_in_tool = GPose::from_parts(
                    in_tool.translation + V3::new(shift, 0.0, 0.0),
                    in_tool.rotation,
                );
                self.pad_contact[id.index()] = self.pad_contact_at(id, &moved_in_tool, side);
                let offset = match id {
                    ObjectId::Pin => self.scene.pin_grasp,
                    ObjectId::Stick => self.scene.stick_grasp,
                };
                // No turn at all for a zero offset, so the perfect scene stays bit for bit.
                if !self.grasp_offset_applied[id.index()] && !offset.is_zero() {
                    // About the middle of the pads' overlap with the object.
                    self.pending_grasp_turn[id.index()] =
                        Some(grasp_turn(&offset, self.pad_contact[id.index()].pivot));
                }
                self.objects[id.index()].holder = Holder::Held {
                    side,
                    in_body: moved_in_tool,
                };
                let gr = &mut self.grippers[side];
                gr.width = wc;
                gr.moving = false;
                gr.held = Some(id);
                gr.object = ObjectDetection::ContactWhileClosing;
                gr.finish(CommandStatus::Done);
                return;
            }
        }
        let gr = &mut self.grippers[side];
        gr.width = new_w;
        if new_w == target {
            gr.moving = false;
            gr.object = ObjectDetection::AtTargetNoObject;
            gr.finish(CommandStatus::Done);
        } else {
            gr.object = ObjectDetection::Moving;
        }
    }

    /// The pads' contact with object `id` at `in_tool` (tool frame) in `side`'s gripper: the
    /// middle of the overlap of its box with the pads' area (on the closing midplane) and
    /// that overlap's spans, or `None` if they do not overlap.
    fn pad_overlap(&self, id: ObjectId, in_tool: &GPose, side: usize) -> Option<(V3, f64, f64)> {
        let gc = self.cfg.gripper;
        let tip = self.fingertip_z(side);
        let bb = self.object_shape_aabb(id, in_tool);
        let (y0, y1) = (
            bb.mins.y.max(-gc.pad_width / 2.0),
            bb.maxs.y.min(gc.pad_width / 2.0),
        );
        let (z0, z1) = (bb.mins.z.max(tip - gc.pad_length), bb.maxs.z.min(tip));
        (y1 > y0 && z1 > z0).then(|| {
            (
                V3::new(0.0, (y0 + y1) / 2.0, (z0 + z1) / 2.0),
                y1 - y0,
                z1 - z0,
            )
        })
    }

    /// The pads' contact with an object at `in_body`: where they overlap it, or about its
    /// centre if they do not (a set-up shortcut may put it anywhere).
    pub(crate) fn pad_contact_at(&self, id: ObjectId, in_body: &GPose, side: usize) -> PadContact {
        match self.pad_overlap(id, in_body, side) {
            Some((middle, along_width, along_length)) => {
                PadContact::new(id, middle, along_width, along_length)
            }
            None => {
                let c = in_body.translation;
                PadContact::new(id, V3::new(0.0, c.y, c.z), 1e-3, 1e-3)
            }
        }
    }

    /// `in_tool` turned square to the pads about `middle` (tool frame), or `None` when it is
    /// square already or its support holds it. A cylinder's axis turns into the pads' plane
    /// (normal tool x); a box turns its face nearest the pads parallel to them. The pads win
    /// when their squaring torque (the grip force at half the contact's span) beats the
    /// support's friction torque (the weight at half the object's length).
    fn squared_in_pads(
        &self,
        id: ObjectId,
        in_tool: &GPose,
        middle: V3,
        span: f64,
        side: usize,
    ) -> Option<GPose> {
        let x = V3::X;
        let (from, to) = match id {
            ObjectId::Pin => {
                let a = in_tool.rotation * V3::Z;
                let p = a - x * a.dot(x);
                if p.length() < 1e-9 {
                    return None;
                }
                (a, p.normalize())
            }
            ObjectId::Stick => {
                let axes = [V3::X, V3::Y, V3::Z].map(|e| in_tool.rotation * e);
                let e = axes
                    .into_iter()
                    .max_by(|a, b| a.dot(x).abs().total_cmp(&b.dot(x).abs()))?;
                (e, x * e.dot(x).signum())
            }
        };
        if from.dot(to) > 1.0 - 1e-15 {
            return None;
        }
        let o = &self.objects[id.index()];
        let half_length = match id {
            ObjectId::Pin => self.pin.length / 2.0,
            ObjectId::Stick => self.stick.cuboid.half_extents.max_element(),
        };
        let resist = self.cfg.contact.friction * o.mass * GRAVITY * half_length;
        if self.grippers[side].force * span / 2.0 <= resist {
            return None;
        }
        let turn = glamx::DQuat::from_rotation_arc(from, to);
        Some(turn_about(middle, turn) * *in_tool)
    }

    pub fn gripper_move(
        &mut self,
        side: usize,
        width: f64,
        speed: f64,
        force: f64,
    ) -> Result<CommandId, DeviceError> {
        let limits = self.grippers[side].limits;
        limits.check(width, speed, force)?;
        let current = self.grippers[side].width;
        if let Some(id) = self.grippers[side].held {
            if width < current {
                // Squeeze harder (or softer): nothing moves.
                let gr = &mut self.grippers[side];
                gr.force = force;
                gr.finish(CommandStatus::Cancelled);
                gr.next_id += 1;
                gr.statuses.insert(gr.next_id, CommandStatus::Done);
                gr.target = width;
                return Ok(CommandId(gr.next_id));
            }
            self.release(id);
        }
        let gr = &mut self.grippers[side];
        gr.finish(CommandStatus::Cancelled);
        gr.next_id += 1;
        let id = gr.next_id;
        gr.current = Some(id);
        gr.target = width;
        gr.speed = speed;
        gr.force = force;
        gr.closing = width < current;
        gr.rejected = [false; 2];
        if (width - current).abs() < 1e-12 {
            gr.moving = false;
            gr.object = ObjectDetection::AtTargetNoObject;
            gr.statuses.insert(id, CommandStatus::Done);
            gr.current = None;
        } else {
            gr.moving = true;
            gr.object = ObjectDetection::Moving;
            gr.statuses.insert(id, CommandStatus::Running);
        }
        Ok(CommandId(id))
    }

    pub fn gripper_stop(&mut self, side: usize) {
        let gr = &mut self.grippers[side];
        gr.finish(CommandStatus::Cancelled);
        gr.moving = false;
        gr.target = gr.width;
    }

    /// Lets go of `id`: it keeps its world pose if something supports it, else it falls
    /// straight down onto the table or the stick.
    pub fn release(&mut self, id: ObjectId) {
        self.pending_grasp_turn[id.index()] = None;
        let pose = self.object_pose(id);
        if let Holder::Held { side, .. } = self.objects[id.index()].holder {
            let gr = &mut self.grippers[side];
            gr.held = None;
            gr.object = ObjectDetection::Moving;
        }
        let o = &mut self.objects[id.index()];
        o.pose = pose;
        o.holder = Holder::Free;
        if !self.object_supported(id) {
            self.drop_object(id);
        }
    }

    fn object_probes_world(&self, id: ObjectId) -> Vec<(V3, f64)> {
        let pose = self.object_pose(id);
        let probes = match id {
            ObjectId::Pin => &self.pin_probes,
            ObjectId::Stick => &self.stick_probes,
        };
        probes
            .iter()
            .map(|(p, r)| (pose.transform_point(*p), *r))
            .collect()
    }

    fn object_supported(&mut self, id: ObjectId) -> bool {
        let margin = 2e-4;
        let mut out = std::mem::take(&mut self.scratch);
        out.clear();
        let stick_pose = self.object_pose(ObjectId::Stick);
        for (c, r) in self.object_probes_world(id) {
            self.table.query(c, r + margin, &mut out);
            if id == ObjectId::Pin {
                self.stick
                    .query(stick_pose.inverse_transform_point(c), r + margin, &mut out);
            }
        }
        let supported = !out.is_empty();
        self.scratch = out;
        supported
    }

    fn drop_object(&mut self, id: ObjectId) {
        let pose = self.objects[id.index()].pose;
        let bb = self.object_shape_aabb(id, &pose);
        let mut support = self.table.top_z;
        if id == ObjectId::Pin {
            let sb = self.object_shape_aabb(ObjectId::Stick, &self.object_pose(ObjectId::Stick));
            let overlap = bb.mins.x < sb.maxs.x
                && bb.maxs.x > sb.mins.x
                && bb.mins.y < sb.maxs.y
                && bb.maxs.y > sb.mins.y
                && bb.mins.z >= sb.maxs.z - 1e-3;
            if overlap {
                support = support.max(sb.maxs.z);
            }
        }
        let dz = support - bb.mins.z;
        if dz < 0.0 {
            self.objects[id.index()].pose.translation.z += dz;
        }
    }

    /// A grasped object settles into its grasp offset once it is held clear of every support
    /// (the table, and the stick for the pin), as a part turns in the pads when lifted. Turned
    /// while it still rests on the table, it would be driven into it.
    fn settle_grasps(&mut self) {
        for id in ObjectId::ALL {
            let Some(turn) = self.pending_grasp_turn[id.index()] else {
                continue;
            };
            let Holder::Held { side, in_body } = self.objects[id.index()].holder else {
                continue;
            };
            let settled = turn * in_body;
            if self.held_object_clear(id, &(self.bodies[side].pose() * settled)) {
                self.objects[id.index()].holder = Holder::Held {
                    side,
                    in_body: settled,
                };
                self.pending_grasp_turn[id.index()] = None;
                self.grasp_offset_applied[id.index()] = true;
            }
        }
    }

    /// Whether held object `id` at world `pose` keeps 0.5 mm from everything it can touch.
    fn held_object_clear(&mut self, id: ObjectId, pose: &GPose) -> bool {
        let margin = 5e-4;
        let mut out = std::mem::take(&mut self.scratch);
        out.clear();
        let probes = match id {
            ObjectId::Pin => &self.pin_probes,
            ObjectId::Stick => &self.stick_probes,
        };
        let (stick_pose, _) = self.obstacle_pose(Obstacle::Stick);
        for (p, r) in probes {
            let c = pose.transform_point(*p);
            self.table.query(c, r + margin, &mut out);
            if id == ObjectId::Pin {
                self.query(Obstacle::Stick, &stick_pose, c, r + margin, &mut out);
            }
            if !out.is_empty() {
                break;
            }
        }
        let clear = out.is_empty();
        self.scratch = out;
        clear
    }

    fn check_slip(&mut self) {
        for side in 0..2 {
            let Some(id) = self.grippers[side].held else {
                continue;
            };
            let Holder::Held { in_body, .. } = self.objects[id.index()].holder else {
                continue;
            };
            let body = &self.bodies[side];
            let m = self.objects[id.index()].mass;
            let load = body.f_object + V3::new(0.0, 0.0, -m * GRAVITY);
            let close_axis = body.rot * V3::X;
            let tangential = load - close_axis * load.dot(close_axis);
            let cap = 2.0 * self.cfg.gripper.grasp_friction * self.grippers[side].force;
            let t = tangential.length();
            if t <= cap {
                continue;
            }
            if body.f_object.length() < 1e-9 {
                // Weight alone beats the grip: the object slides out.
                self.release(id);
                let gr = &mut self.grippers[side];
                gr.moving = gr.width != gr.target;
                continue;
            }
            let shift_world = tangential / t * ((t - cap) / self.cfg.gripper.slip_stiffness);
            let shift = body.rot.inverse() * shift_world;
            let mut nb = in_body;
            nb.translation += shift;
            self.objects[id.index()].holder = Holder::Held { side, in_body: nb };
        }
    }

    /// A held object pivots about the closing axis through the middle of the pads' contact
    /// when the torque on it about that axis (its contacts and its weight) beats the pads'
    /// friction torque, 2·μ·force·r: quasi-statically, by the excess over `pivot_stiffness`.
    /// Rotation about the two other axes would roll it against the flat pads, which hold it.
    fn pivot_grasps(&mut self) {
        let gc = self.cfg.gripper;
        for side in 0..2 {
            let Some(id) = self.grippers[side].held else {
                continue;
            };
            let Holder::Held { in_body, .. } = self.objects[id.index()].holder else {
                continue;
            };
            let b = &self.bodies[side];
            let pad = self.pad_contact[id.index()];
            let body = b.pose();
            let pivot = body.transform_point(pad.pivot);
            let o = &self.objects[id.index()];
            let com = (body * in_body).transform_point(o.com);
            let torque = b.t_object - (pivot - b.x).cross(b.f_object)
                + (com - pivot).cross(V3::new(0.0, 0.0, -o.mass * GRAVITY));
            let t = torque.dot(b.rot * V3::X);
            let cap = 2.0 * gc.grasp_friction * self.grippers[side].force * pad.radius;
            if t.abs() <= cap {
                continue;
            }
            let step = ((t.abs() - cap) / gc.pivot_stiffness).min(MAX_PIVOT_STEP) * t.signum();
            let turned = turn_about(pad.pivot, glamx::DQuat::from_rotation_x(step)) * in_body;
            self.objects[id.index()].holder = Holder::Held {
                side,
                in_body: turned,
            };
        }
    }

    // ---------------------------------------------------------------- contact physics

    fn obstacle_pose(&self, o: Obstacle) -> (GPose, Option<usize>) {
        match o {
            Obstacle::Table => (GPose::IDENTITY, None),
            Obstacle::Stick | Obstacle::Pin => {
                let id = if o == Obstacle::Stick {
                    ObjectId::Stick
                } else {
                    ObjectId::Pin
                };
                let ob = &self.objects[id.index()];
                match ob.holder {
                    Holder::Free => (ob.pose, None),
                    Holder::Held { side, in_body } => {
                        (self.bodies[side].pose() * in_body, Some(side))
                    }
                }
            }
        }
    }

    fn query(
        &self,
        o: Obstacle,
        obstacle_pose: &GPose,
        c_world: V3,
        rho: f64,
        out: &mut Vec<LocalContact>,
    ) {
        match o {
            Obstacle::Table => self.table.query(c_world, rho, out),
            Obstacle::Stick | Obstacle::Pin => {
                let n0 = out.len();
                let local = obstacle_pose.inverse_transform_point(c_world);
                if o == Obstacle::Stick {
                    self.stick.query(local, rho, out);
                } else {
                    self.pin.query(local, rho, out);
                }
                for lc in &mut out[n0..] {
                    lc.normal = obstacle_pose.rotation * lc.normal;
                    lc.point = obstacle_pose.transform_point(lc.point);
                }
            }
        }
    }

    /// Collects the probes that may touch something during this period.
    fn broad_phase(&mut self) {
        let mut active = std::mem::take(&mut self.active);
        active.clear();
        let mut out = std::mem::take(&mut self.scratch);
        let margin = 1.0e-3;
        let mut probes = Vec::with_capacity(64);
        for side in 0..2 {
            // Body pose at the end of the period if it were at the nominal pose, displaced by
            // its current deflection.
            let b = &self.bodies[side];
            let pose = GPose::from_parts(b.xn + (b.x - b.xn0), b.rot);
            probes.clear();
            self.finger_probes(side, &mut probes);
            let n_finger = probes.len();
            let held = self.grippers[side].held;
            if let Some(id) = held
                && let Holder::Held { in_body, .. } = self.objects[id.index()].holder
            {
                let list = match id {
                    ObjectId::Pin => &self.pin_probes,
                    ObjectId::Stick => &self.stick_probes,
                };
                probes.extend(list.iter().map(|(p, r)| (in_body.transform_point(*p), *r)));
            }
            for (k, &(p, rho)) in probes.iter().enumerate() {
                let on_object = k >= n_finger;
                let c = pose.transform_point(p);
                for o in [Obstacle::Table, Obstacle::Stick, Obstacle::Pin] {
                    let id = match o {
                        Obstacle::Stick => Some(ObjectId::Stick),
                        Obstacle::Pin => Some(ObjectId::Pin),
                        Obstacle::Table => None,
                    };
                    if let Some(id) = id {
                        if held == Some(id) {
                            continue;
                        }
                        // A free pin is an obstacle for fingertips only; a held pin only
                        // touches the stick through its own probes.
                        if id == ObjectId::Pin
                            && (on_object || !matches!(self.objects[0].holder, Holder::Free))
                        {
                            continue;
                        }
                    }
                    let (opose, _) = self.obstacle_pose(o);
                    out.clear();
                    self.query(o, &opose, c, rho + margin, &mut out);
                    if !out.is_empty() {
                        active.push(ActiveProbe {
                            body: side,
                            p,
                            rho,
                            obstacle: o,
                            on_object,
                        });
                    }
                }
            }
        }
        self.active = active;
        self.scratch = out;
    }

    fn physics(&mut self, dt: f64) {
        self.broad_phase();
        let cc = self.cfg.compliance;
        let kc = self.cfg.contact;
        // Which bodies are dynamic this period.
        let mut dynamic = [false; 2];
        let mut coupled = [false; 2];
        let mut count = [0usize; 2];
        for a in &self.active {
            dynamic[a.body] = true;
            count[a.body] += 1;
            if let (_, Some(other)) = self.obstacle_pose(a.obstacle) {
                dynamic[other] = true;
                coupled[a.body] = true;
                coupled[other] = true;
                count[other] += 1;
            }
        }
        for s in 0..2 {
            let b = &self.bodies[s];
            let settled = (b.x - b.xn0).length() < 1e-9 && (b.v - b.vn).length() < 1e-6;
            if !dynamic[s] && !settled {
                dynamic[s] = true;
            }
        }
        for s in 0..2 {
            let b = &mut self.bodies[s];
            b.f_contact = V3::ZERO;
            b.t_contact = V3::ZERO;
            b.f_object = V3::ZERO;
            b.t_object = V3::ZERO;
            b.free = !dynamic[s];
            if b.free {
                b.x = b.xn;
                b.v = b.vn;
            }
        }
        if !dynamic[0] && !dynamic[1] {
            return;
        }
        // Substeps: ω·h ≤ omega_h with ω² = (k_spring + N·k_contact)/m_eff.
        let mut omega2: f64 = 0.0;
        for s in 0..2 {
            if dynamic[s] {
                let m_eff = if coupled[s] { cc.mass / 2.0 } else { cc.mass };
                let k =
                    cc.axial_stiffness.max(cc.lateral_stiffness) + count[s] as f64 * kc.stiffness;
                omega2 = omega2.max(k / m_eff);
            }
        }
        let nsub = ((dt * omega2.sqrt() / kc.omega_h).ceil() as u32).clamp(1, kc.max_substeps);
        let h = dt / nsub as f64;
        self.substeps += nsub as u64;
        let m = cc.mass;
        let c_contact = 2.0 * kc.damping_ratio * (kc.stiffness * m).sqrt();
        let spring_tool = Matrix3::from_diagonal(&Vector3::new(
            cc.lateral_stiffness,
            cc.lateral_stiffness,
            cc.axial_stiffness,
        ));
        let damp_tool = Matrix3::from_diagonal(&Vector3::new(
            2.0 * cc.damping_ratio * (cc.lateral_stiffness * m).sqrt(),
            2.0 * cc.damping_ratio * (cc.lateral_stiffness * m).sqrt(),
            2.0 * cc.damping_ratio * (cc.axial_stiffness * m).sqrt(),
        ));
        let mut kw = [Matrix3::zeros(); 2];
        let mut cw = [Matrix3::zeros(); 2];
        for s in 0..2 {
            let r = glamx::DMat3::from_quat(self.bodies[s].rot);
            let rn = Matrix3::from_column_slice(&r.to_cols_array());
            kw[s] = rn * spring_tool * rn.transpose();
            cw[s] = rn * damp_tool * rn.transpose();
        }
        let active = std::mem::take(&mut self.active);
        let mut out = std::mem::take(&mut self.scratch);
        let eye = Matrix3::<f64>::identity();
        for k in 1..=nsub {
            let f = k as f64 / nsub as f64;
            let mut xn = [V3::ZERO; 2];
            // Per body: damping matrix (spring + contacts) and explicit force; coupling block.
            let mut dmat = [Matrix3::<f64>::zeros(); 2];
            let mut fexp = [Vector3::<f64>::zeros(); 2];
            let mut dcouple = Matrix3::<f64>::zeros();
            for s in 0..2 {
                let b = &self.bodies[s];
                xn[s] = b.xn0 + (b.xn - b.xn0) * f;
                if dynamic[s] {
                    dmat[s] = cw[s];
                    fexp[s] = kw[s] * n(xn[s] - b.x) + cw[s] * n(b.vn);
                }
            }
            let obst = [
                self.obstacle_pose(Obstacle::Table),
                self.obstacle_pose(Obstacle::Stick),
                self.obstacle_pose(Obstacle::Pin),
            ];
            for ap in &active {
                let s = ap.body;
                let (bx, bv, brot) = (self.bodies[s].x, self.bodies[s].v, self.bodies[s].rot);
                let c = bx + brot * ap.p;
                let (opose, other) = obst[ap.obstacle as usize];
                out.clear();
                self.query(ap.obstacle, &opose, c, ap.rho, &mut out);
                if out.is_empty() {
                    continue;
                }
                let v_obs = other.map_or(V3::ZERO, |o| self.bodies[o].v);
                let mu = if ap.on_object {
                    kc.friction
                } else {
                    kc.pad_friction
                };
                for lc in &out {
                    let vrel = bv - v_obs;
                    let vn = vrel.dot(lc.normal);
                    let fnorm = kc.stiffness * lc.depth - c_contact * vn;
                    if fnorm <= 0.0 {
                        continue;
                    }
                    let vt = vrel - lc.normal * vn;
                    let cf = mu * fnorm
                        / (vt.length_squared() + kc.regularization_velocity.powi(2)).sqrt();
                    // D = c_f·I + (c_n − c_f)·n·nᵀ
                    let nn = n(lc.normal);
                    let d = eye * cf + nn * nn.transpose() * (c_contact - cf);
                    let fspring = nn * (kc.stiffness * lc.depth);
                    let fapplied = lc.normal * fnorm - vt * cf;
                    {
                        let bm = &mut self.bodies[s];
                        bm.f_contact += fapplied;
                        let torque = (lc.point - bm.x).cross(fapplied);
                        bm.t_contact += torque;
                        if ap.on_object {
                            bm.f_object += fapplied;
                            bm.t_object += torque;
                        }
                    }
                    if let Some(o) = other {
                        let bo = &mut self.bodies[o];
                        bo.f_contact -= fapplied;
                        let torque = (lc.point - bo.x).cross(fapplied);
                        bo.t_contact -= torque;
                        bo.f_object -= fapplied;
                        bo.t_object -= torque;
                    }
                    if dynamic[s] {
                        dmat[s] += d;
                        fexp[s] += fspring;
                    }
                    match other {
                        Some(o) if dynamic[o] => {
                            dmat[o] += d;
                            fexp[o] -= fspring;
                            if dynamic[s] {
                                // Force on s: D·(v_o − v_s); on o: D·(v_s − v_o).
                                dcouple += d;
                            }
                        }
                        Some(o) => {
                            // A kinematic other body is a moving obstacle.
                            fexp[s] += d * n(self.bodies[o].v);
                        }
                        None => {}
                    }
                }
            }
            // Linearly implicit in the velocities: (m·I + h·D)·v⁺ = m·v + h·F.
            let blk = |s: usize| eye * m + dmat[s] * h;
            let rhs = |s: usize, bodies: &[Body; 2]| n(bodies[s].v) * m + fexp[s] * h;
            let mut vnew = [V3::ZERO; 2];
            if dynamic[0] && dynamic[1] && dcouple.amax() > 0.0 {
                let mut a = Matrix6::<f64>::zeros();
                a.fixed_view_mut::<3, 3>(0, 0).copy_from(&blk(0));
                a.fixed_view_mut::<3, 3>(3, 3).copy_from(&blk(1));
                a.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-dcouple * h));
                a.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-dcouple * h));
                let mut r = Vector6::<f64>::zeros();
                r.fixed_rows_mut::<3>(0).copy_from(&rhs(0, &self.bodies));
                r.fixed_rows_mut::<3>(3).copy_from(&rhs(1, &self.bodies));
                let v = a.cholesky().map(|c| c.solve(&r)).unwrap_or(r / m);
                vnew[0] = V3::new(v[0], v[1], v[2]);
                vnew[1] = V3::new(v[3], v[4], v[5]);
            } else {
                for s in 0..2 {
                    if dynamic[s] {
                        let r = rhs(s, &self.bodies);
                        let v = blk(s).cholesky().map(|c| c.solve(&r)).unwrap_or(r / m);
                        vnew[s] = V3::new(v[0], v[1], v[2]);
                    }
                }
            }
            for s in 0..2 {
                let b = &mut self.bodies[s];
                if dynamic[s] {
                    b.v = vnew[s];
                    b.x += b.v * h;
                } else {
                    b.v = b.vn;
                    b.x = xn[s];
                }
            }
        }
        self.active = active;
        self.scratch = out;
        let inv = 1.0 / nsub as f64;
        for s in 0..2 {
            let b = &mut self.bodies[s];
            b.f_contact *= inv;
            b.f_object *= inv;
            b.t_object *= inv;
            b.t_contact *= inv;
            let defl = (b.x - b.xn).length();
            if defl > cc.max_deflection && self.arms[s].fault.is_none() {
                self.arms[s].protective_stop(DeviceError::Fault(format!(
                    "collision: the tool is deflected {:.1} mm from its commanded pose",
                    defl * 1e3
                )));
            }
        }
    }

    // ---------------------------------------------------------------- sensors

    fn spring_force_on_body(&self, s: usize) -> V3 {
        let b = &self.bodies[s];
        if b.free {
            return V3::ZERO;
        }
        let cc = self.cfg.compliance;
        let m = cc.mass;
        let r = b.rot;
        let u = r.inverse() * (b.xn - b.x);
        let du = r.inverse() * (b.vn - b.v);
        let cl = 2.0 * cc.damping_ratio * (cc.lateral_stiffness * m).sqrt();
        let ca = 2.0 * cc.damping_ratio * (cc.axial_stiffness * m).sqrt();
        let f = V3::new(
            cc.lateral_stiffness * u.x + cl * du.x,
            cc.lateral_stiffness * u.y + cl * du.y,
            cc.axial_stiffness * u.z + ca * du.z,
        );
        r * f
    }

    /// The true wrench the tool side puts on sensor `s`, in the sensor frame.
    pub fn true_wrench(&self, s: usize) -> Wrench {
        let sp = self.sensor_pose(s);
        let grav = V3::new(0.0, 0.0, -GRAVITY);
        let f_trans = -self.spring_force_on_body(s);
        let b = &self.bodies[s];
        let ee = self.cfg.ft.end_effector_mass;
        let com_ee = sp.transform_point(V3::from(self.cfg.ft.end_effector_com));
        let mut force = f_trans + grav * ee;
        // The contacts' load: their net force (through the spring) at the body's point, and
        // their torque about that point, so a wedged peg's couple reaches the sensor.
        let t_contact = if b.free { V3::ZERO } else { b.t_contact };
        let mut torque = (b.x - sp.translation).cross(f_trans)
            + t_contact
            + (com_ee - sp.translation).cross(grav * ee);
        if let Some(id) = self.grippers[s].held {
            let o = &self.objects[id.index()];
            let com = self.object_pose(id).transform_point(o.com);
            force += grav * o.mass;
            torque += (com - sp.translation).cross(grav * o.mass);
        }
        let inv = sp.rotation.inverse();
        Wrench::new(n(inv * force), n(inv * torque))
    }

    fn sample_sensors(&mut self) {
        let stamp = self.now();
        for s in 0..2 {
            let truth = self.true_wrench(s);
            let fc = self.cfg.ft;
            let mut noise = [0.0; 6];
            for (i, v) in noise.iter_mut().enumerate() {
                let sigma = if i < 3 {
                    fc.noise_force[i]
                } else {
                    fc.noise_torque[i - 3]
                };
                *v = self.gauss.draw(&mut self.rng) * sigma;
            }
            let sensor = &mut self.sensors[s];
            let raw =
                truth + sensor.offset + Wrench::from_vector6(&Vector6::from_column_slice(&noise));
            let axes = saturated_axes(&raw, &sensor.spec.range);
            let status = if axes == AxisMask::NONE {
                SensorStatus::Ok
            } else {
                SensorStatus::Saturated(axes)
            };
            let clipped = quantize(
                &clip_to_range(&raw, &sensor.spec.range),
                &sensor.spec.resolution,
            );
            sensor.sample = FtSample {
                raw: clipped,
                status,
                stamp,
            };
            sensor.truth = truth;
        }
    }

    // ---------------------------------------------------------------- tracker

    fn sample_tracker(&mut self) {
        let stamp = self.now();
        let tc = self.cfg.tracker;
        for id in ObjectId::ALL {
            let truth = self.object_pose(id);
            let jt = V3::new(
                self.gauss.draw(&mut self.rng),
                self.gauss.draw(&mut self.rng),
                self.gauss.draw(&mut self.rng),
            ) * tc.position_jitter;
            let jr = V3::new(
                self.gauss.draw(&mut self.rng),
                self.gauss.draw(&mut self.rng),
                self.gauss.draw(&mut self.rng),
            ) * tc.orientation_jitter;
            let jitter = GPose::from_parts(jt, glamx::DQuat::from_scaled_axis(jr));
            self.tracked[id.index()] = TrackedSample {
                pose: truth * self.tracker_error[id.index()] * jitter,
                stamp,
            };
        }
    }

    pub fn gripper_limits(&self) -> GripperLimits {
        self.grippers[0].limits
    }
}
