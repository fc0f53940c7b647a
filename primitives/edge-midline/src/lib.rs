//! `EdgeMidline`: a computation leaf (no device, no taxonomy number) for the paper's "compute
//! the middle axis of the holes from the known dimensions" (Section IV).
//!
//! Takes the two tool poses where `SlideExplore` found the two long edges of a bar (sliding
//! across it in opposite directions, `edge_a` and `edge_b`, arm base frame) and returns the point
//! half-way between them: the tool position at which the held peg is centred across the bar,
//! whatever the peg's offset in the hand, because both detections carry the same overshoot (the
//! peg's radius plus the force loop's reaction) in opposite directions.
//!
//! The known width checks the measurement: the two edges must lie `width + 2·overshoot` apart,
//! within `tolerance`; otherwise the leaf fails naming both figures (a slide that stopped on a
//! scratch, or a bar that is not where the tracker said). The middle axis runs along `axis`
//! (the bar's long direction, base frame), through `midpoint`; `above` is `midpoint` raised by
//! `lift` along base +z, the start of the hole search, with `edge_a`'s orientation.
//!
//! It succeeds on its first tick (it only reads and writes the blackboard).

use bt_plugin_api::prelude::*;

/// The edge-midline computation.
#[derive(Debug, Default)]
pub struct EdgeMidline;

fn fail(ctx: &PrimitiveContext<'_>, msg: &str) -> Status {
    ctx.error(&format!("edge-midline: {msg}"));
    Status::Failure
}

impl EdgeMidline {
    fn compute(ctx: &mut PrimitiveContext<'_>) -> Result<(), String> {
        let e = |x: ApiError| x.to_string();
        let a = ctx.input_pose("edge_a").map_err(e)?;
        let b = ctx.input_pose("edge_b").map_err(e)?;
        let axis = ctx.input_vec3("axis").map_err(e)?;
        let width = ctx.input_f64("width").map_err(e)?;
        let overshoot = ctx.input_f64("overshoot").map_err(e)?;
        let tolerance = ctx.input_f64("tolerance").map_err(e)?;
        let lift = ctx.input_f64("lift").map_err(e)?;
        let along = Vec3::new(axis.x, axis.y, 0.0);
        if !(along.is_finite() && along.norm() > 1e-9) {
            return Err("port `axis`: needs a non-zero x-y component".into());
        }
        let along = along.scale(1.0 / along.norm());
        // Across the bar: horizontal and perpendicular to the axis.
        let across = Vec3::new(-along.y, along.x, 0.0);
        let d = b.position - a.position;
        let span = d.dot(&across).abs();
        let expected = width + 2.0 * overshoot;
        if (span - expected).abs() > tolerance {
            return Err(format!(
                "the edges are {:.2} mm apart across the axis, expected {:.2} mm ({:.1} mm wide + 2 x {:.2} mm overshoot) within {:.2} mm",
                span * 1e3,
                expected * 1e3,
                width * 1e3,
                overshoot * 1e3,
                tolerance * 1e3
            ));
        }
        let mid = (a.position + b.position).scale(0.5);
        let midpoint = Pose::new(mid, a.orientation);
        let above = Pose::new(mid + Vec3::new(0.0, 0.0, lift), a.orientation);
        let _ = ctx.output("midpoint", midpoint);
        let _ = ctx.output("above", above);
        let _ = ctx.output("span", span);
        ctx.info(&format!(
            "middle axis through ({:.4}, {:.4}, {:.4}); edges {:.2} mm apart",
            mid.x,
            mid.y,
            mid.z,
            span * 1e3
        ));
        Ok(())
    }
}

impl Primitive for EdgeMidline {
    fn manifest() -> Manifest {
        Manifest::action("EdgeMidline")
            .doc("Computes the middle axis of a bar from the tool poses at its two edges and checks them against its known width.")
            .port(PortDecl::input("edge_a", PortType::Pose).doc("tool pose at the first edge (arm base frame, SlideExplore's event_pose)"))
            .port(PortDecl::input("edge_b", PortType::Pose).doc("tool pose at the second edge, found sliding the other way"))
            .port(PortDecl::input("axis", PortType::Vec3).default(Vec3::new(1.0, 0.0, 0.0)).non_zero().doc("the bar's long direction, arm base frame (its x-y part)"))
            .port(PortDecl::input("width", PortType::Float).default(0.05).positive().doc("the bar's known width across the axis, m"))
            .port(PortDecl::input("overshoot", PortType::Float).default(0.0048).non_negative().doc("how far past an edge the tool is when it is detected, m (peg radius + force-loop reaction)"))
            .port(PortDecl::input("tolerance", PortType::Float).default(0.003).positive().doc("fail if the edges' distance differs from width + 2 overshoot by more than this, m"))
            .port(PortDecl::input("lift", PortType::Float).default(0.005).doc("height of `above` over the midpoint, m"))
            .port(PortDecl::output("midpoint", PortType::Pose).doc("the tool pose half-way between the edges (on the middle axis)"))
            .port(PortDecl::output("above", PortType::Pose).doc("`midpoint` raised by `lift`: where the hole search starts"))
            .port(PortDecl::output("span", PortType::Float).doc("the measured distance between the edges across the axis, m"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(EdgeMidline)
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        match Self::compute(ctx) {
            Ok(()) => Status::Success,
            Err(msg) => fail(ctx, &msg),
        }
    }

    fn halt(&mut self, _ctx: &mut PrimitiveContext<'_>) {}
}

bt_plugin_api::export_primitives!(EdgeMidline);
