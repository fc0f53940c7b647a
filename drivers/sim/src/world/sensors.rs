//! The sensors: the wrist F/T sensors (the tool body's spring and the contacts' couple,
//! with gravity, offset, noise and quantisation) and the tracker's samples.

use super::*;

impl World {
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
        if let Some(id) = self.grippers[s].held {
            let o = &self.objects[id.index()];
            let com = self.object_pose(id).transform_point(o.com);
            force += grav * o.mass;
            torque += (com - sp.translation).cross(grav * o.mass);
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
