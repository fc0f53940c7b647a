//! The grippers: finger motion, the pads' contact with what they close on (squaring,
//! width), grasps that settle, slip and pivot in the pads, and release.

use super::*;

impl World {
    pub(super) fn step_gripper(&mut self, side: usize, dt: f64) {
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
    pub(super) fn pad_overlap(
        &self,
        id: ObjectId,
        in_tool: &GPose,
        side: usize,
    ) -> Option<(V3, f64, f64)> {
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
    pub(super) fn squared_in_pads(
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
        let on_table = match id {
            ObjectId::Pin => ContactPair::PinTable,
            ObjectId::Stick => ContactPair::StickTable,
        };
        let resist = self.cfg.contact.pair(on_table).friction * o.mass * GRAVITY * half_length;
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

    pub(super) fn object_probes_world(&self, id: ObjectId) -> Vec<(V3, f64)> {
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

    pub(super) fn object_supported(&mut self, id: ObjectId) -> bool {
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

    pub(super) fn drop_object(&mut self, id: ObjectId) {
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
    pub(super) fn settle_grasps(&mut self) {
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
    pub(super) fn held_object_clear(&mut self, id: ObjectId, pose: &GPose) -> bool {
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

    pub(super) fn check_slip(&mut self) {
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
    pub(super) fn pivot_grasps(&mut self) {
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
}
