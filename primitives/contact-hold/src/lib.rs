//! `ContactHold`: compliant, taxonomy 5 (contact without motion) and 13 (contact without motion
//! between two objects).
//!
//! Moves the tool of arm `arm` along `axis` (arm base frame, default −z: down onto the table)
//! under explicit force control until contact (`contact_threshold`), then holds `force` along
//! `axis` for `hold_ms`, or until halted with `hold_ms: -1`. In a `Parallel` beside a `Grasp` on
//! the same arm this is the paper's compliant grasp: the gripper closes while the force
//! controller holds the contact with the table.
//!
//! Fails on: no contact within `max_travel` or `timeout_ms`; the contact lost during the hold; an
//! F/T sensor error, saturation or stale stream; the force rising past `force_limit`; a controller
//! or host safety stop. Success and failure release the force control; halt releases it and
//! stops the arm.

use bt_plugin_api::compliant::{
    check_sensor, force_limits as limits, frame_for_axis, make_safe, stop_message,
};
use bt_plugin_api::prelude::*;
use bt_plugin_api::stateful::{self, StatefulAction};
use std::time::Duration;

/// The contact-hold primitive.
#[derive(Debug, Default)]
pub struct ContactHold {
    run: Option<Run>,
}

/// The state of a running action, between ticks.
#[derive(Debug)]
pub struct Run {
    arm: String,
    force: f64,
    max_travel: f64,
    hold: Option<Duration>,
    deadline: Duration,
    timeout_ms: i64,
    /// Set once contact is made: when.
    contact_at: Option<Duration>,
}

impl StatefulAction for ContactHold {
    type Run = Run;
    const NAME: &'static str = "contact-hold";

    fn finish(ctx: &mut PrimitiveContext<'_>, run: &Run) {
        let _ = ctx.force(&run.arm).release();
    }

    fn stop(ctx: &mut PrimitiveContext<'_>, run: &Run) {
        make_safe(ctx, &run.arm);
    }

    fn start(ctx: &mut PrimitiveContext<'_>) -> Result<Run, String> {
        let e = |x: ApiError| x.to_string();
        let arm = ctx.input_str("arm").map_err(e)?;
        let axis = ctx.input_vec3("axis").map_err(e)?;
        let force = ctx.input_f64("force").map_err(e)?;
        let threshold = ctx.input_f64("contact_threshold").map_err(e)?;
        let approach_speed = ctx.input_f64("approach_speed").map_err(e)?;
        let max_travel = ctx.input_f64("max_travel").map_err(e)?;
        let hold_ms = ctx.input_i64("hold_ms").map_err(e)?;
        let timeout_ms = ctx.input_i64("timeout_ms").map_err(e)?;
        let force_limit = ctx.input_f64("force_limit").map_err(e)?;
        let tare = ctx.input_bool("tare").map_err(e)?;
        if !(force > threshold && threshold > 0.0) {
            return Err(format!(
                "port `force` ({force} N) must exceed `contact_threshold` ({threshold} N) > 0"
            ));
        }
        if force_limit <= force {
            return Err(format!(
                "port `force_limit` ({force_limit} N) must exceed `force` ({force} N)"
            ));
        }
        if tare {
            ctx.ft(&arm)
                .bias()
                .map_err(|x| format!("F/T sensor fault: cannot tare: {x}"))?;
        }
        let mut task = ForceTask::new(frame_for_axis(axis))
            .force(2, -force)
            .force_limit(force_limit)
            .stop_on_displacement(Vec3::new(0.0, 0.0, -1.0), max_travel);
        task.limits = limits(approach_speed, max_travel);
        task.stop.contact_threshold_on = threshold;
        task.stop.contact_threshold_off = threshold / 2.0;
        ctx.force(&arm)
            .start(&task)
            .map_err(|x| format!("force task refused: {x}"))?;
        ctx.debug(&format!(
            "arm `{arm}`: moving along ({:.3}, {:.3}, {:.3}) until contact, then holding {force} N",
            axis.x, axis.y, axis.z
        ));
        Ok(Run {
            arm,
            force,
            max_travel,
            hold: (hold_ms >= 0).then(|| Duration::from_millis(hold_ms as u64)),
            deadline: ctx.now() + Duration::from_millis(timeout_ms.max(0) as u64),
            timeout_ms,
            contact_at: None,
        })
    }

