//! A plugin's `BtForceTask` as a typed [`ForceTaskRequest`]. Only the shape is checked here
//! (known mode codes, durations that are durations); the limits are the cell's job.

use super::error::{HostError, HostResult};
use crate::cell::ForceTaskRequest;
use crate::convert::{pose_from_bt, vec3_from_bt};
use bt_plugin_api::abi::{BtAxisModeKind, BtCode, BtForceTask, BtGainsKind};
use force_control::{
    AdaptiveGains, Admittance, Axis, AxisMode, DisplacementReached, DropAmount, DropReference,
    ForceDrop, ForceGains, ForceReached, ForceTask,
};
use nalgebra::Vector6;
use std::time::Duration;

fn bad(message: String) -> HostError {
    HostError::new(BtCode::BAD_ARGUMENT, message)
}

/// Durations from a plugin are untrusted: NaN, infinite or huge ones are a bad argument.
fn secs(x: f64, what: &str) -> HostResult<Duration> {
    Duration::try_from_secs_f64(x.max(0.0))
        .map_err(|_| bad(format!("force task: `{what}` = {x} s is not a duration")))
}

pub(crate) fn force_task_from_bt(t: &BtForceTask) -> HostResult<ForceTaskRequest> {
    let mut frame =
        pose_from_bt(&t.frame).ok_or_else(|| bad("task frame is not a finite pose".into()))?;
    // The frame's position is the centre of compliance (tool frame), not a base-frame origin.
    let centre = frame.translation.vector;
    frame.translation.vector = nalgebra::Vector3::zeros();
    let mut task = ForceTask::default()
        .with_frame(frame)
        .with_compliance_centre(centre);
    for (i, a) in t.axes.iter().enumerate() {
        let mode = match a.kind {
            BtAxisModeKind::POSITION => AxisMode::Position,
            BtAxisModeKind::FORCE => AxisMode::Force {
                setpoint: a.setpoint,
            },
            BtAxisModeKind::ADMITTANCE => AxisMode::Admittance(Admittance {
                mass: a.mass,
                damping: a.damping,
                stiffness: a.stiffness,
                setpoint: a.setpoint,
            }),
            other => return Err(bad(format!("axis {i}: unknown mode code {}", other.0))),
        };
        task = task.with_axis(Axis::ALL[i], mode);
    }
    task.gains = match t.gains.kind {
        BtGainsKind::FIXED => ForceGains::Fixed {
            kp: Vector6::from_column_slice(&t.gains.kp),
            kv: Vector6::from_column_slice(&t.gains.kv),
        },
        BtGainsKind::ADAPTIVE => ForceGains::Adaptive(AdaptiveGains {
            bandwidth: t.gains.bandwidth,
            derivative_time: t.gains.derivative_time,
            ..AdaptiveGains::default()
        }),
        _ => ForceGains::default(),
    };
    if t.limits.use_default == 0 {
        task.limits.max_speed = Vector6::from_column_slice(&t.limits.max_speed);
        task.limits.approach_speed = Vector6::from_column_slice(&t.limits.approach_speed);
        task.limits.max_translation = t.limits.max_translation;
        task.limits.max_rotation = t.limits.max_rotation;
    }
    let s = &t.stop;
    if s.contact_threshold_on > 0.0 {
        task.contact.threshold_on = s.contact_threshold_on;
    }
    if s.contact_threshold_off > 0.0 {
        task.contact.threshold_off = s.contact_threshold_off;
    }
    if s.contact_dwell_s > 0.0 {
        task.contact.dwell = secs(s.contact_dwell_s, "contact_dwell_s")?;
    }
    task.stop.force_reached = (s.force_reached != 0).then_some(ForceReached {
        tolerance: s.force_reached_tolerance,
        hold: secs(s.force_reached_hold_s, "force_reached_hold_s")?,
    });
    task.stop.displacement = (s.displacement != 0).then_some(DisplacementReached {
        direction: vec3_from_bt(&s.displacement_direction),
        distance: s.displacement_distance,
    });
    task.stop.force_drop = (s.force_drop != 0).then_some(ForceDrop {
        amount: if s.force_drop_relative != 0 {
            DropAmount::Relative(s.force_drop_amount)
        } else {
            DropAmount::Absolute(s.force_drop_amount)
        },
        reference: if s.force_drop_from_peak != 0 {
            DropReference::Peak
        } else {
            DropReference::Setpoint
        },
    });
    // 0 means "the cell's limit"; the cell caps whatever is given.
    task.stop.force_limit = (s.force_limit > 0.0).then_some(s.force_limit);
    task.stop.timeout = if s.timeout_s > 0.0 {
        Some(secs(s.timeout_s, "timeout_s")?)
    } else {
        None
    };
    let reference_velocity = Vector6::from_column_slice(&t.reference_velocity);
    if !reference_velocity.iter().all(|v| v.is_finite()) {
        return Err(bad("reference velocity is not finite".into()));
    }
    Ok(ForceTaskRequest {
        task,
        reference_velocity,
    })
}
