//! Helpers shared by compliant primitives: a task frame from an axis, force-task limits, the
//! F/T sensor checks, the messages for force-task stops, and the safe stop.
//!
//! They live in the SDK, not in a primitive crate, so that no primitive depends on another.

use crate::abi::{BtForceLimits, BtStopKind};
use crate::math::{Pose, Quat, Vec3};
use crate::primitive::{ForceState, PrimitiveContext, SensorStatus};

/// The task frame whose +z is `-axis`, so a setpoint `-f` on z pushes with `f` along `axis`.
pub fn frame_for_axis(axis: Vec3) -> Pose {
    let n = axis.norm();
    let u = axis.scale(-1.0 / n);
    let z = Vec3::new(0.0, 0.0, 1.0);
    let c = z.dot(&u);
    let q = if c < -1.0 + 1e-12 {
        Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), std::f64::consts::PI)
    } else {
        Quat::from_axis_angle(z.cross(&u), c.clamp(-1.0, 1.0).acos())
    };
    Pose::new(Vec3::ZERO, q)
}

/// The controller's default saturations, with this approach speed and a perturbation bound
/// large enough for `travel`.
pub fn force_limits(approach_speed: f64, travel: f64) -> BtForceLimits {
    BtForceLimits {
        use_default: 0,
        max_speed: [0.01, 0.01, 0.01, 0.1, 0.1, 0.1],
        approach_speed: [
            approach_speed,
            approach_speed,
            approach_speed,
            0.02,
            0.02,
            0.02,
        ],
        max_translation: (travel + 0.005).max(0.02),
        max_rotation: 0.1,
    }
}

/// Checks the arm's F/T sensor: an error (a stale reading is one: the host refuses it),
/// saturation or a stream the driver calls stale is a failure message.
pub fn check_sensor(ctx: &PrimitiveContext<'_>, arm: &str) -> Result<(), String> {
    let r = ctx
        .ft(arm)
        .read()
        .map_err(|e| format!("F/T sensor fault: {e}"))?;
    match r.status {
        SensorStatus::Ok => {}
        SensorStatus::Saturated(mask) => {
            let names: Vec<&str> = ["fx", "fy", "fz", "tx", "ty", "tz"]
                .iter()
                .enumerate()
                .filter(|(k, _)| mask & (1 << k) != 0)
                .map(|(_, n)| *n)
                .collect();
            return Err(format!(
                "F/T sensor saturated on {} (reading at the end of its range)",
                names.join(", ")
            ));
        }
        SensorStatus::Stale => return Err("F/T sensor stream is stale".into()),
    }
    // The reading's age is the host's to judge, with the cell's bound (`runtime.ft_stale_ms`):
    // a read older than that is an error above, and the role's protective stop has latched.
    Ok(())
}

/// Why a latched force-task stop is a failure.
pub fn stop_message(s: &ForceState) -> String {
    match s.stop {
        BtStopKind::FORCE_LIMIT => format!("force limit: the force reached {:.1} N", s.stop_value),
        BtStopKind::CONTROLLER_FAULT => {
            "force controller fault (a sensor reading beyond its range or a non-finite input)"
                .into()
        }
        BtStopKind::HOST_SAFETY => {
            "the host stopped the force task (a device fault or a workspace/safety limit)".into()
        }
        BtStopKind::TIMEOUT => "the force task timed out".into(),
        other => format!("the force task stopped ({})", other.0),
    }
}

/// Releases the force control and stops the arm (best effort).
pub fn make_safe(ctx: &PrimitiveContext<'_>, arm: &str) {
    let _ = ctx.force(arm).release();
    let _ = ctx.arm(arm).stop();
}

/// Metres to millimetres, for messages.
pub fn mm(x: f64) -> f64 {
    x * 1000.0
}
