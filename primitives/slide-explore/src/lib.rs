//! `SlideExplore`: compliant, taxonomy 16 (slide in contact), used for edge detection and hole
//! search.
//!
//! Presses the tool of arm `arm` onto a surface with `normal_force` (along −z of the task frame:
//! the arm's base frame, or the frame of the tracked body `frame`), and once the contact is
//! established slides along `direction` (in the same frame) at `speed`, until an event:
//!
//! - `event: edge`: the normal force drops below `edge_fraction` of the setpoint (the tool went
//!   over an edge), or the tool drops along the normal by more than `edge_drop` (a bevel);
//! - `event: hole`: a drop of at least `hole_depth` while the force stays low. When the force
//!   drops the slide pauses and the force controller lets the tool sink; if the force comes back
//!   before the depth (a scratch, not a hole) the slide resumes. A pin that drops in only part
//!   way (its axis not in line with the hole's: a part held tilted or pitched) is stopped by the
//!   hole's far wall when the slide resumes: a drop of at least `hole_catch_depth` with the
//!   force against the slide above `hole_catch_force` is a hole too, reported before the push
//!   reaches `force_limit`.
//!
//! With `lateral_compliance`, the in-plane axis across the slide is force-controlled at 0 N: the
//! tool follows whatever pushes it sideways, so a pin that passes beside a hole is drawn into
//! it by the rim (the paper's compliant mode). With `lanes` > 1 a slide that reaches
//! `max_distance` without its event shifts across by `lane_spacing` (staying in contact) and
//! slides back, then to the other side, and so on (lanes at 0, +p, −p, +2p, ...): a
//! boustrophedon that covers a band `lanes · lane_spacing` wide instead of a line. With lateral
//! compliance, each lane captures a hole whose centre is within about the pin's edge radius of
//! it, so the spacing should be about twice that.
//!
//! Writes where the event happened (`event_pose`, `event_position`, arm base frame) and how far
//! it slid (`distance`). Fails if it slides `max_distance` without the event, on `timeout_ms`, an
//! F/T sensor error, saturation or stale stream, `force_limit`, or a controller or host safety
//! stop. Success and failure release the force control; halt releases it and stops the arm.
//!
//! Force alone cannot tell a hole from an edge whose drop exceeds `hole_depth`; the paper's tree
//! finds the edges first, then scratches along the middle axis between them.

use bt_plugin_api::compliant::{check_sensor, force_limits as limits, make_safe, mm, stop_message};
use bt_plugin_api::prelude::*;
use bt_plugin_api::stateful::{self, StatefulAction};
use std::time::Duration;

/// A lane shift has arrived within this of the lane's offset, m.
const LANE_ARRIVAL: f64 = 5e-5;

/// The slide-explore primitive.
#[derive(Debug, Default)]
pub struct SlideExplore {
    run: Option<Run>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Event {
    Edge,
    Hole,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Pressing onto the surface, not yet sliding.
    Contacting,
    /// Sliding; `n0` is the normal displacement when the slide started, `s0` the position along
    /// the direction.
    Sliding { n0: f64, s0: f64 },
    /// Hole search: the force dropped, the slide is paused while the tool sinks.
    Probing { n0: f64, s0: f64 },
    /// Between lanes: moving across (in contact) to the lateral offset `to` of the next lane.
    Shifting { n0: f64, to: f64 },
}

/// The state of a running action, between ticks.
#[derive(Debug)]
pub struct Run {
    arm: String,
    event: Event,
    force: f64,
    speed: f64,
    lanes: i64,
    lane_spacing: f64,
    /// The lane being slid (0-based) and its direction along the task frame's x (±1).
    lane: i64,
    sign: f64,
    edge_fraction: f64,
    edge_drop: f64,
    hole_depth: f64,
    hole_catch_depth: f64,
    hole_catch_force: f64,
    max_distance: f64,
    timeout_ms: i64,
    deadline: Duration,
    phase: Phase,
}

impl Run {
    /// The reference twist while sliding the current lane (task frame).
    fn twist(&self) -> [f64; 6] {
        [self.sign * self.speed, 0.0, 0.0, 0.0, 0.0, 0.0]
    }

