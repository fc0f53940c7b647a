//! Scripted scenarios shared by the tests and the examples: the paper's behaviour checks
//! (plain insertion, edge finding, hole drop) run with a minimal force loop of their own.

use crate::{ObjectId, Side, SimCell, SimConfig};
use driver_api::{Arm, CartesianProfile, ForceTorqueSensor, Pose, pose_from_xyz_rpy};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;
use std::time::Duration;

/// How far the pin's tip protrudes beyond the fingertips in the scenarios, m.
pub const PIN_PROTRUSION: f64 = 0.020;

/// Where the scenarios put the stick: in front of the left arm, on the table.
pub fn stick_pose_for_left_arm() -> Pose {
    pose_from_xyz_rpy([0.42, 0.25, 0.010], [0.0; 3])
}

/// A cell with the pin in the left gripper pointing down (tip `PIN_PROTRUSION` below the
/// fingertips) and the stick on the table in front of the left arm.
pub fn insertion_cell(seed: u64) -> SimCell {
    let cell = SimCell::new(SimConfig::paper(), seed).expect("paper config");
    cell.set_object_pose(ObjectId::Stick, &stick_pose_for_left_arm());
    let in_tool = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, PIN_PROTRUSION),
        UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
    );
    cell.place_in_gripper(Side::Left, ObjectId::Pin, &in_tool, 40.0);
    cell
}

/// Tool pose (left base frame, pointing down) that puts the pin tip at `tip_world`.
pub fn tool_for_tip(cell: &SimCell, tip_world: Vector3<f64>) -> Pose {
    let base = cell.base_pose(Side::Left);
    let tool_world = pose_from_xyz_rpy(
        [tip_world.x, tip_world.y, tip_world.z + PIN_PROTRUSION],
        [PI, 0.0, 0.0],
    );
    base.inverse() * tool_world
}

fn run_to_done(
    cell: &SimCell,
    arm: &mut dyn Arm,
    target: &Pose,
    speed: f64,
    max: Duration,
) -> bool {
    let id = arm
        .move_cartesian(target, &CartesianProfile::with_speed(&arm.limits(), speed))
        .expect("move accepted");
    let t_end = cell.now() + max;
    while cell.now() < t_end {
        cell.advance(Duration::from_millis(10));
        if arm.status(id).is_finished() {
            return arm.status(id).is_done();
        }
    }
    false
}

/// Result of a plain position-controlled insertion.
#[derive(Debug, Clone, Copy)]
pub struct InsertionOutcome {
    /// Pin tip height relative to the stick's top face at the end (negative = inside), m.
    pub tip_below_top: f64,
    /// Largest |F| the left sensor read (after bias) during the descent, N.
    pub max_force: f64,
    /// The sensor saturated at some point.
    pub saturated: bool,
}

impl InsertionOutcome {
    /// The pin went down into the hole (at least 5 mm).
    pub fn inserted(&self) -> bool {
        self.tip_below_top < -0.005
    }
}

/// Moves the pin over hole 1 offset by `(ex, ey)`, then straight down by 15 mm at 10 mm/s
/// under plain position control (commanded tip 10 mm below the top face).
pub fn plain_insertion(seed: u64, ex: f64, ey: f64) -> InsertionOutcome {
    let cell = insertion_cell(seed);
    let mut arm = cell.boxed_arm(Side::Left);
    let mut ft = cell.boxed_ft(Side::Left);
    let hole = cell.hole_position(1).expect("hole 1");
    let above = tool_for_tip(&cell, hole + Vector3::new(ex, ey, 0.005));
    assert!(run_to_done(
        &cell,
        arm.as_mut(),
        &above,
        0.2,
        Duration::from_secs(10)
    ));
    cell.advance(Duration::from_millis(200));
    ft.bias().expect("bias");
    let down = tool_for_tip(&cell, hole + Vector3::new(ex, ey, -0.010));
    let id = arm
        .move_cartesian(&down, &CartesianProfile::with_speed(&arm.limits(), 0.01))
        .expect("move accepted");
    let mut max_force: f64 = 0.0;
    let mut saturated = false;
    for _ in 0..2500 {
        cell.advance(Duration::from_millis(1));
        let r = ft.read().expect("read");
        max_force = max_force.max(r.wrench.force.norm());
        saturated |= !matches!(r.status, driver_api::SensorStatus::Ok);
        if arm.status(id).is_finished() {
            break;
        }
    }
    cell.advance(Duration::from_millis(200));
    InsertionOutcome {
        tip_below_top: cell.pin_tip().z - hole.z,
        max_force,
        saturated,
    }
}

/// A minimal explicit force loop on world z (the scenarios' own, not the force-control
/// service): each period `z += T·sat(kp·(f_ref − f_meas))`, while x/y follow `xy(t)`.
pub struct ForceSlide {
    pub cell: SimCell,
    arm: Box<dyn Arm>,
    ft: Box<dyn ForceTorqueSensor>,
    pub setpoint: Pose,
    kp: f64,
    vmax: f64,
}

impl ForceSlide {
    pub fn new(cell: SimCell, start: Pose) -> Self {
        let arm = cell.boxed_arm(Side::Left);
        let ft = cell.boxed_ft(Side::Left);
        Self {
            cell,
            arm,
            ft,
            setpoint: start,
            kp: 0.002,
            vmax: 0.01,
        }
    }

    pub fn move_to_start(&mut self) {
        let target = self.setpoint;
        assert!(run_to_done(
            &self.cell,
            self.arm.as_mut(),
            &target,
            0.2,
            Duration::from_secs(10)
        ));
        self.cell.advance(Duration::from_millis(200));
        self.ft.bias().expect("bias");
    }

