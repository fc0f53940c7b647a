//! `Insert`: compliant, taxonomy 14 (contact or push between two objects), used for insertion.
//!
//! Pushes the gripped object along the hole axis `axis` (arm base frame, default −z) under
//! explicit force control, the paper's `f = [0, 0, −f_z]`: `force` along the axis and, with
//! `lateral_compliance`, zero force across it so the hole can centre the peg; with
//! `angular_compliance`, zero torque about the two axes across it too, so the walls can turn a
//! peg held tilted into line with the hole, under fixed gains `kp_translation` and
//! `kp_rotation`. `compliance_centre` puts the point the tool turns about (and the torques are
//! controlled about) at the peg's tip: turning about the TCP instead swings the tip into the
//! wall, which the wall resists, so a wedged peg turns the wrong way. Succeeds when the
//! measured tool displacement along the axis reaches `depth`, and reports the depth reached.
//! With `seated_depth` set, a peg that stops for `seat_ms` after going in at least that far, and
//! carries at least 90 % of the push, is seated and succeeds too: the paper pushes "until the pin bottoms out or the gripper touches
//! the stick", and where the gripper touches depends on where along the pin it was grasped.
//! With `unjam_tries`, a stall backs the peg off by `unjam_lift` with no push (the lateral and
//! angular compliance let it settle back into line) and pushes again, up to that many times,
//! before it is a jam: a peg wedged at the mouth by high friction frees that way.
//!
//! Fails with "jammed at X mm" when the force rises past `force_limit` before the depth, or when
//! the peg makes no progress (less than 0.1 mm) for `stall_ms` (under force control a jam holds
//! the force at the setpoint rather than raising it, so the stall is the usual sign); also on
//! `timeout_ms`, an F/T sensor error, saturation or stale stream, and a controller or host safety
//! stop. Success and failure release the force control; halt releases it and stops the arm.

use bt_plugin_api::compliant::{
    check_sensor, force_limits as limits, frame_for_axis, make_safe, mm, stop_message,
};
use bt_plugin_api::prelude::*;
use bt_plugin_api::stateful::{self, StatefulAction};
use std::time::Duration;

/// Progress below this is no progress (m).
const PROGRESS: f64 = 0.0001;

/// A peg is seated only when the force along the axis is at least this share of the push.
const SEATED_FORCE_FRACTION: f64 = 0.9;

/// How fast a stalled peg is backed off, m/s.
const UNJAM_SPEED: f64 = 0.002;

/// The insert primitive.
#[derive(Debug, Default)]
pub struct Insert {
    run: Option<Run>,
}

/// The state of a running action, between ticks.
#[derive(Debug)]
pub struct Run {
    arm: String,
    depth: f64,
    force_limit: f64,
    stall: Duration,
    seated_depth: f64,
    seat: Duration,
    force: f64,
    unjam_tries: i64,
    unjam_lift: f64,
    /// Backing off to free a stall, until this time.
    backing_off: Option<Duration>,
    timeout_ms: i64,
    deadline: Duration,
    best: f64,
    last_progress: Duration,
}