    /// Lane `k`'s offset across the line: 0, +p, −p, +2p, −2p, ...
    fn lane_offset(&self, k: i64) -> f64 {
        let step = ((k + 1) / 2) as f64 * self.lane_spacing;
        if k % 2 == 1 { step } else { -step }
    }
}

impl SlideExplore {
    fn report(
        ctx: &mut PrimitiveContext<'_>,
        r: &Run,
        what: &str,
        slid: f64,
    ) -> Result<Status, String> {
        let pose = ctx
            .arm(&r.arm)
            .tool_pose()
            .map_err(|e| format!("arm fault: {e}"))?;
        let _ = ctx.output("event_pose", pose);
        let _ = ctx.output("event_position", pose.position);
        let _ = ctx.output("distance", slid);
        ctx.info(&format!(
            "{what} after {:.1} mm at ({:.4}, {:.4}, {:.4})",
            mm(slid),
            pose.position.x,
            pose.position.y,
            pose.position.z
        ));
        Ok(Status::Success)
    }
}

impl StatefulAction for SlideExplore {
    type Run = Run;
    const NAME: &'static str = "slide-explore";

    /// Stop where the event happened, then hand the arm back to position control.
    fn finish(ctx: &mut PrimitiveContext<'_>, run: &Run) {
        make_safe(ctx, &run.arm);
    }

    fn stop(ctx: &mut PrimitiveContext<'_>, run: &Run) {
        make_safe(ctx, &run.arm);
    }

