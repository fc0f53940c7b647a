//! The planning benchmark's problems file, `bt-plan-problems-v1` (`docs/benchmarks.md`,
//! "Planning against OMPL"), shared by the examples that read it (`plan_bench --problems`,
//! `plan_problems`, the `plan_checker` cdylib).
//!
//! ```json
//! {
//!   "format": "bt-plan-problems-v1",
//!   "problems": [
//!     {
//!       "name": "wall-left",
//!       "description": "optional free text",
//!       "arm": 0,
//!       "start": [6 joint values, rad]          or "start_pose": [x, y, z, roll, pitch, yaw],
//!       "goal": [6 joint values, rad]           or "goal_pose": [x, y, z, roll, pitch, yaw],
//!       "other_arm": [6 joint values] or null,  or "other_arm_pose": [x, y, z, roll, pitch, yaw],
//!       "obstacles": [{ "name": "wall", "min": [x, y, z], "max": [x, y, z] }],
//!       "step": 0.3,
//!       "resolution": 0.02,
//!       "max_iterations": 5000,
//!       "shortcut_attempts": 200,
//!       "scope": "all" or "tools_meet"
//!     }
//!   ]
//! }
//! ```
//!
//! The cell is always the paper's (`CellCollisionModel::paper()`: two VS060 with the lab's
//! tool, left at y = +0.521 m, right at −0.521 m, and the table); `arm` is 0 (left) or 1
//! (right). A pose is the tool point's in the world frame (m), its rotation
//! `UnitQuaternion::from_euler_angles(roll, pitch, yaw)` (nalgebra: `Rz(yaw)·Ry(pitch)·Rx(roll)`),
//! solved by `CellCollisionModel::inverse_kinematics` from the paper's home configuration (as
//! `plan_bench` does). When both joints and a pose are given, the joints are used and must put
//! the tool at the pose (1e-6 m, 1e-6 rad). `other_arm` null or absent leaves the other arm out
//! of every check; given (as joints or as a pose of the other arm's tool), it stands there. Obstacles are world-frame axis-aligned boxes
//! (`FixedObject::aabb`). `max_iterations` (default 5000) and `shortcut_attempts` (default 200)
//! are optional. Unknown fields are errors.

#![allow(dead_code)]

use std::path::Path;

use arm_collision::{CellCollisionModel, FixedObject};
use arm_kinematics::{JointVector, Pose};
use motion_planning::{ArmScene, PlannerParams};
use nalgebra::{Translation3, UnitQuaternion};
use serde::Deserialize;

/// The format tag of a problems file.
pub const FORMAT: &str = "bt-plan-problems-v1";

/// How far a given pose may be from the given joints' forward kinematics.
const POSE_TOLERANCE: f64 = 1e-6;

/// A problems file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileSpec {
    pub format: String,
    pub problems: Vec<ProblemSpec>,
}

/// One problem as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    pub name: String,
    #[serde(default)]
    pub description: Option<String>,
    pub arm: usize,
    #[serde(default)]
    pub start: Option<[f64; 6]>,
    #[serde(default)]
    pub start_pose: Option<[f64; 6]>,
    #[serde(default)]
    pub goal: Option<[f64; 6]>,
    #[serde(default)]
    pub goal_pose: Option<[f64; 6]>,
    #[serde(default)]
    pub other_arm: Option<[f64; 6]>,
    #[serde(default)]
    pub other_arm_pose: Option<[f64; 6]>,
    #[serde(default)]
    pub obstacles: Vec<BoxSpec>,
    pub step: f64,
    pub resolution: f64,
    #[serde(default)]
    pub max_iterations: Option<usize>,
    #[serde(default)]
    pub shortcut_attempts: Option<usize>,
    /// Which pairs count: `all` (the default) or `tools_meet` (the host's planner: the two
    /// arms' tools may touch each other).
    #[serde(default)]
    pub scope: Option<String>,
}

/// A world-frame axis-aligned box.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub name: String,
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// A problem ready to plan: its cell (with the obstacles), the arm, both ends in joints.
#[derive(Clone, Debug)]
pub struct Problem {
    pub name: String,
    pub arm: usize,
    pub start: JointVector,
    pub goal: JointVector,
    pub other: Option<JointVector>,
    pub cell: CellCollisionModel,
    pub params: PlannerParams,
    pub scope: arm_collision::Scope,
}

