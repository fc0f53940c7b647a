//! `Grasp`: position mode, taxonomy 9.
//!
//! Closes the gripper of role `arm` to `width` at `speed` with at most `force`, and succeeds only
//! when the gripper reports the object (contact while closing). It uses the gripper only, never
//! the arm or its force control, so it runs while a `ContactHold` holds the contact on the same
//! arm: `Parallel(success_count: 1)[ContactHold(hold_ms: -1), Grasp]` is the paper's compliant
//! grasp. Outputs the measured width (`measured_width`).
//!
//! Fails on: "object not detected" (the fingers reached the target with nothing between them),
//! an object narrower than `min_width`, a gripper fault or refusal, `timeout_ms`. Halt stops the
//! fingers.

use bt_plugin_api::prelude::*;
use bt_plugin_api::stateful::{self, StatefulAction};
use std::time::Duration;

/// The grasp primitive.
#[derive(Debug, Default)]
pub struct Grasp {
    motion: Option<Motion>,
}

#[derive(Debug)]
/// The state of a running grasp, between ticks.
pub struct Motion {
    gripper: String,
    id: CommandId,
    deadline: Duration,
    min_width: f64,
}

impl StatefulAction for Grasp {
    type Run = Motion;
    const NAME: &'static str = "grasp";

    fn stop(ctx: &mut PrimitiveContext<'_>, m: &Motion) {
        let _ = ctx.gripper(&m.gripper).stop();
    }

    fn start(ctx: &mut PrimitiveContext<'_>) -> Result<Motion, String> {
        let e = |x: ApiError| x.to_string();
        let gripper = ctx.input_str("arm").map_err(e)?;
        let width = ctx.input_f64("width").map_err(e)?;
        let speed = ctx.input_f64("speed").map_err(e)?;
        let force = ctx.input_f64("force").map_err(e)?;
        let min_width = ctx.input_f64("min_width").map_err(e)?;
        let timeout_ms = ctx.input_i64("timeout_ms").map_err(e)?;
        let id = ctx
            .gripper(&gripper)
            .move_to(width, speed, force)
            .map_err(|x| format!("gripper refused the command: {x}"))?;
        ctx.debug(&format!(
            "closing gripper `{gripper}` to {:.1} mm at {:.0} mm/s, {force} N",
            width * 1000.0,
            speed * 1000.0
        ));
        Ok(Motion {
            gripper,
            id,
            deadline: ctx.now() + Duration::from_millis(timeout_ms.max(0) as u64),
            min_width,
        })
    }

    fn poll(ctx: &mut PrimitiveContext<'_>, m: &mut Motion) -> Result<Status, String> {
        let g = ctx.gripper(&m.gripper);
        let status = g.status(m.id).map_err(|x| format!("gripper fault: {x}"))?;
        match status {
            CommandStatus::Pending | CommandStatus::Running => {
                if ctx.now() >= m.deadline {
                    let _ = g.stop();
                    return Err("timed out before the fingers stopped".into());
                }
                Ok(Status::Running)
            }
            CommandStatus::Failed(x) => Err(format!("gripper fault: {x}")),
            CommandStatus::Cancelled => Err("the gripper command was cancelled".into()),
            CommandStatus::Done => {
                let s = g.state().map_err(|x| format!("gripper fault: {x}"))?;
                let _ = ctx.output("measured_width", s.width);
                if s.faulted {
                    return Err("gripper fault".into());
                }
                match s.object {
                    ObjectDetection::ContactWhileClosing if s.width >= m.min_width => {
                        ctx.info(&format!("object grasped at {:.1} mm", s.width * 1000.0));
                        Ok(Status::Success)
                    }
                    ObjectDetection::ContactWhileClosing => Err(format!(
                        "object too narrow: grasped at {:.1} mm, below min_width {:.1} mm",
                        s.width * 1000.0,
                        m.min_width * 1000.0
                    )),
                    ObjectDetection::AtTargetNoObject => Err(format!(
                        "object not detected: the fingers closed to {:.1} mm with nothing between them",
                        s.width * 1000.0
                    )),
                    ObjectDetection::ContactWhileOpening => Err(format!(
                        "the fingers were blocked while opening at {:.1} mm",
                        s.width * 1000.0
                    )),
                    // Done but still reported as moving: poll again.
                    ObjectDetection::Moving => Ok(Status::Running),
                }
            }
        }
    }
}

impl Primitive for Grasp {
    fn manifest() -> Manifest {
        Manifest::action("Grasp")
            .doc("Closes the gripper to a width with a speed and force; succeeds only when the gripper reports the object (position mode).")
            .taxonomy(&[9])
            .control_mode(ControlMode::Position)
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role whose gripper closes: left or right"))
            .port(PortDecl::input("width", PortType::Float).default(0.0).non_negative().doc("target width, m (0 = fully closed; the object stops the fingers)"))
            .port(PortDecl::input("speed", PortType::Float).default(0.05).positive().doc("finger speed, m/s (2F-85: 0.02-0.15)"))
            .port(PortDecl::input("force", PortType::Float).default(40.0).positive().max(235.0).doc("grip force, N (2F-85: 20-235; the lab uses 40-100)"))
            .port(PortDecl::input("min_width", PortType::Float).default(0.0).non_negative().doc("fail if the object is grasped narrower than this, m"))
            .port(PortDecl::input("timeout_ms", PortType::Int).default(5000i64).non_negative().doc("fail if the fingers have not stopped after this long, ms"))
            .port(PortDecl::output("measured_width", PortType::Float).doc("the measured finger width when the fingers stopped, m"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(Grasp::default())
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        stateful::tick::<Self>(&mut self.motion, ctx)
    }

    fn halt(&mut self, ctx: &mut PrimitiveContext<'_>) {
        stateful::halt::<Self>(&mut self.motion, ctx);
    }
}

bt_plugin_api::export_primitives!(Grasp);
