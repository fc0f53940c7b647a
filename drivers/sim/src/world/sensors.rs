//! The sensors: the wrist F/T sensors (the tool body's spring and the contacts' couple,
//! with gravity, offset, noise and quantisation) and the tracker's samples.

use super::*;
use glamx::{DMat3, DQuat};

/// The sensor frame's motion in the world, by backward differences of its pose over control
/// periods: what the end-effector's inertia reacts to. The arm's motion is smooth (acceleration-
/// limited, then the servo's lag), so two differences at 1 kHz are exact to far below the noise.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct SensorKinematics {
    position: V3,
    rotation: DQuat,
    velocity: V3,
    angular_velocity: V3,
    acceleration: V3,
    angular_acceleration: V3,
    started: bool,
}

impl SensorKinematics {
    pub(crate) fn update(&mut self, pose: &GPose, dt: f64) {
        if !self.started {
            *self = SensorKinematics {
                position: pose.translation,
                rotation: pose.rotation,
                started: true,
                ..SensorKinematics::default()
            };
            return;
        }
        let v = (pose.translation - self.position) / dt;
        // The shorter way round: q and −q are the same turn.
        let mut turn = pose.rotation * self.rotation.inverse();
        if turn.w < 0.0 {
            turn = -turn;
        }
        let w = turn.to_scaled_axis() / dt;
        self.acceleration = (v - self.velocity) / dt;
        self.angular_acceleration = (w - self.angular_velocity) / dt;
        self.velocity = v;
        self.angular_velocity = w;
        self.position = pose.translation;
        self.rotation = pose.rotation;
    }

    /// What a rigid body moving with the sensor puts on it for its acceleration alone (gravity
    /// apart), world frame, torque about `origin`: `−m a_c` and `r × (−m a_c) − (I α + ω × I ω)`.
    fn inertial_load(&self, origin: V3, mass: f64, com: V3, inertia: &DMat3) -> (V3, V3) {
        let (w, al) = (self.angular_velocity, self.angular_acceleration);
        let r = com - origin;
        let a_com = self.acceleration + al.cross(r) + w.cross(w.cross(r));
        let f = -a_com * mass;
        let t = r.cross(f) - (*inertia * al + w.cross(*inertia * w));
        (f, t)
    }
}

/// `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` as a matrix.
fn inertia_matrix(i: &[f64; 6]) -> DMat3 {
    DMat3::from_cols(
        V3::new(i[0], i[3], i[4]),
        V3::new(i[3], i[1], i[5]),
        V3::new(i[4], i[5], i[2]),
    )
}

/// A body's inertia about its centre, turned from its own axes into the world's.
fn in_world(rotation: DQuat, inertia: &DMat3) -> DMat3 {
    let r = DMat3::from_quat(rotation);
    r * *inertia * r.transpose()
}

impl World {
    /// An object's inertia about its centre of mass, in its own frame: the pin a solid
    /// cylinder along its z, the stick a solid box.
    fn object_inertia(&self, id: ObjectId) -> DMat3 {
        let m = self.objects[id.index()].mass;
        match id {
            ObjectId::Pin => {
                let (r, l) = (self.truth.pin.radius, self.truth.pin.length);
                let across = m * (3.0 * r * r + l * l) / 12.0;
                DMat3::from_diagonal(V3::new(across, across, m * r * r / 2.0))
            }
            ObjectId::Stick => {
                let [x, y, z] = self.truth.stick.size;
                DMat3::from_diagonal(
                    V3::new(y * y + z * z, x * x + z * z, x * x + y * y) * (m / 12.0),
                )
            }
        }
    }

    pub(super) fn spring_force_on_body(&self, s: usize) -> V3 {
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
        // The end-effector's inertia as the arm moves it (Newton–Euler about its centre).
        let k = &self.sensor_kin[s];
        let ee_inertia = in_world(
            sp.rotation,
            &inertia_matrix(&self.cfg.ft.end_effector_inertia),
        );
        let (mut f_in, mut t_in) = k.inertial_load(sp.translation, ee, com_ee, &ee_inertia);
        if !b.free {
            // A dynamic tool body's own inertia reaches the sensor through its spring already:
            // take out what it would put there as a point mass at its rest position (the tool
            // point), so that rigid part and body together are the end-effector's parameters
            // (mass, centre of mass and inertia, the same as its weight's). The load is linear
            // in the parameters, so the difference is the rest's load even when the rest alone
            // is no body.
            let (f_b, t_b) =
                k.inertial_load(sp.translation, self.cfg.compliance.mass, b.xn, &DMat3::ZERO);
            f_in -= f_b;
            t_in -= t_b;
        }
        force += f_in;
        torque += t_in;
        if let Some(id) = self.grippers[s].held {
            let o = &self.objects[id.index()];
            let pose = self.object_pose(id);
            let com = pose.transform_point(o.com);
            force += grav * o.mass;
            torque += (com - sp.translation).cross(grav * o.mass);
            // A held object moves with the hand (its pivots in the grasp are slow).
            let inertia = in_world(pose.rotation, &self.object_inertia(id));
            let (f_in, t_in) = k.inertial_load(sp.translation, o.mass, com, &inertia);
            force += f_in;
            torque += t_in;
        }
        let inv = sp.rotation.inverse();
        Wrench::new(n(inv * force), n(inv * torque))
    }

    pub(super) fn sample_sensors(&mut self) {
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

    pub(super) fn sample_tracker(&mut self) {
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
}
