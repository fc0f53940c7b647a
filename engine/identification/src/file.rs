//! The trajectory file, `bt-excitation-v1` (JSON): what `bt-cell identify plan` writes and the
//! executor and the estimator read. A file is untrusted input: every error is a value that
//! says where (line and column for syntax, the field's path for a bad value), never a panic.
//!
//! ```json
//! {
//!   "format": "bt-excitation-v1",
//!   "base_frequency_hz": 0.1,
//!   "harmonics": 5,
//!   "sample_rate_hz": 1000.0,
//!   "arm": {
//!     "role": "left", "model": "vs060", "joint_limits": "lab",
//!     "flange_to_tool": {"xyz": [0.0, 0.0, 0.183], "rpy": [0.0, 0.0, 0.0]},
//!     "sensor_in_flange": {"xyz": [0.0, 0.0, 0.024], "rpy": [0.0, 0.0, 0.0]}
//!   },
//!   "joints": [ {"a": [..5], "b": [..5], "q0": 0.1}, ... six ... ],
//!   "design": {"seed": 1, "samples": 150, "log_det": 123.4, "condition_number": 20.1}
//! }
//! ```
//!
//! Angles in rad, `a` and `b` in rad/s (the series of [`crate::excitation`]). `design` is what
//! the planner found (informational, optional). `sample_rate_hz` is the rate to stream the
//! joints and record the sensor at. The trajectory must start at rest (`Σ a = 0`,
//! `Σ k b = 0` per joint): the executor moves to `q(0)` first.

use crate::excitation::{FourierTrajectory, JointSeries, SeriesError};
use arm_kinematics::{ArmModel, DOF, Pose, Vs060Limits};
use nalgebra::{Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The `format` field's value.
pub const FORMAT: &str = "bt-excitation-v1";

/// A trajectory starts at rest when `|q̇(0)|` and `|q̈(0)|` are below this (rad/s, rad/s²).
pub const REST_TOLERANCE: f64 = 1e-9;

/// A pose as `xyz` (m) and fixed-axis roll-pitch-yaw (rad), as in URDF and cell files.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseJson {
    pub xyz: [f64; 3],
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl PoseJson {
    pub fn from_pose(p: &Pose) -> Self {
        let (r, pi, y) = p.rotation.euler_angles();
        let t = p.translation.vector;
        Self {
            xyz: [t.x, t.y, t.z],
            rpy: [r, pi, y],
        }
    }

    pub fn pose(&self) -> Pose {
        Pose::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            UnitQuaternion::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]),
        )
    }

    fn is_plausible(&self) -> bool {
        self.xyz.iter().all(|v| v.is_finite() && v.abs() <= 10.0)
            && self.rpy.iter().all(|v| v.is_finite() && v.abs() <= 10.0)
    }
}

/// The arm's model: only the VS060 is described by this format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArmModelName {
    Vs060,
}

/// Which VS060 joint limits the trajectory was planned within.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointLimitSet {
    /// The lab's narrower wrist (J5 ±95°, J6 ±185°), `Vs060Limits::Lab`.
    Lab,
    /// The public URDF's, `Vs060Limits::Urdf`.
    Urdf,
}

impl JointLimitSet {
    pub fn vs060(self) -> Vs060Limits {
        match self {
            JointLimitSet::Lab => Vs060Limits::Lab,
            JointLimitSet::Urdf => Vs060Limits::Urdf,
        }
    }
}

/// Which arm, and its geometry as planned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmDescription {
    /// The cell's role (`left`, `right`).
    pub role: String,
    pub model: ArmModelName,
    pub joint_limits: JointLimitSet,
    /// The tool point in the flange frame.
    pub flange_to_tool: PoseJson,
    /// The wrist sensor's frame in the flange frame.
    pub sensor_in_flange: PoseJson,
}

impl ArmDescription {
    /// The kinematic model the trajectory was planned on.
    pub fn model(&self) -> ArmModel {
        match self.model {
            ArmModelName::Vs060 => ArmModel::vs060_with_limits(self.joint_limits.vs060())
                .with_tool(self.flange_to_tool.pose()),
        }
    }
}

