//! `Approach`: position mode, taxonomy 2, 10 and 11.
//!
//! Moves the tool of arm `arm` (with or without a gripped object) to `offset` expressed in the
//! frame of the tracked body `object` (empty: the arm's base frame), e.g. 50 mm above the pin,
//! and succeeds once the motion is done and the tool is within `tolerance` / `angle_tolerance`.
//! With `object_orientation: false` only the tracked *position* is used: `offset` is then
//! expressed in axes parallel to the arm's base frame, placed at the tracked origin, so the
//! tracker's orientation error (up to ±0.05 rad) neither tilts the tool nor swings the offset
//! (50 mm above the object, 0.05 rad would shift the target by 2.5 mm).
//! With `from_current: true` (and no `object`) the target is relative to the tool's current
//! pose: its position plus `offset`'s position (base-frame axes), `offset`'s rotation applied in
//! the base frame to the current orientation (identity keeps it): "lift 5 mm" is
//! `offset: [0, 0, 0.005, 0, 0, 0]`.
//! The host checks the motion against the cell's collision model; `plan` says what to do
//! when the straight line collides (`auto`: plan a path around, the default; `never`: fail;
//! `always` plans every move). A planned move is time-optimal under the joints' limits with
//! the tool at most at `speed`.
//! Fails on: a refused or unreachable target, a collision with no planned way around, a lost or unknown tracked body, `timeout_ms`,
//! an arm fault. Halt stops the arm.

use bt_plugin_api::prelude::*;
use bt_plugin_api::stateful::{self, StatefulAction};
use std::time::Duration;

/// The approach primitive.
#[derive(Debug, Default)]
pub struct Approach {
    motion: Option<Motion>,
}

#[derive(Debug)]
/// The state of a running approach, between ticks.
pub struct Motion {
    arm: String,
    id: CommandId,
    target: Pose,
    deadline: Duration,
    tolerance: f64,
    angle_tolerance: f64,
}

impl StatefulAction for Approach {
    type Run = Motion;
    const NAME: &'static str = "approach";

    fn stop(ctx: &mut PrimitiveContext<'_>, m: &Motion) {
        let _ = ctx.arm(&m.arm).stop();
    }

    fn poll(ctx: &mut PrimitiveContext<'_>, m: &mut Motion) -> Result<Status, String> {
        let status = ctx
            .arm(&m.arm)
            .status(m.id)
            .map_err(|e| format!("arm fault: {e}"))?;
        match status {
            CommandStatus::Pending | CommandStatus::Running => {
                if ctx.now() >= m.deadline {
                    return Err("timed out before reaching the target".into());
                }
                Ok(Status::Running)
            }
            CommandStatus::Done => {
                let pose = ctx
                    .arm(&m.arm)
                    .tool_pose()
                    .map_err(|e| format!("arm fault: {e}"))?;
                let (d, a) = (pose.distance_to(&m.target), pose.angle_to(&m.target));
                let _ = ctx.output("reached", pose);
                if d <= m.tolerance && a <= m.angle_tolerance {
                    Ok(Status::Success)
                } else {
                    Err(format!(
                        "stopped {:.2} mm / {a:.4} rad from the target",
                        d * 1000.0
                    ))
                }
            }
            CommandStatus::Failed(e) => Err(format!("arm fault: {e}")),
            CommandStatus::Cancelled => Err("the motion was cancelled".into()),
        }
    }