    fn start(ctx: &mut PrimitiveContext<'_>) -> Result<Run, String> {
        let e = |x: ApiError| x.to_string();
        let arm = ctx.input_str("arm").map_err(e)?;
        let direction = ctx.input_vec3("direction").map_err(e)?;
        let frame = ctx.input_str("frame").map_err(e)?;
        let force = ctx.input_f64("normal_force").map_err(e)?;
        let speed = ctx.input_f64("speed").map_err(e)?;
        let event = match ctx.input_str("event").map_err(e)?.as_str() {
            "edge" => Event::Edge,
            "hole" => Event::Hole,
            other => {
                return Err(format!(
                    "port `event`: expected `edge` or `hole`, found `{other}`"
                ));
            }
        };
        let edge_fraction = ctx.input_f64("edge_fraction").map_err(e)?;
        let edge_drop = ctx.input_f64("edge_drop").map_err(e)?;
        let hole_depth = ctx.input_f64("hole_depth").map_err(e)?;
        let hole_catch_depth = ctx.input_f64("hole_catch_depth").map_err(e)?;
        let hole_catch_force = ctx.input_f64("hole_catch_force").map_err(e)?;
        let max_distance = ctx.input_f64("max_distance").map_err(e)?;
        let approach_speed = ctx.input_f64("approach_speed").map_err(e)?;
        let force_limit = ctx.input_f64("force_limit").map_err(e)?;
        let timeout_ms = ctx.input_i64("timeout_ms").map_err(e)?;
        let lateral_compliance = ctx.input_bool("lateral_compliance").map_err(e)?;
        let lanes = ctx.input_i64("lanes").map_err(e)?;
        let lane_spacing = ctx.input_f64("lane_spacing").map_err(e)?;
        // The sliding direction lies in the task frame's x-y plane.
        let planar = Vec3::new(direction.x, direction.y, 0.0);
        if !(planar.is_finite() && planar.norm() > 1e-9) {
            return Err(
                "port `direction`: needs a non-zero x-y component (z is the surface normal)".into(),
            );
        }
        let dir = planar.scale(1.0 / planar.norm());
        let rotation = if frame.is_empty() {
            Quat::IDENTITY
        } else {
            let tracked = ctx
                .tracker()
                .pose(&frame)
                .map_err(|x| format!("tracker: {x}"))?;
            if !tracked.valid {
                return Err(format!("tracker lost `{frame}`"));
            }
            let base = ctx.arm(&arm).base_pose().map_err(e)?;
            (base.inverse() * tracked.pose).orientation
        };
        // The task frame turned about its normal so that its x is the sliding direction: then
        // y is across the slide, the axis `lateral_compliance` frees and lanes shift along.
        let heading = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), dir.y.atan2(dir.x));
        let mut task = ForceTask::new(Pose::new(Vec3::ZERO, rotation * heading))
            .force(2, -force)
            .force_limit(force_limit);
        if lateral_compliance {
            task = task.force(1, 0.0);
        }
        task.limits = limits(approach_speed, 0.02);
        ctx.force(&arm)
            .start(&task)
            .map_err(|x| format!("force task refused: {x}"))?;
        ctx.debug(&format!(
            "arm `{arm}`: pressing {force} N, then sliding along ({:.3}, {:.3}) of `{}` at {:.1} mm/s until an {:?}",
            dir.x,
            dir.y,
            if frame.is_empty() { "base" } else { &frame },
            mm(speed),
            event
        ));
        Ok(Run {
            arm,
            event,
            force,
            speed,
            lanes,
            lane_spacing,
            lane: 0,
            sign: 1.0,
            edge_fraction,
            edge_drop,
            hole_depth,
            hole_catch_depth,
            hole_catch_force,
            max_distance,
            timeout_ms,
            deadline: ctx.now() + Duration::from_millis(timeout_ms.max(0) as u64),
            phase: Phase::Contacting,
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
        if s.stopped().is_some() {
            return Err(stop_message(&s));
        }
        let d = &s.displacement;
        // Along the normal, into the surface; along the sliding direction.
        let normal = -d[2];
        let along = d[0];
        let fn_ = -s.contact_wrench[2];
        // The contact's push against the slide (sliding friction is about μ·normal_force).
        let against = r.sign * s.contact_wrench[0];
        let low = fn_ < r.edge_fraction * r.force;
        let timed_out = ctx.now() >= r.deadline;
        match r.phase {
            Phase::Contacting => {
                if s.in_contact() && (fn_ - r.force).abs() <= 0.2 * r.force {
                    ctx.force(&r.arm)
                        .set_velocity(r.twist())
                        .map_err(|e| format!("slide refused: {e}"))?;
                    r.phase = Phase::Sliding {
                        n0: normal,
                        s0: along,
                    };
                } else if timed_out {
                    return Err(format!(
                        "no contact with the surface after {} ms",
                        r.timeout_ms
                    ));
                }
                Ok(Status::Running)
            }
            Phase::Shifting { n0, to } => {
                let off = to - d[1];
                if off.abs() <= LANE_ARRIVAL {
                    r.sign = -r.sign;
                    ctx.force(&r.arm)
                        .set_velocity(r.twist())
                        .map_err(|e| format!("slide refused: {e}"))?;
                    r.phase = Phase::Sliding { n0, s0: along };
                } else {
                    // Proportional, so the shift settles on the lane instead of overshooting.
                    let v = (off / 0.05).clamp(-r.speed, r.speed);
                    ctx.force(&r.arm)
                        .set_velocity([0.0, v, 0.0, 0.0, 0.0, 0.0])
                        .map_err(|e| format!("lane shift refused: {e}"))?;
                }
                if timed_out {
                    return Err(format!(
                        "timed out after {} ms, shifting to lane {} of {}",
                        r.timeout_ms,
                        r.lane + 1,
                        r.lanes
                    ));
                }
                Ok(Status::Running)
            }
            Phase::Sliding { n0, s0 } | Phase::Probing { n0, s0 } => {
                let slid = r.sign * (along - s0);
                let drop = normal - n0;
                match (r.event, r.phase) {
                    (Event::Edge, _) => {
                        if low {
                            return Self::report(ctx, r, &format!("edge (force {fn_:.2} N)"), slid);
                        }
                        if drop > r.edge_drop {
                            return Self::report(
                                ctx,
                                r,
                                &format!("edge (tool dropped {:.2} mm)", mm(drop)),
                                slid,
                            );
                        }
                    }
                    (Event::Hole, Phase::Sliding { .. }) => {
                        if drop >= r.hole_catch_depth && against >= r.hole_catch_force {
                            return Self::report(
                                ctx,
                                r,
                                &format!(
                                    "hole (caught by its wall at {:.2} mm down, {against:.1} N against the slide)",
                                    mm(drop)
                                ),
                                slid,
                            );
                        }
                        if low {
                            ctx.force(&r.arm)
                                .set_velocity([0.0; 6])
                                .map_err(|e| format!("pause refused: {e}"))?;
                            r.phase = Phase::Probing { n0, s0 };
                        }
                    }
                    (Event::Hole, _) => {
                        if drop >= r.hole_depth {
                            return Self::report(
                                ctx,
                                r,
                                &format!("hole (dropped {:.2} mm)", mm(drop)),
                                slid,
                            );
                        }
                        if !low {
                            ctx.force(&r.arm)
                                .set_velocity(r.twist())
                                .map_err(|e| format!("slide refused: {e}"))?;
                            r.phase = Phase::Sliding { n0, s0 };
                        }
                    }
                }
                if slid >= r.max_distance && matches!(r.phase, Phase::Sliding { .. }) {
                    if r.lane + 1 < r.lanes {
                        r.lane += 1;
                        let to = r.lane_offset(r.lane);
                        ctx.force(&r.arm)
                            .set_velocity([0.0; 6])
                            .map_err(|e| format!("pause refused: {e}"))?;
                        r.phase = Phase::Shifting { n0, to };
                        return Ok(Status::Running);
                    }
                    let band = if r.lanes > 1 {
                        format!(
                            " in each of {} lanes {:.2} mm apart",
                            r.lanes,
                            mm(r.lane_spacing)
                        )
                    } else {
                        String::new()
                    };
                    return Err(format!(
                        "no {} within {:.1} mm of sliding{band}",
                        if r.event == Event::Edge {
                            "edge"
                        } else {
                            "hole"
                        },
                        mm(r.max_distance)
                    ));
                }
                if timed_out {
                    return Err(format!(
                        "timed out after {} ms, {:.1} mm into the slide",
                        r.timeout_ms,
                        mm(slid)
                    ));
                }
                Ok(Status::Running)
            }
        }
    }
}

impl Primitive for SlideExplore {
    fn manifest() -> Manifest {
        Manifest::action("SlideExplore")
            .doc("Slides along a direction holding a normal force until an edge or a hole; writes where it happened (compliant).")
            .taxonomy(&[16])
            .control_mode(ControlMode::Compliant)
            .port(PortDecl::input("arm", PortType::String).default("left").one_of(&["left", "right"]).names_arm().doc("arm role: left or right"))
            .port(PortDecl::input("direction", PortType::Vec3).default(Vec3::new(1.0, 0.0, 0.0)).non_zero().doc("sliding direction in `frame` (its x-y part; z is the surface normal)"))
            .port(PortDecl::input("frame", PortType::String).default("").doc("tracked body whose frame `direction` and the normal are in; empty = the arm's base frame"))
            .port(PortDecl::input("normal_force", PortType::Float).default(3.0).min(1.0).max(5.0).doc("force pressing on the surface along -z of the frame, N (1-5)"))
            .port(PortDecl::input("speed", PortType::Float).default(0.006).positive().max(0.05).doc("sliding speed, m/s"))
            .port(PortDecl::input("event", PortType::String).default("edge").one_of(&["edge", "hole"]).doc("what to stop on: `edge` or `hole`"))
            .port(PortDecl::input("edge_fraction", PortType::Float).default(0.5).positive().max_exclusive(1.0).doc("edge (and hole: force low) when the normal force drops below this fraction of the setpoint"))
            .port(PortDecl::input("edge_drop", PortType::Float).default(0.0005).positive().doc("edge when the tool drops along the normal by more than this, m"))
            .port(PortDecl::input("hole_depth", PortType::Float).default(0.001).positive().doc("hole when the tool drops at least this much with the force low, m"))
            .port(PortDecl::input("hole_catch_depth", PortType::Float).default(0.00005).positive().doc("hole also when the tool is at least this far down and the slide is blocked (`hole_catch_force`): a pin caught part way in, m"))
            .port(PortDecl::input("hole_catch_force", PortType::Float).default(6.0).positive().doc("force against the slide that counts as blocked by a hole's wall, N (above the sliding friction, below `force_limit`)"))
            .port(PortDecl::input("max_distance", PortType::Float).default(0.1).positive().doc("fail after sliding this far without the event, m"))
            .port(PortDecl::input("approach_speed", PortType::Float).default(0.002).positive().max(0.01).doc("speed towards the surface while not in contact, m/s, at most 0.01"))
            .port(PortDecl::input("force_limit", PortType::Float).default(15.0).positive().max(500.0).doc("fail if the force exceeds this, N"))
            .port(PortDecl::input("timeout_ms", PortType::Int).default(30_000i64).non_negative().doc("fail if no event after this long, ms"))
            .port(PortDecl::input("lateral_compliance", PortType::Bool).default(false).doc("force-control the axis across the slide at 0 N, so a rim can draw the tool into a hole beside the line"))
            .port(PortDecl::input("lanes", PortType::Int).default(1i64).min(1.0).max(21.0).doc("parallel passes before failing: lane k is offset 0, +p, -p, +2p, ... across the line, slid in alternate directions"))
            .port(PortDecl::input("lane_spacing", PortType::Float).default(0.0005).positive().max(0.01).doc("distance p between lanes, m (about twice the lateral capture of a hole)"))
            .port(PortDecl::output("event_pose", PortType::Pose).doc("tool pose where the event happened (arm base frame)"))
            .port(PortDecl::output("event_position", PortType::Vec3).doc("tool position where the event happened (arm base frame)"))
            .port(PortDecl::output("distance", PortType::Float).doc("distance slid before the event, m"))
    }

    // The ports' ranges and allowed values are declared in the manifest; the host checks them.
    fn create(_config: &Config) -> Result<Self, String> {
        Ok(SlideExplore::default())
    }

    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        stateful::tick::<Self>(&mut self.run, ctx)
    }

    fn halt(&mut self, ctx: &mut PrimitiveContext<'_>) {
        stateful::halt::<Self>(&mut self.run, ctx);
    }
}

bt_plugin_api::export_primitives!(SlideExplore);
