//! `Release`: position mode, taxonomy 3.
//!
//! Opens the gripper of role `arm` to `width` at `speed`, then retracts the tool by `distance`
//! along the approach axis (back along the tool's z axis, i.e. away from what it holds; or along
//! `retract_direction` in the arm's base frame if that is set) at `retract_speed`. Succeeds when
//! both are done, and writes the retracted pose.
//!
//! Fails on: a gripper fault or refusal, fingers blocked while opening, a refused retract (e.g.
//! a force task still running on the arm, a target outside the workspace), an arm fault, or
//! `timeout_ms`. Halt stops the fingers and the arm.

use bt_plugin_api::prelude::*;
use bt_plugin_api::stateful::{self, StatefulAction};
use std::time::Duration;

/// The release primitive.
#[derive(Debug, Default)]
pub struct Release {
    run: Option<Run>,
}

#[derive(Debug)]
enum Phase {
    Opening(CommandId),
    Retracting(CommandId),
}

#[derive(Debug)]
/// The state of a running release, between ticks.
pub struct Run {
    arm: String,
    phase: Phase,
    deadline: Duration,
}

impl Release {
    fn retract(ctx: &mut PrimitiveContext<'_>, arm: &str) -> Result<CommandId, String> {
        let e = |x: ApiError| x.to_string();
        let distance = ctx.input_f64("distance").map_err(e)?;
        let retract_speed = ctx.input_f64("retract_speed").map_err(e)?;
        let dir = ctx.input_vec3("retract_direction").map_err(e)?;
        let pose = ctx
            .arm(arm)
            .tool_pose()
            .map_err(|x| format!("arm fault: {x}"))?;
        let dir = if dir.norm() > 1e-9 {
            dir.scale(1.0 / dir.norm())
        } else {
            // Back along the approach axis: the tool's −z.
            pose.orientation.rotate(&Vec3::new(0.0, 0.0, -1.0))
        };
        let target = Pose::new(pose.position + dir.scale(distance), pose.orientation);
        ctx.arm(arm)
            .move_cartesian(&target, &CartesianProfile::speed(retract_speed))
            .map_err(|x| format!("retract refused: {x}"))
    }
}

impl StatefulAction for Release {
    type Run = Run;
    const NAME: &'static str = "release";

    fn stop(ctx: &mut PrimitiveContext<'_>, r: &Run) {
        let _ = ctx.gripper(&r.arm).stop();
        let _ = ctx.arm(&r.arm).stop();
    }

    fn start(ctx: &mut PrimitiveContext<'_>) -> Result<Run, String> {
        let e = |x: ApiError| x.to_string();
        let arm = ctx.input_str("arm").map_err(e)?;
        let width = ctx.input_f64("width").map_err(e)?;
        let speed = ctx.input_f64("speed").map_err(e)?;
        let timeout_ms = ctx.input_i64("timeout_ms").map_err(e)?;
        // The 2F-85 takes a force even to open; the smallest one.
        let id = ctx
            .gripper(&arm)
            .move_to(width, speed, 20.0)
            .map_err(|x| format!("gripper refused the command: {x}"))?;
        Ok(Run {
            arm,
            phase: Phase::Opening(id),
            deadline: ctx.now() + Duration::from_millis(timeout_ms.max(0) as u64),
        })
    }

    fn poll(ctx: &mut PrimitiveContext<'_>, r: &mut Run) -> Result<Status, String> {
        let timed_out = ctx.now() >= r.deadline;
        match r.phase {
            Phase::Opening(id) => {
                let g = ctx.gripper(&r.arm);
                match g.status(id).map_err(|x| format!("gripper fault: {x}"))? {
                    CommandStatus::Pending | CommandStatus::Running => {
                        if timed_out {
                            let _ = g.stop();
                            return Err("timed out while opening the gripper".into());
                        }
                        Ok(Status::Running)
                    }
                    CommandStatus::Failed(x) => Err(format!("gripper fault: {x}")),
                    CommandStatus::Cancelled => Err("the gripper command was cancelled".into()),
                    CommandStatus::Done => {
                        let s = g.state().map_err(|x| format!("gripper fault: {x}"))?;
                        if s.faulted {
                            return Err("gripper fault".into());
                        }
                        if s.object == ObjectDetection::ContactWhileOpening {
                            return Err(format!(
                                "the fingers were blocked while opening at {:.1} mm",
                                s.width * 1000.0
                            ));
                        }
                        let id = Self::retract(ctx, &r.arm)?;
                        r.phase = Phase::Retracting(id);
                        Ok(Status::Running)
                    }
                }
            }
            Phase::Retracting(id) => {
                let a = ctx.arm(&r.arm);
                match a.status(id).map_err(|x| format!("arm fault: {x}"))? {
                    CommandStatus::Pending | CommandStatus::Running => {
                        if timed_out {
                            let _ = a.stop();
                            return Err("timed out while retracting".into());
                        }
                        Ok(Status::Running)
                    }
                    CommandStatus::Failed(x) => Err(format!("arm fault: {x}")),
                    CommandStatus::Cancelled => Err("the retract was cancelled".into()),
                    CommandStatus::Done => {
                        let p = a.tool_pose().map_err(|x| format!("arm fault: {x}"))?;
                        let _ = ctx.output("retracted", p);
                        Ok(Status::Success)
                    }
                }
            }
        }
    }
}

impl Primitive for Release {
    fn manifest() -> Manifest {
        Manifest::action("Release")
            .doc("Opens the gripper and retracts along the approach axis (position mode).")
            .taxonomy(&[3])
            .control_mode(ControlMode::Position)
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role: left or right"))
            .port(PortDecl::input("width", PortType::Float).default(0.085).non_negative().doc("opening width, m (2F-85: up to 0.085)"))
            .port(PortDecl::input("speed", PortType::Float).default(0.05).positive().doc("finger speed, m/s (2F-85: 0.02-0.15)"))
            .port(PortDecl::input("distance", PortType::Float).default(0.05).non_negative().doc("retract distance after opening, m"))
            .port(PortDecl::input("retract_speed", PortType::Float).default(0.05).positive().doc("retract speed, m/s"))
            .port(PortDecl::input("retract_direction", PortType::Vec3).default(Vec3::ZERO).doc("retract direction, arm base frame; zero = back along the tool's approach axis (its -z)"))
            .port(PortDecl::input("timeout_ms", PortType::Int).default(10_000i64).non_negative().doc("fail if not opened and retracted after this long, ms"))
            .port(PortDecl::output("retracted", PortType::Pose).doc("the tool pose after the retract (base frame)"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(Release::default())
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        stateful::tick::<Self>(&mut self.run, ctx)
    }

    fn halt(&mut self, ctx: &mut PrimitiveContext<'_>) {
        stateful::halt::<Self>(&mut self.run, ctx);
    }
}

bt_plugin_api::export_primitives!(Release);