    fn poll(ctx: &mut PrimitiveContext<'_>, r: &mut Run) -> Result<Status, String> {
        check_sensor(ctx, &r.arm)?;
        let s = ctx
            .force(&r.arm)
            .state()
            .map_err(|e| format!("force state: {e}"))?;
        if !s.is_active() {
            return Err("the force task was released by someone else".into());
        }
        if let Some(kind) = s.stopped() {
            return Err(if kind == BtStopKind::DISPLACEMENT_REACHED {
                if s.in_contact() {
                    format!(
                        "the surface gave way: travelled {:.1} mm",
                        r.max_travel * 1000.0
                    )
                } else {
                    format!(
                        "no contact within {:.1} mm of travel",
                        r.max_travel * 1000.0
                    )
                }
            } else {
                stop_message(&s)
            });
        }
        let now = ctx.now();
        match r.contact_at {
            None => {
                if s.in_contact() {
                    r.contact_at = Some(now);
                    let pose = ctx
                        .arm(&r.arm)
                        .tool_pose()
                        .map_err(|e| format!("arm fault: {e}"))?;
                    let _ = ctx.output("contact_pose", pose);
                    let _ = ctx.output("travel", -s.displacement[2]);
                    ctx.info(&format!(
                        "contact after {:.2} mm; holding {} N",
                        -s.displacement[2] * 1000.0,
                        r.force
                    ));
                    Ok(Status::Running)
                } else if now >= r.deadline {
                    Err(format!("no contact after {} ms", r.timeout_ms))
                } else {
                    Ok(Status::Running)
                }
            }
            Some(since) => {
                if !s.in_contact() {
                    return Err(format!(
                        "contact lost during the hold (force {:.2} N)",
                        s.contact_force
                    ));
                }
                let _ = ctx.output("contact_force", s.contact_force);
                match r.hold {
                    Some(h) if now.saturating_sub(since) >= h => Ok(Status::Success),
                    _ => Ok(Status::Running),
                }
            }
        }
    }
}

impl Primitive for ContactHold {
    fn manifest() -> Manifest {
        Manifest::action("ContactHold")
            .doc("Moves along an axis under force control until contact, then holds a set force for a set time, or until halted (compliant).")
            .taxonomy(&[5, 13])
            .control_mode(ControlMode::Compliant)
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role: left or right"))
            .port(PortDecl::input("axis", PortType::Vec3).default(Vec3::new(0.0, 0.0, -1.0)).non_zero().doc("direction of motion and push, arm base frame (default down)"))
            .port(PortDecl::input("force", PortType::Float).default(5.0).positive().max(500.0).doc("contact force to hold along `axis`, N (within the sensor range and the cell limit)"))
            .port(PortDecl::input("contact_threshold", PortType::Float).default(1.0).positive().doc("contact is declared above this force, N (released below half of it)"))
            .port(PortDecl::input("approach_speed", PortType::Float).default(0.002).positive().max(0.01).doc("speed in free space, m/s, at most 0.01 (it sets the impact force)"))
            .port(PortDecl::input("max_travel", PortType::Float).default(0.02).positive().doc("fail if no contact within this travel, m"))
            .port(PortDecl::input("hold_ms", PortType::Int).default(1000i64).min(-1.0).doc("hold the contact this long, ms; -1 = until halted (beside a grasp)"))
            .port(PortDecl::input("timeout_ms", PortType::Int).default(15_000i64).non_negative().doc("fail if no contact after this long, ms"))
            .port(PortDecl::input("force_limit", PortType::Float).default(20.0).positive().max(500.0).doc("fail if the force exceeds this, N (capped by the cell's limit)"))
            .port(PortDecl::input("tare", PortType::Bool).default(true).doc("bias the F/T sensor at the start; the tool must be in free space (set false when starting in contact)"))
            .port(PortDecl::output("contact_pose", PortType::Pose).doc("tool pose at contact (base frame)"))
            .port(PortDecl::output("travel", PortType::Float).doc("distance moved before contact, m"))
            .port(PortDecl::output("contact_force", PortType::Float).doc("the held contact force, N (updated while holding)"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(ContactHold::default())
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        stateful::tick::<Self>(&mut self.run, ctx)
    }

    fn halt(&mut self, ctx: &mut PrimitiveContext<'_>) {
        stateful::halt::<Self>(&mut self.run, ctx);
    }
}

bt_plugin_api::export_primitives!(ContactHold);