impl StatefulAction for Insert {
    type Run = Run;
    const NAME: &'static str = "insert";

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
        let depth = ctx.input_f64("depth").map_err(e)?;
        let force_limit = ctx.input_f64("force_limit").map_err(e)?;
        let stall_ms = ctx.input_i64("stall_ms").map_err(e)?;
        let seated_depth = ctx.input_f64("seated_depth").map_err(e)?;
        let seat_ms = ctx.input_i64("seat_ms").map_err(e)?;
        let unjam_tries = ctx.input_i64("unjam_tries").map_err(e)?;
        let unjam_lift = ctx.input_f64("unjam_lift").map_err(e)?;
        let approach_speed = ctx.input_f64("approach_speed").map_err(e)?;
        let lateral = ctx.input_bool("lateral_compliance").map_err(e)?;
        let angular = ctx.input_bool("angular_compliance").map_err(e)?;
        let kp_translation = ctx.input_f64("kp_translation").map_err(e)?;
        let kp_rotation = ctx.input_f64("kp_rotation").map_err(e)?;
        let centre = ctx.input_vec3("compliance_centre").map_err(e)?;
        let timeout_ms = ctx.input_i64("timeout_ms").map_err(e)?;
        if force_limit <= force {
            return Err(format!(
                "port `force_limit` ({force_limit} N) must exceed `force` ({force} N)"
            ));
        }
        let mut task = ForceTask::new(frame_for_axis(axis))
            .force(2, -force)
            .force_limit(force_limit)
            .stop_on_displacement(Vec3::new(0.0, 0.0, -1.0), depth)
            .compliance_centre(centre);
        if lateral {
            task = task.force(0, 0.0).force(1, 0.0);
        }
        if angular {
            task = task.force(3, 0.0).force(4, 0.0);
            // Fixed gains: the stiffness-scheduled default estimates a wedged peg's torsional
            // stiffness as high and then turns the tool too slowly to free it (measured in the
            // simulated cell: 0.007 rad in 3 s against a 0.016 rad tilt).
            task.gains = bt_plugin_api::abi::BtForceGains {
                kind: bt_plugin_api::abi::BtGainsKind::FIXED,
                kp: [
                    kp_translation,
                    kp_translation,
                    kp_translation,
                    kp_rotation,
                    kp_rotation,
                    kp_rotation,
                ],
                kv: [0.0; 6],
                ..Default::default()
            };
        }
        task.limits = limits(approach_speed, depth);
        ctx.force(&arm)
            .start(&task)
            .map_err(|x| format!("force task refused: {x}"))?;
        ctx.debug(&format!(
            "arm `{arm}`: pushing {force} N along ({:.3}, {:.3}, {:.3}) to {:.1} mm",
            axis.x,
            axis.y,
            axis.z,
            mm(depth)
        ));
        let now = ctx.now();
        Ok(Run {
            arm,
            depth,
            force_limit,
            stall: Duration::from_millis(stall_ms.max(0) as u64),
            seated_depth,
            seat: Duration::from_millis(seat_ms.max(0) as u64),
            force,
            unjam_tries,
            unjam_lift,
            backing_off: None,
            timeout_ms,
            deadline: now + Duration::from_millis(timeout_ms.max(0) as u64),
            best: 0.0,
            last_progress: now,
        })
    }

    fn poll(ctx: &mut PrimitiveContext<'_>, r: &mut Run) -> Result<Status, String> {
        let s = ctx
            .force(&r.arm)
            .state()
            .map_err(|e| format!("force state: {e}"))?;
        let depth = -s.displacement[2];
        let _ = ctx.output("depth_reached", depth.max(0.0));
        check_sensor(ctx, &r.arm)?;
        if !s.is_active() {
            return Err("the force task was released by someone else".into());
        }
        match s.stopped() {
            None => {}
            Some(BtStopKind::DISPLACEMENT_REACHED) => {
                if let Ok(p) = ctx.arm(&r.arm).tool_pose() {
                    let _ = ctx.output("pose", p);
                }
                ctx.info(&format!(
                    "inserted to {:.2} mm at {:.2} N",
                    mm(depth),
                    s.contact_force
                ));
                return Ok(Status::Success);
            }
            Some(BtStopKind::FORCE_LIMIT) => {
                return Err(format!(
                    "jammed at {:.1} mm of {:.1} mm: the force reached {:.1} N, over the limit {:.1} N",
                    mm(depth),
                    mm(r.depth),
                    s.stop_value,
                    r.force_limit
                ));
            }
            Some(_) => return Err(stop_message(&s)),
        }
        let now = ctx.now();
        if let Some(until) = r.backing_off {
            if now >= until {
                // Push again from here; progress is measured afresh.
                ctx.force(&r.arm)
                    .set_velocity([0.0; 6])
                    .and_then(|_| ctx.force(&r.arm).set_setpoint(2, -r.force))
                    .map_err(|e| format!("push refused: {e}"))?;
                r.backing_off = None;
                r.best = depth;
                r.last_progress = now;
            }
            return Ok(Status::Running);
        }
        if depth > r.best + PROGRESS {
            r.best = depth;
            r.last_progress = now;
        } else if r.seated_depth > 0.0
            && depth >= r.seated_depth
            && now.saturating_sub(r.last_progress) >= r.seat
            // A seated peg carries the whole push; one that still slides in slowly against
            // friction does not (a pin 5.5 mm in read as seated at 8 mm of tool travel, 3.5 N).
            && s.contact_force >= SEATED_FORCE_FRACTION * r.force
        {
            if let Ok(p) = ctx.arm(&r.arm).tool_pose() {
                let _ = ctx.output("pose", p);
            }
            ctx.info(&format!(
                "seated at {:.2} mm (at least {:.1} mm, then no progress for {} ms) at {:.2} N",
                mm(depth),
                mm(r.seated_depth),
                r.seat.as_millis(),
                s.contact_force
            ));
            return Ok(Status::Success);
        } else if now.saturating_sub(r.last_progress) >= r.stall && r.unjam_tries > 0 {
            r.unjam_tries -= 1;
            ctx.force(&r.arm)
                .set_setpoint(2, 0.0)
                .and_then(|_| {
                    ctx.force(&r.arm)
                        .set_velocity([0.0, 0.0, UNJAM_SPEED, 0.0, 0.0, 0.0])
                })
                .map_err(|e| format!("back-off refused: {e}"))?;
            r.backing_off = Some(now + Duration::from_secs_f64(r.unjam_lift / UNJAM_SPEED));
            ctx.info(&format!(
                "stalled at {:.2} mm: backing off {:.2} mm and pushing again",
                mm(depth),
                mm(r.unjam_lift)
            ));
        } else if now.saturating_sub(r.last_progress) >= r.stall {
            return Err(format!(
                "jammed at {:.1} mm of {:.1} mm: no progress for {} ms at {:.1} N",
                mm(depth),
                mm(r.depth),
                r.stall.as_millis(),
                s.contact_force
            ));
        }
        if now >= r.deadline {
            return Err(format!(
                "timed out after {} ms at {:.1} mm of {:.1} mm",
                r.timeout_ms,
                mm(depth),
                mm(r.depth)
            ));
        }
        Ok(Status::Running)
    }
}

