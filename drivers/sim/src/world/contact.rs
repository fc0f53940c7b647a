//! Contact: the obstacles, the broad phase, and the penalty-contact physics of one period
//! (springs, damping, Coulomb friction, the tool bodies on their series compliance).

use super::*;

impl World {
    pub(super) fn obstacle_pose(&self, o: Obstacle) -> (GPose, Option<usize>) {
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

    pub(super) fn query(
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
    pub(super) fn broad_phase(&mut self) {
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
                let probe_material = match held {
                    Some(id) if on_object => Material::of(id),
                    _ => Material::Pad,
                };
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
                    // Every pair the rules above let through is one; a pair that is not cannot
                    // touch.
                    let Some(pair) = ContactPair::between(probe_material, o.material()) else {
                        continue;
                    };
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
                            pair,
                        });
                    }
                }
            }
        }
        self.active = active;
        self.scratch = out;
    }

    pub(super) fn physics(&mut self, dt: f64) {
        self.broad_phase();
        let cc = self.cfg.compliance;
        let kc = self.cfg.contact;
        // Which bodies are dynamic this period.
        let mut dynamic = [false; 2];
        let mut coupled = [false; 2];
        let mut count = [0usize; 2];
        // The stiffest pair each body touches: the substeps are sized for it.
        let mut stiffest = [0.0f64; 2];
        let pair_params = ContactPair::ALL.map(|p| kc.pair(p));
        for a in &self.active {
            let k = pair_params[a.pair as usize].stiffness;
            dynamic[a.body] = true;
            count[a.body] += 1;
            stiffest[a.body] = stiffest[a.body].max(k);
            if let (_, Some(other)) = self.obstacle_pose(a.obstacle) {
                dynamic[other] = true;
                coupled[a.body] = true;
                coupled[other] = true;
                count[other] += 1;
                stiffest[other] = stiffest[other].max(k);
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
        // Substeps: ω·h ≤ omega_h with ω² = (k_spring + N·k_stiffest)/m_eff.
        let mut omega2: f64 = 0.0;
        for s in 0..2 {
            if dynamic[s] {
                let m_eff = if coupled[s] { cc.mass / 2.0 } else { cc.mass };
                let k =
                    cc.axial_stiffness.max(cc.lateral_stiffness) + count[s] as f64 * stiffest[s];
                omega2 = omega2.max(k / m_eff);
            }
        }
        let nsub = ((dt * omega2.sqrt() / kc.omega_h).ceil() as u32).clamp(1, kc.max_substeps);
        let h = dt / nsub as f64;
        self.substeps += nsub as u64;
        let m = cc.mass;
        // Per pair: (stiffness, friction, normal damping 2·ζ·√(k·m)).
        let pair_contact = pair_params.map(|pp| {
            let damping = 2.0 * kc.damping_ratio * (pp.stiffness * m).sqrt();
            (pp.stiffness, pp.friction, damping)
        });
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
            let f_start = (k - 1) as f64 / nsub as f64;
            let mut xn = [V3::ZERO; 2];
            // Per body: damping matrix (spring + contacts) and explicit force; coupling block.
            let mut dmat = [Matrix3::<f64>::zeros(); 2];
            let mut fexp = [Vector3::<f64>::zeros(); 2];
            let mut dcouple = Matrix3::<f64>::zeros();
            for s in 0..2 {
                let b = &self.bodies[s];
                xn[s] = b.xn0 + (b.xn - b.xn0) * f;
                if dynamic[s] {
                    // The spring's anchor where the body is, at the substep's start: with the
                    // anchor at its end the body settled one substep ahead of the tool, and
                    // the sensor read a drag of k·v·h (4 N at 0.2 m/s) in free motion.
                    let anchor = b.xn0 + (b.xn - b.xn0) * f_start;
                    dmat[s] = cw[s];
                    fexp[s] = kw[s] * n(anchor - b.x) + cw[s] * n(b.vn);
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
                let (k_contact, mu, c_contact) = pair_contact[ap.pair as usize];
                for lc in &out {
                    let vrel = bv - v_obs;
                    let vn = vrel.dot(lc.normal);
                    let fnorm = k_contact * lc.depth - c_contact * vn;
                    if fnorm <= 0.0 {
                        continue;
                    }
                    let vt = vrel - lc.normal * vn;
                    let cf = mu * fnorm
                        / (vt.length_squared() + kc.regularization_velocity.powi(2)).sqrt();
                    // D = c_f·I + (c_n − c_f)·n·nᵀ
                    let nn = n(lc.normal);
                    let d = eye * cf + nn * nn.transpose() * (c_contact - cf);
                    let fspring = nn * (k_contact * lc.depth);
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
}