impl Problem {
    /// The arm against the cell, the other arm standing where the problem says.
    pub fn scene(&self) -> ArmScene<'_> {
        let others = self.other.iter().map(|q| (1 - self.arm, *q)).collect();
        ArmScene::new(&self.cell, self.arm, others)
            .expect("the arm indices were checked when the problem was loaded")
            .with_scope(self.scope)
    }
}

/// `[x, y, z, roll, pitch, yaw]` as a pose.
pub fn pose_of(p: &[f64; 6]) -> Pose {
    Pose::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_euler_angles(p[3], p[4], p[5]),
    )
}

/// Reads and parses a problems file (no IK yet).
pub fn read_spec(path: &Path) -> Result<FileSpec, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let spec: FileSpec =
        serde_json::from_str(&text).map_err(|e| format!("parsing {}: {e}", path.display()))?;
    if spec.format != FORMAT {
        return Err(format!(
            "{}: format is {:?}, expected {FORMAT:?}",
            path.display(),
            spec.format
        ));
    }
    let mut names = std::collections::HashSet::new();
    for p in &spec.problems {
        if !names.insert(p.name.as_str()) {
            return Err(format!(
                "{}: two problems named {:?}",
                path.display(),
                p.name
            ));
        }
    }
    Ok(spec)
}

/// Reads a problems file and builds every problem.
pub fn load(path: &Path) -> Result<Vec<Problem>, String> {
    let spec = read_spec(path)?;
    spec.problems
        .iter()
        .map(|p| build(p).map_err(|e| format!("{}: problem {:?}: {e}", path.display(), p.name)))
        .collect()
}

fn finite(what: &str, v: &[f64]) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("{what} is not finite: {v:?}"))
    }
}

/// One end of a problem in joints: the joints as given, or the pose solved by IK from the
/// paper's home; both given must agree.
fn end(
    cell: &CellCollisionModel,
    arm: usize,
    which: &str,
    joints: Option<[f64; 6]>,
    pose: Option<[f64; 6]>,
) -> Result<JointVector, String> {
    if let Some(q) = joints {
        finite(which, &q)?;
    }
    if let Some(p) = pose {
        finite(&format!("{which}_pose"), &p)?;
    }
    match (joints, pose) {
        (None, None) => Err(format!("needs `{which}` or `{which}_pose`")),
        (None, Some(p)) => {
            let home = cell.paper_home().map_err(|e| e.to_string())?;
            cell.inverse_kinematics(arm, &pose_of(&p), &home)
                .map_err(|e| format!("{which}_pose: {e}"))
        }
        (Some(q), pose) => {
            let q = JointVector::from_row_slice(&q);
            if let Some(p) = pose {
                let want = pose_of(&p);
                let got = cell.arms()[arm].tool_pose_world(&q);
                let dp = (got.translation.vector - want.translation.vector).norm();
                let dr = got.rotation.angle_to(&want.rotation);
                if dp > POSE_TOLERANCE || dr > POSE_TOLERANCE {
                    return Err(format!(
                        "`{which}` puts the tool {dp:.3e} m and {dr:.3e} rad from `{which}_pose`"
                    ));
                }
            }
            Ok(q)
        }
    }
}

