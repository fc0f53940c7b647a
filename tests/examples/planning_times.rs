//! Planning times of the pin insertion's moves: runs `trees/pin_insertion.yaml` on a cell for
//! seeds 1..=N with every Approach planned (or `--plan auto`), times each call of the host's
//! collision model (the straight-line check and the plan), and prints per move the median and
//! p95 over the seeds, the planned trajectory's duration and the task time.
//!
//! ```text
//! cargo run --release -p workspace-tests --example planning_times -- \
//!     [--cell trees/cells/paper_varied.yaml] [--seeds 20] [--plan always] [--problems OUT.json]
//! ```
//!
//! `--problems` also writes the planned moves whose ends are free under the planner's scope
//! (`tools_meet`: no table contact at the ends; the held parts and the other arm's running path
//! left out, the other arm standing where it was) as a `bt-plan-problems-v1` file, for
//! `drivers/planning/bench/ompl_compare.py`.

use bt_core::{Recorder, Status, Value};
use bt_host::{MotionGuard, MotionRequest, MotionTarget, PlannedMotion, RunConfig, lock_cell};
use cell_assembly::CellFile;
use driver_api::JointVector;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use workspace_tests::{event_line, standard_registry};

/// One call of the guard.
struct Call {
    plan: bool,
    ms: f64,
    ok: bool,
    role: String,
    from: JointVector,
    other: JointVector,
    goal: Option<JointVector>,
    duration: f64,
    /// The target as Approach logs it: "(x, y, z)", 4 decimals.
    target: String,
}

/// The cell's guard, timed.
struct Timed {
    inner: Arc<dyn MotionGuard>,
    calls: Mutex<Vec<Call>>,
}

impl Timed {
    fn record(
        &self,
        request: &MotionRequest,
        plan: bool,
        ms: f64,
        result: Option<&PlannedMotion>,
        ok: bool,
    ) {
        let call = Call {
            plan,
            ms,
            ok,
            role: request.role.clone(),
            from: request.from,
            other: request.others.first().map_or(JointVector::zeros(), |o| o.q),
            goal: result.and_then(|p| p.samples.last().copied()),
            duration: result.map_or(0.0, |p| p.duration()),
            target: match request.target {
                MotionTarget::Tool(p) => {
                    let v = p.translation.vector;
                    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
                }
                MotionTarget::Joints(_) => String::new(),
            },
        };
        self.calls
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(call);
    }
}

impl MotionGuard for Timed {
    fn check(&self, request: &MotionRequest) -> Result<Arc<[JointVector]>, String> {
        let t = Instant::now();
        let r = self.inner.check(request);
        self.record(
            request,
            false,
            t.elapsed().as_secs_f64() * 1e3,
            None,
            r.is_ok(),
        );
        r
    }
    fn plan(&self, request: &MotionRequest) -> Result<PlannedMotion, String> {
        let t = Instant::now();
        let r = self.inner.plan(request);
        self.record(
            request,
            true,
            t.elapsed().as_secs_f64() * 1e3,
            r.as_ref().ok(),
            r.is_ok(),
        );
        r
    }
}