    fn start(ctx: &mut PrimitiveContext<'_>) -> Result<Motion, String> {
        let e = |x: ApiError| x.to_string();
        let arm = ctx.input_str("arm").map_err(e)?;
        let object = ctx.input_str("object").map_err(e)?;
        let offset = ctx.input_pose("offset").map_err(e)?;
        let speed = ctx.input_f64("speed").map_err(e)?;
        let tolerance = ctx.input_f64("tolerance").map_err(e)?;
        let angle_tolerance = ctx.input_f64("angle_tolerance").map_err(e)?;
        let timeout_ms = ctx.input_i64("timeout_ms").map_err(e)?;
        let use_orientation = ctx.input_bool("object_orientation").map_err(e)?;
        let from_current = ctx.input_bool("from_current").map_err(e)?;
        let plan_text = ctx.input_str("plan").map_err(e)?;
        // The manifest's one_of already refused anything else at load.
        let plan = PlanMode::parse(&plan_text).unwrap_or(PlanMode::Auto);
        let target = if from_current {
            if !object.is_empty() {
                return Err(
                    "`from_current` moves relative to the tool; leave `object` empty".into(),
                );
            }
            let now = ctx
                .arm(&arm)
                .tool_pose()
                .map_err(|x| format!("arm fault: {x}"))?;
            Pose::new(
                now.position + offset.position,
                offset.orientation * now.orientation,
            )
        } else if object.is_empty() {
            offset
        } else {
            let tracked = ctx
                .tracker()
                .pose(&object)
                .map_err(|x| format!("tracker: {x}"))?;
            if !tracked.valid {
                return Err(format!("tracker lost `{object}`"));
            }
            let base = ctx.arm(&arm).base_pose().map_err(e)?;
            let in_base = base.inverse() * tracked.pose;
            if use_orientation {
                in_base * offset
            } else {
                // Base-frame axes at the tracked origin.
                Pose::new(in_base.position + offset.position, offset.orientation)
            }
        };
        let id = ctx
            .arm(&arm)
            .move_planned(&target, &CartesianProfile::speed(speed), plan)
            .map_err(|x| format!("target refused: {x}"))?;
        ctx.debug(&format!(
            "moving arm `{arm}` to ({:.4}, {:.4}, {:.4})",
            target.position.x, target.position.y, target.position.z
        ));
        Ok(Motion {
            arm,
            id,
            target,
            deadline: ctx.now() + Duration::from_millis(timeout_ms.max(0) as u64),
            tolerance,
            angle_tolerance,
        })
    }
}

impl Primitive for Approach {
    fn manifest() -> Manifest {
        Manifest::action("Approach")
            .doc("Moves the tool to a pose given in a tracked object's frame (position mode); succeeds within tolerance.")
            .taxonomy(&[2, 10, 11])
            .control_mode(ControlMode::Position)
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role: left or right"))
            .port(PortDecl::input("object", PortType::String).default("").doc("tracked body whose frame `offset` is in; empty = the arm's base frame"))
            .port(PortDecl::input("offset", PortType::Pose).default(Pose::IDENTITY).doc("target tool pose in the object's frame (e.g. 50 mm above the pin)"))
            .port(PortDecl::input("object_orientation", PortType::Bool).default(true).doc("use the tracked orientation; false = only the tracked position, `offset` in base-frame axes at it"))
            .port(PortDecl::input("from_current", PortType::Bool).default(false).doc("`offset` is relative to the current tool pose (position in base-frame axes, rotation applied in the base frame)"))
            .port(PortDecl::input("plan", PortType::String).default("auto").one_of(&["auto", "always", "never"]).doc("auto: the straight line when it is free, else a collision-free planned path; always: plan; never: only the straight line (refused when it collides)"))
            .port(PortDecl::input("speed", PortType::Float).default(0.05).positive().doc("tool linear speed, m/s (refused above the arm's limit)"))
            .port(PortDecl::input("tolerance", PortType::Float).default(0.001).positive().doc("position tolerance, m"))
            .port(PortDecl::input("angle_tolerance", PortType::Float).default(0.01).positive().doc("orientation tolerance, rad"))
            .port(PortDecl::input("timeout_ms", PortType::Int).default(10_000i64).non_negative().doc("fail if not there after this long, ms"))
            .port(PortDecl::output("reached", PortType::Pose).doc("the tool pose reached (base frame)"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(Approach::default())
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        stateful::tick::<Self>(&mut self.motion, ctx)
    }

    fn halt(&mut self, ctx: &mut PrimitiveContext<'_>) {
        stateful::halt::<Self>(&mut self.motion, ctx);
    }
}

bt_plugin_api::export_primitives!(Approach);