/// Builds one problem: the cell with its obstacles, the ends in joints, the parameters.
pub fn build(spec: &ProblemSpec) -> Result<Problem, String> {
    if spec.arm > 1 {
        return Err(format!(
            "arm is {}, expected 0 (left) or 1 (right)",
            spec.arm
        ));
    }
    let mut cell = CellCollisionModel::paper();
    for b in &spec.obstacles {
        finite(&format!("obstacle {:?}", b.name), &[b.min, b.max].concat())?;
        if (0..3).any(|i| b.min[i] >= b.max[i]) {
            return Err(format!(
                "obstacle {:?}: min {:?} is not below max {:?} on every axis",
                b.name, b.min, b.max
            ));
        }
        cell.add_obstacle(FixedObject::aabb(&b.name, b.min, b.max))
            .map_err(|e| format!("obstacle {:?}: {e}", b.name))?;
    }
    let start = end(&cell, spec.arm, "start", spec.start, spec.start_pose)?;
    let goal = end(&cell, spec.arm, "goal", spec.goal, spec.goal_pose)?;
    let other = match (spec.other_arm, spec.other_arm_pose) {
        (None, None) => None,
        (q, p) => Some(end(&cell, 1 - spec.arm, "other_arm", q, p)?),
    };
    let defaults = PlannerParams::default();
    let params = PlannerParams {
        step: spec.step,
        resolution: spec.resolution,
        max_iterations: spec.max_iterations.unwrap_or(defaults.max_iterations),
        shortcut_attempts: spec.shortcut_attempts.unwrap_or(defaults.shortcut_attempts),
        ..defaults
    };
    let scope = match spec.scope.as_deref() {
        None | Some("all") => arm_collision::Scope::All,
        Some("tools_meet") => arm_collision::Scope::ToolsMeet,
        Some(other) => return Err(format!("scope {other:?} is not `all` or `tools_meet`")),
    };
    Ok(Problem {
        name: spec.name.clone(),
        arm: spec.arm,
        start,
        goal,
        other,
        cell,
        params,
        scope,
    })
}

/// A number array as JSON (serde_json's shortest round-trip form).
fn array(v: &[f64]) -> String {
    serde_json::to_string(v).expect("finite numbers serialise")
}

/// The file with every end in joints (poses solved by IK and kept beside them), one problem
/// field per line.
pub fn resolved_json(spec: &FileSpec) -> Result<String, String> {
    let mut out = format!("{{\n  \"format\": \"{FORMAT}\",\n  \"problems\": [\n");
    for (k, p) in spec.problems.iter().enumerate() {
        let built = build(p).map_err(|e| format!("problem {:?}: {e}", p.name))?;
        let mut fields = vec![format!(
            "\"name\": {}",
            serde_json::to_string(&p.name).expect("a string serialises")
        )];
        if let Some(d) = &p.description {
            fields.push(format!(
                "\"description\": {}",
                serde_json::to_string(d).expect("a string serialises")
            ));
        }
        fields.push(format!("\"arm\": {}", p.arm));
        fields.push(format!("\"start\": {}", array(built.start.as_slice())));
        if let Some(s) = &p.start_pose {
            fields.push(format!("\"start_pose\": {}", array(s)));
        }
        fields.push(format!("\"goal\": {}", array(built.goal.as_slice())));
        if let Some(g) = &p.goal_pose {
            fields.push(format!("\"goal_pose\": {}", array(g)));
        }
        match &built.other {
            Some(q) => fields.push(format!("\"other_arm\": {}", array(q.as_slice()))),
            None => fields.push("\"other_arm\": null".into()),
        }
        if let Some(o) = &p.other_arm_pose {
            fields.push(format!("\"other_arm_pose\": {}", array(o)));
        }
        let boxes: Vec<String> = p
            .obstacles
            .iter()
            .map(|b| {
                format!(
                    "{{ \"name\": {}, \"min\": {}, \"max\": {} }}",
                    serde_json::to_string(&b.name).expect("a string serialises"),
                    array(&b.min),
                    array(&b.max)
                )
            })
            .collect();
        if boxes.is_empty() {
            fields.push("\"obstacles\": []".into());
        } else {
            fields.push(format!(
                "\"obstacles\": [\n        {}\n      ]",
                boxes.join(",\n        ")
            ));
        }
        fields.push(format!(
            "\"step\": {}",
            array(&[p.step]).trim_matches(['[', ']'])
        ));
        fields.push(format!(
            "\"resolution\": {}",
            array(&[p.resolution]).trim_matches(['[', ']'])
        ));
        fields.push(format!(
            "\"max_iterations\": {}",
            built.params.max_iterations
        ));
        fields.push(format!(
            "\"shortcut_attempts\": {}",
            built.params.shortcut_attempts
        ));
        if let Some(scope) = &p.scope {
            fields.push(format!(
                "\"scope\": {}",
                serde_json::to_string(scope).expect("a string serialises")
            ));
        }
        out.push_str("    {\n      ");
        out.push_str(&fields.join(",\n      "));
        out.push_str("\n    }");
        out.push_str(if k + 1 < spec.problems.len() {
            ",\n"
        } else {
            "\n"
        });
    }
    out.push_str("  ]\n}\n");
    Ok(out)
}
