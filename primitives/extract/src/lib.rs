//! `Extract`: impedance, taxonomy 15 (pull), for extraction when the force needed is unknown.
//!
//! Pulls the tool of arm `arm` along `axis` (arm base frame, default +z: up) by moving the
//! force task's reference at `speed`, with an admittance `M ẍ + D ẋ + K x = −f` on that axis: the
//! tool complies with whatever holds the object back instead of fighting it, and follows the
//! reference once the object comes free. Succeeds when the measured tool displacement along the
//! axis reaches `distance`; reports it and the peak force.
//!
//! Fails on: the pull force passing `force_limit` ("stuck"), `timeout_ms`, an F/T sensor error,
//! saturation or stale stream, and a controller or host safety stop. Success and failure release
//! the force control; halt releases it and stops the arm.

use bt_plugin_api::compliant::{
    check_sensor, force_limits as limits, frame_for_axis, make_safe, mm, stop_message,
};
use bt_plugin_api::prelude::*;
use bt_plugin_api::stateful::{self, StatefulAction};
use std::time::Duration;

/// The extract primitive.
#[derive(Debug, Default)]
pub struct Extract {
    run: Option<Run>,
}

/// The state of a running action, between ticks.
#[derive(Debug)]
pub struct Run {
    arm: String,
    distance: f64,
    force_limit: f64,
    timeout_ms: i64,
    deadline: Duration,
    peak: f64,
}

impl StatefulAction for Extract {
    type Run = Run;
    const NAME: &'static str = "extract";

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
        let distance = ctx.input_f64("distance").map_err(e)?;
        let speed = ctx.input_f64("speed").map_err(e)?;
        let mass = ctx.input_f64("mass").map_err(e)?;
        let damping = ctx.input_f64("damping").map_err(e)?;
        let stiffness = ctx.input_f64("stiffness").map_err(e)?;
        let force_limit = ctx.input_f64("force_limit").map_err(e)?;
        let timeout_ms = ctx.input_i64("timeout_ms").map_err(e)?;
        // Task +z along the pull: `frame_for_axis` gives +z = −(its argument).
        let mut task = ForceTask::new(frame_for_axis(axis.scale(-1.0)))
            .admittance(2, mass, damping, stiffness, 0.0)
            .force_limit(force_limit)
            .stop_on_displacement(Vec3::new(0.0, 0.0, 1.0), distance)
            .reference_velocity([0.0, 0.0, speed, 0.0, 0.0, 0.0]);
        task.limits = limits(0.002, 0.02);
        ctx.force(&arm)
            .start(&task)
            .map_err(|x| format!("force task refused: {x}"))?;
        ctx.debug(&format!(
            "arm `{arm}`: pulling along ({:.3}, {:.3}, {:.3}) at {:.1} mm/s for {:.1} mm (K = {stiffness} N/m)",
            axis.x,
            axis.y,
            axis.z,
            mm(speed),
            mm(distance)
        ));
        Ok(Run {
            arm,
            distance,
            force_limit,
            timeout_ms,
            deadline: ctx.now() + Duration::from_millis(timeout_ms.max(0) as u64),
            peak: 0.0,
        })
    }

    fn poll(ctx: &mut PrimitiveContext<'_>, r: &mut Run) -> Result<Status, String> {
        let s = ctx
            .force(&r.arm)
            .state()
            .map_err(|e| format!("force state: {e}"))?;
        let pulled = s.displacement[2];
        // The force the tool pulls with (along +z of the task frame).
        r.peak = r.peak.max(s.contact_wrench[2]);
        let _ = ctx.output("pulled", pulled.max(0.0));
        let _ = ctx.output("peak_force", r.peak);
        check_sensor(ctx, &r.arm)?;
        if !s.is_active() {
            return Err("the force task was released by someone else".into());
        }
        match s.stopped() {
            None => {}
            Some(BtStopKind::DISPLACEMENT_REACHED) => {
                ctx.info(&format!(
                    "extracted {:.1} mm, peak pull {:.1} N",
                    mm(pulled),
                    r.peak
                ));
                return Ok(Status::Success);
            }
            Some(BtStopKind::FORCE_LIMIT) => {
                return Err(format!(
                    "stuck after {:.1} mm of {:.1} mm: the pull reached {:.1} N, over the limit {:.1} N",
                    mm(pulled),
                    mm(r.distance),
                    s.stop_value,
                    r.force_limit
                ));
            }
            Some(_) => return Err(stop_message(&s)),
        }
        if ctx.now() >= r.deadline {
            return Err(format!(
                "timed out after {} ms at {:.1} mm of {:.1} mm",
                r.timeout_ms,
                mm(pulled),
                mm(r.distance)
            ));
        }
        Ok(Status::Running)
    }
}

impl Primitive for Extract {
    fn manifest() -> Manifest {
        Manifest::action("Extract")
            .doc("Pulls along an axis in admittance mode until a displacement is reached (impedance).")
            .taxonomy(&[15])
            .control_mode(ControlMode::Impedance)
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role: left or right"))
            .port(PortDecl::input("axis", PortType::Vec3).default(Vec3::new(0.0, 0.0, 1.0)).non_zero().doc("pull direction, arm base frame (default up)"))
            .port(PortDecl::input("distance", PortType::Float).default(0.01).positive().doc("success when the tool has moved this far along the axis, m"))
            .port(PortDecl::input("speed", PortType::Float).default(0.005).positive().max(0.01).doc("speed of the reference along the axis, m/s, at most 0.01"))
            .port(PortDecl::input("mass", PortType::Float).default(2.0).positive().doc("admittance mass M, kg"))
            .port(PortDecl::input("damping", PortType::Float).default(200.0).non_negative().doc("admittance damping D, N·s/m"))
            .port(PortDecl::input("stiffness", PortType::Float).default(2000.0).non_negative().doc("admittance stiffness K, N/m (the tool lags the reference by f/K)"))
            .port(PortDecl::input("force_limit", PortType::Float).default(20.0).positive().max(500.0).doc("stuck if the pull exceeds this, N"))
            .port(PortDecl::input("timeout_ms", PortType::Int).default(10_000i64).non_negative().doc("fail if the distance is not reached after this long, ms"))
            .port(PortDecl::output("pulled", PortType::Float).doc("distance moved along the axis, m (also on failure)"))
            .port(PortDecl::output("peak_force", PortType::Float).doc("the largest pull force seen, N"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(Extract::default())
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        stateful::tick::<Self>(&mut self.run, ctx)
    }

    fn halt(&mut self, ctx: &mut PrimitiveContext<'_>) {
        stateful::halt::<Self>(&mut self.run, ctx);
    }
}

bt_plugin_api::export_primitives!(Extract);