/// Per move: plan times (ms), straight-line check times (ms), planned trajectory durations (s).
type MoveTimes = (Vec<f64>, Vec<f64>, Vec<f64>);

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn main() -> Result<(), String> {
    let mut cell = "trees/cells/paper_varied.yaml".to_string();
    let mut seeds = 20u64;
    let mut plan = "always".to_string();
    let mut problems: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--cell" => cell = value()?,
            "--seeds" => seeds = value()?.parse().map_err(|e| format!("--seeds: {e}"))?,
            "--plan" => plan = value()?,
            "--problems" => problems = Some(value()?.into()),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let file = CellFile::load(&root.join(&cell)).map_err(|e| e.to_string())?;
    // move name -> (plan ms, check ms, trajectory s)
    let mut moves: BTreeMap<String, MoveTimes> = BTreeMap::new();
    let mut task_times = Vec::new();
    let mut move_times = Vec::new();
    let mut failures = 0;
    let mut exported = Vec::new();
    for seed in 1..=seeds {
        let built = file.build(seed).map_err(|e| e.to_string())?;
        let inner = lock_cell(&built.shared)
            .guard()
            .ok_or("this cell checks no motion (collision.check is off)")?;
        let timed = Arc::new(Timed {
            inner,
            calls: Mutex::new(Vec::new()),
        });
        lock_cell(&built.shared).set_guard(timed.clone());
        let registry = standard_registry(&built.shared);
        let mut loaded = bt_yaml::load_file(&root.join("trees/pin_insertion.yaml"), &registry)
            .map_err(|d| bt_yaml::render(&d))?;
        let bb = loaded.tree.blackboard_mut();
        bb.set_root("plan", Value::string(&plan))
            .map_err(|e| e.to_string())?;
        if let Some(p) = file.declared_perception() {
            bb.set_root("perception_error", Value::Float(p.position_error))
                .map_err(|e| e.to_string())?;
        }
        let mut world = built.world;
        let mut rec = Recorder::default();
        let cfg = RunConfig {
            control_period: Duration::from_millis(1),
            tick_period: Duration::from_millis(10),
            max_ticks: Some(20_000),
            max_time: None,
            ..RunConfig::default()
        };
        let out = bt_host::run(
            &mut loaded.tree,
            &built.shared,
            world.as_mut(),
            &cfg,
            &mut rec,
        );
        if out.status != Status::Success {
            failures += 1;
        }
        task_times.push(world.now().as_secs_f64());
        // The time the arms spend in Approach moves: from each move's start (its log) to the
        // node's next status change.
        let mut started: BTreeMap<String, Duration> = BTreeMap::new();
        let mut in_moves = 0.0;
        for e in &rec.events {
            match &e.kind {
                bt_core::RecordedKind::Log { message, .. }
                    if message.starts_with("moving arm `") =>
                {
                    started.insert(e.path.clone(), e.time);
                }
                bt_core::RecordedKind::Status { to, .. } if *to != Status::Running => {
                    if let Some(t0) = started.remove(&e.path) {
                        in_moves += (e.time - t0).as_secs_f64();
                    }
                }
                _ => {}
            }
        }
        move_times.push(in_moves);
        // Each Approach start logs its move's target: the node that asked for each call.
        let mut nodes: BTreeMap<String, String> = BTreeMap::new();
        for line in rec.events.iter().map(event_line) {
            if let (Some(at), Some(path)) = (line.find(" to ("), line.split_whitespace().nth(1))
                && line.contains("moving arm `")
            {
                let target = line[at + 4..].trim().to_string();
                let node = path.trim_end_matches(':').rsplit('/').next().unwrap_or("?");
                nodes.insert(target, node.to_string());
            }
        }
        let calls = std::mem::take(&mut *timed.calls.lock().unwrap_or_else(|p| p.into_inner()));
        for c in &calls {
            let name = nodes
                .get(&c.target)
                .cloned()
                .unwrap_or_else(|| "(another move)".into());
            let e = moves.entry(format!("{name} ({})", c.role)).or_default();
            if c.plan {
                if c.ok {
                    e.0.push(c.ms);
                    e.2.push(c.duration);
                    if let Some(goal) = c.goal {
                        exported.push((
                            format!("{name}-{}-seed{seed}", c.role),
                            c.role.clone(),
                            c.from,
                            goal,
                            c.other,
                        ));
                    }
                }
            } else {
                e.1.push(c.ms);
            }
        }
    }
    println!(
        "{} seeds on {cell}, plan: {plan}: {} failed; task time median {:.2} s, p95 {:.2} s",
        seeds,
        failures,
        percentile(&mut task_times.clone(), 0.5),
        percentile(&mut task_times, 0.95)
    );
    println!(
        "time in Approach moves per run: median {:.2} s, p95 {:.2} s",
        percentile(&mut move_times.clone(), 0.5),
        percentile(&mut move_times, 0.95)
    );
    println!(
        "{:<34} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "move", "plans", "plan med", "plan p95", "check med", "check p95", "traj med"
    );
    let (mut all_plans, mut all_checks) = (Vec::new(), Vec::new());
    for (name, (mut plan_ms, mut check_ms, mut traj)) in moves {
        all_plans.extend(plan_ms.iter().copied());
        all_checks.extend(check_ms.iter().copied());
        let show = |v: &mut Vec<f64>, p: f64| {
            if v.is_empty() {
                "-".to_string()
            } else {
                format!("{:.2}", percentile(v, p))
            }
        };
        println!(
            "{:<34} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10}",
            name,
            plan_ms.len(),
            show(&mut plan_ms, 0.5),
            show(&mut plan_ms, 0.95),
            show(&mut check_ms, 0.5),
            show(&mut check_ms, 0.95),
            show(&mut traj, 0.5),
        );
    }
    if !all_plans.is_empty() {
        println!(
            "all plans: {} median {:.2} ms p95 {:.2} ms; all straight-line checks: {} median {:.2} ms p95 {:.2} ms",
            all_plans.len(),
            percentile(&mut all_plans.clone(), 0.5),
            percentile(&mut all_plans, 0.95),
            all_checks.len(),
            percentile(&mut all_checks.clone(), 0.5),
            percentile(&mut all_checks, 0.95),
        );
    }
    if let Some(path) = problems {
        write_problems(&path, &file, &exported)?;
    }
    Ok(())
}