/// What the planner found, for the record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSummary {
    pub seed: u64,
    /// Samples per period the criterion was evaluated at.
    pub samples: usize,
    /// `log det M` (M in the units of `crate::optimize`).
    pub log_det: f64,
    /// Of the stacked weighted regressor after column scaling.
    pub condition_number: f64,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    format: String,
    base_frequency_hz: f64,
    harmonics: usize,
    sample_rate_hz: f64,
    arm: ArmDescription,
    joints: Vec<RawJoint>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    design: Option<DesignSummary>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    a: Vec<f64>,
    b: Vec<f64>,
    q0: f64,
}

/// A trajectory file that loaded and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ExcitationFile {
    pub trajectory: FourierTrajectory,
    pub sample_rate_hz: f64,
    pub arm: ArmDescription,
    pub design: Option<DesignSummary>,
}

/// Why a trajectory file was refused.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryFileError {
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    /// Not JSON, or not this format's structure (a missing or unknown field, a wrong type).
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// Well-formed, but a value is wrong; `field` is its path (`joints[2].a`).
    #[error("{file}: `{field}`: {message}")]
    Invalid {
        file: String,
        field: String,
        message: String,
    },
}

impl ExcitationFile {
    pub fn load(path: &Path) -> Result<Self, TrajectoryFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| TrajectoryFileError::Io {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, &file)
    }

    /// Parses and checks a file's text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, TrajectoryFileError> {
        let raw: RawFile = serde_json::from_str(text).map_err(|e| {
            let full = e.to_string();
            // serde_json appends " at line L column C"; the location is ours to place.
            let message = match full.rfind(" at line ") {
                Some(i) => full[..i].to_string(),
                None => full,
            };
            TrajectoryFileError::Syntax {
                file: file.into(),
                line: e.line(),
                column: e.column(),
                message,
            }
        })?;
        let invalid = |field: &str, message: String| TrajectoryFileError::Invalid {
            file: file.into(),
            field: field.into(),
            message,
        };
        if raw.format != FORMAT {
            return Err(invalid(
                "format",
                format!("expected \"{FORMAT}\", got {:?}", raw.format),
            ));
        }
        if !(raw.sample_rate_hz.is_finite() && (1.0..=10_000.0).contains(&raw.sample_rate_hz)) {
            return Err(invalid(
                "sample_rate_hz",
                format!("must be in [1, 10000] Hz, got {}", raw.sample_rate_hz),
            ));
        }
        let role = &raw.arm.role;
        if role.is_empty() || role.len() > 64 || role.chars().any(|c| c.is_control()) {
            return Err(invalid(
                "arm.role",
                "must be a role name of 1 to 64 printable characters".into(),
            ));
        }
        for (field, p) in [
            ("arm.flange_to_tool", &raw.arm.flange_to_tool),
            ("arm.sensor_in_flange", &raw.arm.sensor_in_flange),
        ] {
            if !p.is_plausible() {
                return Err(invalid(
                    field,
                    "must be finite, within 10 m and 10 rad".into(),
                ));
            }
        }
        if raw.joints.len() != DOF {
            return Err(invalid(
                "joints",
                format!("must list {DOF} joints, got {}", raw.joints.len()),
            ));
        }
        let mut joints = raw.joints.into_iter().map(|j| JointSeries {
            a: j.a,
            b: j.b,
            q0: j.q0,
        });
        let joints: [JointSeries; DOF] =
            std::array::from_fn(|_| joints.next().expect("six joints, checked above"));
        let trajectory = FourierTrajectory::new(raw.base_frequency_hz, raw.harmonics, joints)
            .map_err(|e| match e {
                SeriesError::BaseFrequency(_) => invalid("base_frequency_hz", e.to_string()),
                SeriesError::Harmonics(_) => invalid("harmonics", e.to_string()),
                SeriesError::Length { joint, field, .. }
                | SeriesError::NotFinite { joint, field } => {
                    invalid(&format!("joints[{joint}].{field}"), e.to_string())
                }
            })?;
        for (j, s) in trajectory.joints().iter().enumerate() {
            if s.a.iter().chain(&s.b).any(|x| x.abs() > 100.0) || s.q0.abs() > 10.0 {
                return Err(invalid(
                    &format!("joints[{j}]"),
                    "coefficients beyond 100 rad/s or q0 beyond 10 rad: not an arm's motion".into(),
                ));
            }
        }
        let start = trajectory.sample(0.0);
        for j in 0..DOF {
            if start.qd[j].abs() > REST_TOLERANCE || start.qdd[j].abs() > REST_TOLERANCE {
                return Err(invalid(
                    &format!("joints[{j}]"),
                    format!(
                        "does not start at rest: q̇(0) = Σ a = {:e} rad/s, q̈(0) = ω_f Σ k b = {:e} rad/s² \
                         (both must be 0; see the excitation module)",
                        start.qd[j], start.qdd[j]
                    ),
                ));
            }
        }
        Ok(Self {
            trajectory,
            sample_rate_hz: raw.sample_rate_hz,
            arm: raw.arm,
            design: raw.design,
        })
    }

    /// The file's text (pretty JSON; floats round-trip exactly).
    pub fn to_json(&self) -> String {
        let tr = &self.trajectory;
        let raw = RawFile {
            format: FORMAT.into(),
            base_frequency_hz: tr.base_frequency_hz(),
            harmonics: tr.harmonics(),
            sample_rate_hz: self.sample_rate_hz,
            arm: self.arm.clone(),
            joints: tr
                .joints()
                .iter()
                .map(|s| RawJoint {
                    a: s.a.clone(),
                    b: s.b.clone(),
                    q0: s.q0,
                })
                .collect(),
            design: self.design,
        };
        let mut s = serde_json::to_string_pretty(&raw).expect("plain data serialises");
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm_kinematics::JointVector;

    fn example() -> ExcitationFile {
        let mut tr =
            FourierTrajectory::constant(0.1, 5, &JointVector::new(0.0, 0.3, 1.4, 0.0, 1.2, 0.0))
                .unwrap();
        let mut x = tr.to_parameters();
        for (i, v) in x.iter_mut().enumerate() {
            if i % 11 != 10 {
                *v += 0.01 * ((i * 7919) % 23) as f64 - 0.1;
            }
        }
        tr = tr.with_parameters(&x).unwrap();
        tr.make_rest_to_rest();
        ExcitationFile {
            trajectory: tr,
            sample_rate_hz: 1000.0,
            arm: ArmDescription {
                role: "left".into(),
                model: ArmModelName::Vs060,
                joint_limits: JointLimitSet::Lab,
                flange_to_tool: PoseJson::from_pose(&Pose::translation(0.0, 0.0, 0.183)),
                sensor_in_flange: PoseJson::from_pose(&Pose::translation(0.0, 0.0, 0.024)),
            },
            design: Some(DesignSummary {
                seed: 7,
                samples: 150,
                log_det: 101.5,
                condition_number: 12.25,
            }),
        }
    }

    fn refused(text: &str) -> TrajectoryFileError {
        ExcitationFile::parse(text, "t.json").expect_err("should be refused")
    }

    fn invalid_field(text: &str) -> (String, String) {
        match refused(text) {
            TrajectoryFileError::Invalid { field, message, .. } => (field, message),
            other => panic!("expected an invalid value, got {other}"),
        }
    }

    #[test]
    fn a_file_round_trips_exactly() {
        let f = example();
        let text = f.to_json();
        assert!(text.contains("\"format\": \"bt-excitation-v1\""));
        assert_eq!(ExcitationFile::parse(&text, "t.json").unwrap(), f);
    }

    #[test]
    fn syntax_errors_are_located_by_line_and_column() {
        let text = example().to_json();
        // NaN is not JSON.
        let nan = text.replacen("\"q0\": 0.0", "\"q0\": NaN", 1);
        assert_ne!(nan, text);
        match refused(&nan) {
            TrajectoryFileError::Syntax { line, column, .. } => {
                let bad_line = nan.lines().position(|l| l.contains("NaN")).unwrap() + 1;
                assert_eq!(line, bad_line);
                assert!(column > 0);
            }
            other => panic!("{other}"),
        }
        let missing = text.replacen("\"harmonics\": 5,", "", 1);
        let e = refused(&missing).to_string();
        assert!(
            e.starts_with("t.json:") && e.contains("missing field `harmonics`"),
            "{e}"
        );
        let unknown = text.replacen("\"harmonics\": 5,", "\"harmonics\": 5, \"periods\": 2,", 1);
        assert!(
            refused(&unknown)
                .to_string()
                .contains("unknown field `periods`")
        );
        let wrong_type = text.replacen("\"harmonics\": 5", "\"harmonics\": \"five\"", 1);
        assert!(matches!(
            refused(&wrong_type),
            TrajectoryFileError::Syntax { .. }
        ));
        // Out of f64's range is refused by the parser, not read as infinity.
        let huge = text.replacen("\"q0\": 0.0", "\"q0\": 1e999", 1);
        assert!(matches!(refused(&huge), TrajectoryFileError::Syntax { .. }));
        assert!(matches!(refused(""), TrajectoryFileError::Syntax { .. }));
        assert!(matches!(
            refused("[1, 2"),
            TrajectoryFileError::Syntax { .. }
        ));
    }

    #[test]
    fn bad_values_name_their_field() {
        let f = example();
        let v: serde_json::Value = serde_json::from_str(&f.to_json()).unwrap();
        let with = |edit: &dyn Fn(&mut serde_json::Value)| {
            let mut v = v.clone();
            edit(&mut v);
            v.to_string()
        };
        type Edit = Box<dyn Fn(&mut serde_json::Value)>;
        let cases: Vec<(Edit, &str)> = vec![
            (
                Box::new(|v| v["format"] = "bt-excitation-v0".into()),
                "format",
            ),
            (
                Box::new(|v| v["base_frequency_hz"] = 0.0.into()),
                "base_frequency_hz",
            ),
            (Box::new(|v| v["harmonics"] = 0.into()), "harmonics"),
            (Box::new(|v| v["harmonics"] = 4.into()), "joints[0].a"),
            (
                Box::new(|v| v["sample_rate_hz"] = (-5.0).into()),
                "sample_rate_hz",
            ),
            (Box::new(|v| v["arm"]["role"] = "".into()), "arm.role"),
            (
                Box::new(|v| v["arm"]["sensor_in_flange"]["xyz"][2] = 50.0.into()),
                "arm.sensor_in_flange",
            ),
            (
                Box::new(|v| {
                    v["joints"].as_array_mut().unwrap().pop();
                }),
                "joints",
            ),
            (
                Box::new(|v| {
                    v["joints"][3]["b"].as_array_mut().unwrap().push(0.0.into());
                }),
                "joints[3].b",
            ),
            (
                Box::new(|v| v["joints"][4]["q0"] = 20.0.into()),
                "joints[4]",
            ),
            // Velocity at t = 0 no longer zero.
            (
                Box::new(|v| {
                    let a = v["joints"][1]["a"][0].as_f64().unwrap();
                    v["joints"][1]["a"][0] = (a + 0.01).into();
                }),
                "joints[1]",
            ),
        ];
        for (edit, want) in cases {
            let (field, message) = invalid_field(&with(&*edit));
            assert_eq!(field, want, "{message}");
        }
        let (_, message) = invalid_field(&with(&|v| {
            let a = v["joints"][1]["a"][0].as_f64().unwrap();
            v["joints"][1]["a"][0] = (a + 0.01).into();
        }));
        assert!(message.contains("does not start at rest"), "{message}");
    }

    #[test]
    fn a_missing_file_is_an_io_error_naming_it() {
        let e = ExcitationFile::load(Path::new("/nonexistent/traj.json")).unwrap_err();
        assert!(matches!(e, TrajectoryFileError::Io { .. }));
        assert!(e.to_string().starts_with("/nonexistent/traj.json: "));
    }
}