impl Primitive for Insert {
    fn manifest() -> Manifest {
        Manifest::action("Insert")
            .doc("Pushes along the hole axis under force control until a depth is reached; fails if it jams first (compliant).")
            .taxonomy(&[14])
            .control_mode(ControlMode::Compliant)
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role: left or right"))
            .port(PortDecl::input("axis", PortType::Vec3).default(Vec3::new(0.0, 0.0, -1.0)).non_zero().doc("insertion direction (the hole axis, into the hole), arm base frame"))
            .port(PortDecl::input("force", PortType::Float).default(5.0).positive().max(500.0).doc("push force f_z along the axis, N"))
            .port(PortDecl::input("depth", PortType::Float).default(0.01).positive().doc("success when the tool has moved this far along the axis, m"))
            .port(PortDecl::input("force_limit", PortType::Float).default(15.0).positive().max(500.0).doc("jammed if the force exceeds this before the depth, N"))
            .port(PortDecl::input("stall_ms", PortType::Int).default(1000i64).positive().doc("jammed if the depth grows less than 0.1 mm in this long, ms"))
            .port(PortDecl::input("seated_depth", PortType::Float).default(0.0).non_negative().doc("also succeed when the peg stops after at least this depth (bottomed out, or the gripper on the part), m; 0: only `depth` succeeds"))
            .port(PortDecl::input("seat_ms", PortType::Int).default(300i64).positive().doc("with seated_depth: no progress for this long past it is seated, ms"))
            .port(PortDecl::input("unjam_tries", PortType::Int).default(0i64).non_negative().max(10.0).doc("on a stall, back off and push again this many times before it is a jam"))
            .port(PortDecl::input("unjam_lift", PortType::Float).default(0.0005).positive().max(0.005).doc("how far a stalled peg is backed off before pushing again, m"))
            .port(PortDecl::input("approach_speed", PortType::Float).default(0.002).positive().max(0.01).doc("speed while not in contact, m/s, at most 0.01"))
            .port(PortDecl::input("lateral_compliance", PortType::Bool).default(true).doc("zero-force control across the axis, so the hole centres the peg"))
            .port(PortDecl::input("angular_compliance", PortType::Bool).default(false).doc("zero-torque control about the two axes across the insertion axis, so the walls turn a tilted peg into line (with the fixed gains below)"))
            .port(PortDecl::input("kp_translation", PortType::Float).default(4e-4).positive().max(0.01).doc("with angular_compliance: the force law's gain on the three translations, (m/s)/N (the loop bandwidth is kp times the contact stiffness)"))
            .port(PortDecl::input("kp_rotation", PortType::Float).default(0.3).positive().max(10.0).doc("with angular_compliance: the gain on the rotations, (rad/s)/(N m)"))
            .port(PortDecl::input("compliance_centre", PortType::Vec3).default(Vec3::new(0.0, 0.0, 0.0)).doc("the point the tool turns about and the torques are controlled about, tool frame from the TCP, m: the peg's tip (zero: the TCP)"))
            .port(PortDecl::input("timeout_ms", PortType::Int).default(15_000i64).non_negative().doc("fail if the depth is not reached after this long, ms"))
            .port(PortDecl::output("depth_reached", PortType::Float).doc("depth reached along the axis, m (also on failure)"))
            .port(PortDecl::output("pose", PortType::Pose).doc("tool pose at the end of the insertion (base frame)"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(Insert::default())
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        stateful::tick::<Self>(&mut self.run, ctx)
    }

    fn halt(&mut self, ctx: &mut PrimitiveContext<'_>) {
        stateful::halt::<Self>(&mut self.run, ctx);
    }
}

bt_plugin_api::export_primitives!(Insert);