/// The exported moves whose ends are free of the paper's full model with the cell's obstacles.
fn write_problems(
    path: &PathBuf,
    file: &CellFile,
    moves: &[(String, String, JointVector, JointVector, JointVector)],
) -> Result<(), String> {
    use arm_collision::{CellCollisionModel, FixedObject};
    let mut model = CellCollisionModel::paper();
    let obstacles: Vec<_> = file
        .collision
        .as_ref()
        .map(|c| c.obstacles.clone())
        .unwrap_or_default();
    for o in &obstacles {
        model
            .add_obstacle(FixedObject::aabb(&o.name, o.min, o.max))
            .map_err(|e| e.to_string())?;
    }
    let q = |v: &JointVector| {
        format!(
            "[{}]",
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    let boxes = obstacles
        .iter()
        .map(|o| {
            format!(
                "{{\"name\":\"{}\",\"min\":{:?},\"max\":{:?}}}",
                o.name, o.min, o.max
            )
        })
        .collect::<Vec<_>>()
        .join(",");
    let mut out = Vec::new();
    let mut kept = 0;
    for (name, role, from, goal, other) in moves {
        let arm = usize::from(role == "right");
        // The host's planner lets the two tools meet (Scope::ToolsMeet); the table counts.
        let zero = JointVector::zeros();
        let free = |x: &JointVector| {
            matches!(
                model.arm_collision_swept(
                    arm,
                    x,
                    &zero,
                    &[(1 - arm, *other, zero)],
                    arm_collision::Scope::ToolsMeet
                ),
                Ok(None)
            )
        };
        if !(free(from) && free(goal)) {
            continue;
        }
        kept += 1;
        out.push(format!(
            "    {{\"name\":\"{name}\",\"description\":\"a planned move of the pin insertion (planning_times)\",\"arm\":{arm},\"start\":{},\"goal\":{},\"other_arm\":{},\"obstacles\":[{boxes}],\"step\":0.3,\"resolution\":0.02,\"scope\":\"tools_meet\"}}",
            q(from),
            q(goal),
            q(other)
        ));
    }
    let text = format!(
        "{{\n  \"format\": \"bt-plan-problems-v1\",\n  \"problems\": [\n{}\n  ]\n}}\n",
        out.join(",\n")
    );
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!(
        "{kept} of {} planned moves written to {} (ends free of the full model)",
        moves.len(),
        path.display()
    );
    Ok(())
}