    /// Pushing force along −z in the base frame (positive = pushing down), from the biased
    /// sensor reading. The tool points down, so the sensor's +z is world −z: the reaction of
    /// pushing down is read as −fz... in the sensor frame the tool side pushes the sensor up
    /// (towards the flange, sensor −z) with the contact force.
    pub fn push_force(&self) -> f64 {
        let r = self.ft.read().expect("read");
        -r.wrench.force.z
    }

    /// One period: force control on z towards `f_ref` (N, pushing down), xy moved by `dxy`.
    pub fn tick(&mut self, f_ref: f64, dxy: Vector3<f64>) {
        let dt = 0.001;
        let f = self.push_force();
        let v = (self.kp * (f_ref - f)).clamp(-self.vmax, self.vmax);
        self.setpoint.translation.vector += Vector3::new(dxy.x, dxy.y, -v * dt);
        self.arm.servo_cartesian(&self.setpoint).expect("servo");
        self.cell.advance(Duration::from_millis(1));
    }
}

/// Result of sliding over a hole.
#[derive(Debug, Clone, Copy)]
pub struct HoleDrop {
    /// Tip height relative to the top face while sliding on it, m.
    pub contact_z: f64,
    /// Tip x relative to the hole axis when the drop (0.3 mm below contact) was detected, m.
    pub detect_x: f64,
    pub detected_after: f64,
    /// Tip height relative to the top face after pushing 2 s more at 5 N, m.
    pub final_z: f64,
}

/// Slides the pin along the stick's middle axis from 20 mm before hole 1 at 6 mm/s with 3 N;
/// stops sliding when the tool has dropped 0.3 mm, then pushes with 5 N for 2 s.
pub fn hole_drop(seed: u64) -> HoleDrop {
    let cell = insertion_cell(seed);
    let hole = cell.hole_position(1).expect("hole");
    let start = tool_for_tip(&cell, hole + Vector3::new(-0.02, 0.0, 0.003));
    let mut s = ForceSlide::new(cell.clone(), start);
    s.move_to_start();
    for _ in 0..3000 {
        s.tick(3.0, Vector3::zeros());
    }
    let contact_z = cell.pin_tip().z - hole.z;
    let z_tool0 = s.setpoint.translation.z;
    let mut detected_after = f64::NAN;
    let mut detect_x = f64::NAN;
    for k in 0..8000 {
        s.tick(3.0, Vector3::new(0.006 * 0.001, 0.0, 0.0));
        if z_tool0 - s.setpoint.translation.z > 0.0003 {
            detected_after = k as f64 * 1e-3;
            detect_x = cell.pin_tip().x - hole.x;
            break;
        }
    }
    for _ in 0..2000 {
        s.tick(5.0, Vector3::zeros());
    }
    HoleDrop {
        contact_z,
        detect_x,
        detected_after,
        final_z: cell.pin_tip().z - hole.z,
    }
}

/// Result of sliding off an edge.
#[derive(Debug, Clone, Copy)]
pub struct EdgeSlide {
    /// Mean pushing force over the last 0.5 s on the top, N.
    pub force_before: f64,
    /// Smallest pushing force after the tip left the top, N.
    pub min_force_after: f64,
    /// How far the commanded tool went down after the edge (within 0.5 s), m.
    pub tool_drop: f64,
    /// Tip y relative to the stick's edge when the drop was detected (1 mm), m.
    pub edge_offset: f64,
    pub detected_after: f64,
}

/// Slides the pin across the stick (towards +y, between holes) at 6 mm/s with 3 N from 10 mm
/// inside the +y long edge, until the tool has dropped 1 mm.
pub fn edge_slide(seed: u64) -> EdgeSlide {
    let cell = insertion_cell(seed);
    let hole = cell.hole_position(1).expect("hole");
    let stick = cell.object_pose(ObjectId::Stick);
    let edge_y = stick.translation.y + 0.025;
    let start_tip = Vector3::new(hole.x + 0.025, edge_y - 0.010, hole.z + 0.003);
    let mut s = ForceSlide::new(cell.clone(), tool_for_tip(&cell, start_tip));
    s.move_to_start();
    for _ in 0..3000 {
        s.tick(3.0, Vector3::zeros());
    }
    let mut hist = Vec::new();
    let z0 = s.setpoint.translation.z;
    let mut detected = None;
    for k in 0..6000 {
        s.tick(3.0, Vector3::new(0.0, 0.006 * 0.001, 0.0));
        hist.push(s.push_force());
        if detected.is_none() && z0 - s.setpoint.translation.z > 0.001 {
            detected = Some((k, cell.pin_tip().y - edge_y));
            break;
        }
    }
    let (k, edge_offset) = detected.unwrap_or((usize::MAX, f64::NAN));
    let on_top = &hist[..hist.len().saturating_sub(600).max(1)];
    let tail = &on_top[on_top.len().saturating_sub(500)..];
    let force_before = tail.iter().sum::<f64>() / tail.len() as f64;
    let after = &hist[hist.len().saturating_sub(600)..];
    let min_force_after = after.iter().cloned().fold(f64::INFINITY, f64::min);
    let z_det = s.setpoint.translation.z;
    for _ in 0..500 {
        s.tick(3.0, Vector3::zeros());
    }
    EdgeSlide {
        force_before,
        min_force_after,
        tool_drop: z0 - s.setpoint.translation.z.min(z_det),
        edge_offset,
        detected_after: k as f64 * 1e-3,
    }
}
