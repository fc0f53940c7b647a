//! `Holding`: a condition, true while the gripper of role `arm` holds an object.
//!
//! Put it first in a `ReactiveSequence` around anything that carries an object (transport,
//! exploration, insertion): it is re-checked every tick, so if the object slips out the running
//! primitive is halted (its motion stopped and force control released) and the sequence fails
//! with the reason, instead of exploring with an empty hand.
//!
//! Succeeds when the gripper reports contact while closing, is not faulted, and (optionally) the
//! fingers are within `min_width`..`max_width`. Fails otherwise, saying which.

use bt_plugin_api::prelude::*;

/// The holding condition.
#[derive(Debug, Default)]
pub struct Holding;

impl Primitive for Holding {
    fn manifest() -> Manifest {
        Manifest::condition("Holding")
            .doc("True while the gripper holds an object; use it as the first child of a ReactiveSequence around a transport or an insertion.")
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role whose gripper is checked: left or right"))
            .port(PortDecl::input("min_width", PortType::Float).default(0.0).non_negative().doc("fail if the fingers are closed narrower than this, m (the object slipped out sideways)"))
            .port(PortDecl::input("max_width", PortType::Float).default(0.085).non_negative().doc("fail if the fingers are open wider than this, m"))
    }

    fn create(_config: &Config) -> Result<Self, String> {
        Ok(Holding)
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        match check(ctx) {
            Ok(()) => Status::Success,
            Err(msg) => {
                ctx.error(&format!("holding: {msg}"));
                Status::Failure
            }
        }
    }
}

fn check(ctx: &PrimitiveContext<'_>) -> Result<(), String> {
    let e = |x: ApiError| x.to_string();
    let arm = ctx.input_str("arm").map_err(e)?;
    let min_width = ctx.input_f64("min_width").map_err(e)?;
    let max_width = ctx.input_f64("max_width").map_err(e)?;
    let s = ctx
        .gripper(&arm)
        .state()
        .map_err(|x| format!("gripper `{arm}`: {x}"))?;
    if s.faulted {
        return Err(format!("gripper `{arm}` is faulted"));
    }
    if s.object != ObjectDetection::ContactWhileClosing {
        return Err(format!(
            "gripper `{arm}` no longer holds an object ({:?} at {:.1} mm)",
            s.object,
            s.width * 1000.0
        ));
    }
    if s.width < min_width || s.width > max_width {
        return Err(format!(
            "gripper `{arm}` holds something {:.1} mm wide, outside {:.1}-{:.1} mm",
            s.width * 1000.0,
            min_width * 1000.0,
            max_width * 1000.0
        ));
    }
    Ok(())
}

bt_plugin_api::export_primitives!(Holding);
