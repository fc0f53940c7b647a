//! The simulated cell's parameters, as data a cell file can carry (serde), with validation.
//!
//! A document is read *over* [`SimConfig::paper`] (`overlay.rs`): every field at every level may
//! be left out and keeps the paper's value, so a cell file's `sim:` section names only what it
//! changes. Lists (the holes, the tool segments) are replaced whole. The schema derives carry
//! the same defaults, so an editor shows the paper's value of each field.

use crate::materials::{MAX_CONTACT_STIFFNESS, MaterialsConfig, PairsConfig};
use crate::overlay::{overlay_by_replacing, overlay_struct};
use arm_kinematics::{ToolSegment, ToolStack};
use driver_api::{Pose, pose_from_xyz_rpy};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// A pose as a cell file writes it: position (m) and fixed-axis roll, pitch, yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseConfig {
    pub xyz: [f64; 3],
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl PoseConfig {
    pub const fn new(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self { xyz, rpy }
    }

    /// The nalgebra pose.
    pub fn pose(&self) -> Pose {
        pose_from_xyz_rpy(self.xyz, self.rpy)
    }

    fn is_finite(&self) -> bool {
        self.xyz
            .iter()
            .chain(self.rpy.iter())
            .all(|v| v.is_finite())
    }

    /// Finite, within 100 m of the origin and 100 rad: anything else is a typo, not a cell.
    fn is_plausible(&self) -> bool {
        self.is_finite()
            && self.xyz.iter().all(|v| v.abs() <= 100.0)
            && self.rpy.iter().all(|v| v.abs() <= 100.0)
    }
}

/// One arm: where it stands and how its servo behaves. Left out, a field is the paper's (the
/// left arm stands at y = +0.521 m, the right at −0.521 m).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_arm")]
pub struct ArmConfig {
    /// Arm base in the world frame.
    #[schemars(
        with = "SimPose",
        default = "paper_arm_base",
        skip_serializing_if = "no_schema_default"
    )]
    pub base: PoseConfig,
    /// Initial tool pose in the arm's base frame (solved by IK at start).
    #[schemars(with = "SimPose")]
    pub home_tool: PoseConfig,
    /// First-order servo lag time constant (s), after the velocity/acceleration-limited
    /// trajectory.
    pub servo_lag: f64,
    /// Use the lab's narrower wrist limits (J5 ±95°, J6 ±185°) instead of the URDF's.
    #[serde(default)]
    pub lab_wrist_limits: bool,
}

/// Workspace box (world frame) the tool point must stay in; targets outside are refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_workspace")]
pub struct WorkspaceConfig {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// Series compliance of the F/T sensor and the fingers: the tool-side body that carries the
/// fingertips and the grasped object hangs on this spring from the arm's nominal tool pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_compliance")]
pub struct ComplianceConfig {
    /// Stiffness across the tool axis (tool x, y), N/m.
    pub lateral_stiffness: f64,
    /// Stiffness along the tool axis (tool z), N/m.
    pub axial_stiffness: f64,
    /// Damping ratio of the spring with `mass`.
    pub damping_ratio: f64,
    /// Effective mass of the compliant body (finger pads + object), kg.
    pub mass: f64,
    /// Deflection beyond which the arm stops with a collision fault, m.
    pub max_deflection: f64,
}

/// The penalty contact model. A pair of surfaces takes its stiffness and friction from
/// `pairs`, else from `materials` (stiffness) and the single figures here (the rule:
/// `ContactConfig::pair`, `docs/simulation.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_contact")]
pub struct ContactConfig {
    /// Normal stiffness of one contact probe, N/m: every pair's unless `materials` or
    /// `pairs` say otherwise.
    pub stiffness: f64,
    /// Damping ratio of one probe's contact with the compliant mass (of the pair's stiffness).
    pub damping_ratio: f64,
    /// Coulomb friction between a held object and the environment (steel on wood, either
    /// part on the table), unless `pairs` says otherwise.
    pub friction: f64,
    /// Coulomb friction between the finger pads and the environment, unless `pairs` says
    /// otherwise.
    pub pad_friction: f64,
    /// Surface stiffness per material, combined in series for a pair.
    pub materials: MaterialsConfig,
    /// Explicit stiffness and friction per pair of surfaces, over everything else.
    pub pairs: PairsConfig,
    /// Regularisation velocity of the Coulomb friction, m/s.
    pub regularization_velocity: f64,
    /// Substep rule: ω·h ≤ this.
    pub omega_h: f64,
    /// Upper bound on substeps per control period.
    pub max_substeps: u32,
}

/// The Robotiq 2F-85 as simulated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_gripper")]
pub struct GripperConfig {
    /// Finger-pad width across the closing direction (tool y), m.
    pub pad_width: f64,
    /// Finger-pad length along the approach axis (tool z), m.
    pub pad_length: f64,
    /// Radius of the fingertip contact probes, m.
    pub tip_probe_radius: f64,
    /// Pad–object friction coefficient (grip capacity = 2·μ·force).
    pub grasp_friction: f64,
    /// The grasp fails if the object overlaps the pads by less than this along the approach
    /// axis (m).
    pub min_grasp_depth: f64,
    /// ... or by less than this across the pad width (m).
    pub min_grasp_overlap: f64,
    /// Stiffness of the in-hand slip (object shifts by excess/k per period), N/m.
    pub slip_stiffness: f64,
    /// A held object pivots about the closing axis (tool x) when the contact torque about it
    /// exceeds the pads' friction torque 2·μ·force·r, r the mean radius of the pads' contact
    /// with the object's shape (a quarter of a line contact's length on a cylinder,
    /// 0.38·√((a²+b²)/2) on an a×b face); it turns by the excess / this per period
    /// (N·m/rad). Above half the contacts' rotational stiffness (4e5 N/m at a 20 mm lever,
    /// 160 N·m/rad) the turn converges without ringing.
    pub pivot_stiffness: f64,
    /// Width at start, m.
    pub initial_width: f64,
    /// Fingertip position along the approach axis at the width where it peaks, relative to
    /// closed (m): the four-bar's overshoot (2F-85: +0.2 mm at 25 mm).
    pub advance_peak: f64,
    /// Width at the advance peak, m.
    pub advance_peak_width: f64,
}

/// The ATI Gamma SI-32-2.5 as simulated (range and resolution are the device constants).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_ft")]
pub struct FtConfig {
    /// Sensor origin along the flange z axis, m.
    pub sensor_offset: f64,
    /// Mass hanging on the sensor (gripper and couplers), kg.
    pub end_effector_mass: f64,
    /// Its centre of mass in the sensor frame, m.
    pub end_effector_com: [f64; 3],
    /// Its inertia about the centre of mass, sensor axes: `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`,
    /// kg·m². With the arm's motion it makes the inertial part of the sensor's reading.
    pub end_effector_inertia: [f64; 6],
    /// Gaussian noise σ per force axis, N.
    pub noise_force: [f64; 3],
    /// Gaussian noise σ per torque axis, N·m.
    pub noise_torque: [f64; 3],
    /// Raw offset per force axis, drawn once per trial uniformly in ±this, N.
    pub offset_force_max: f64,
    /// Raw offset per torque axis, drawn once per trial in ±this, N·m.
    pub offset_torque_max: f64,
}

/// The motion-capture system.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_tracker")]
pub struct TrackerConfig {
    /// Sample rate, Hz (sample-and-hold between samples).
    pub rate_hz: f64,
    /// Per-axis position error bound, drawn once per trial per body, m.
    pub position_error_max: f64,
    /// Orientation error bound (angle about a random axis), drawn once per trial per body, rad.
    pub orientation_error_max: f64,
    /// Per-sample Gaussian jitter σ of the position, m.
    pub position_jitter: f64,
    /// Per-sample Gaussian jitter σ of the orientation, rad.
    pub orientation_jitter: f64,
}

/// The table: a box whose top face is the plane z = `top_z` (world).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_table")]
pub struct TableConfig {
    pub top_z: f64,
    /// x, y extent of the top, m: `[xmin, xmax, ymin, ymax]`.
    pub extent: [f64; 4],
}

/// The pin: a cylinder with a rounded edge at both ends. Its frame has its origin at the centre
/// of one end face and z along the axis into the pin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_pin")]
pub struct PinConfig {
    pub radius: f64,
    pub length: f64,
    /// Edge round (chamfer) radius, m.
    pub edge_radius: f64,
    pub mass: f64,
    /// Initial pose of the pin frame in the world.
    #[schemars(with = "SimPose")]
    pub pose: PoseConfig,
}

/// One hole of the stick, at `(x, y)` on the top face (stick frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HoleConfig {
    pub x: f64,
    pub y: f64,
}

/// The wooden stick: a box with blind vertical holes in its top (+z) face. Its frame is at the
/// box centre.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "paper_stick")]
pub struct StickConfig {
    /// Full size (x, y, z), m.
    pub size: [f64; 3],
    pub mass: f64,
    #[schemars(with = "SimPose")]
    pub pose: PoseConfig,
    /// The holes, replaced whole by a list (each hole needs both `x` and `y`).
    pub holes: Vec<HoleConfig>,
    pub hole_diameter: f64,
    pub hole_depth: f64,
    /// Broken (rounded) edge of the hole mouth, m.
    pub hole_edge_radius: f64,
}

/// ± bounds on the holes of the true scene, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "TolerancesConfig::none_holes")]
pub struct HoleTolerances {
    /// Along the stick (stick x), each hole independently.
    pub along: f64,
    /// Across the stick (stick y), each hole independently.
    pub across: f64,
    /// On the diameter: one draw for all holes (one drill bit).
    pub diameter: f64,
}

/// ± bounds on the pin of the true scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "TolerancesConfig::none_pin")]
pub struct PinTolerances {
    /// On the radius, m.
    pub radius: f64,
    /// On the length, m.
    pub length: f64,
    /// On where it lies on the table, in world x and y each, m.
    pub placement_position: f64,
    /// On its yaw on the table, about the vertical through its centre, rad.
    pub placement_yaw: f64,
    /// On its turn in the gripper about the approach axis (tool z), once grasped, rad.
    pub grasp_yaw: f64,
    /// On its turn in the gripper about the closing axis (tool x): its axis tilts in the pads'
    /// plane, rad.
    pub grasp_tilt: f64,
}

/// ± bounds on the stick of the true scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "TolerancesConfig::none_stick")]
pub struct StickTolerances {
    /// On each of its three sizes, independently, m.
    pub size: f64,
    /// On where it lies on the table, in world x and y each, m.
    pub placement_position: f64,
    /// On its yaw on the table, about the vertical through its centre, rad.
    pub placement_yaw: f64,
    /// On its turn in the gripper about the approach axis (tool z), once grasped, rad.
    pub grasp_yaw: f64,
    /// On its turn in the gripper about the closing axis (tool x): its long axis pitches, rad.
    pub grasp_pitch: f64,
}

/// How far the true scene of a trial may deviate from the configured one. Each figure is the
/// bound of a uniform draw in ±bound, made once per seed when the cell is built (see
/// [`Scene`](crate::Scene)); 0 keeps that quantity exact. Left out, a figure is 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "TolerancesConfig::none")]
pub struct TolerancesConfig {
    pub holes: HoleTolerances,
    pub pin: PinTolerances,
    pub stick: StickTolerances,
}

impl TolerancesConfig {
    /// No variation: the configured scene exactly, in every trial.
    pub const fn none() -> Self {
        Self {
            holes: Self::none_holes(),
            pin: Self::none_pin(),
            stick: Self::none_stick(),
        }
    }

    const fn none_holes() -> HoleTolerances {
        HoleTolerances {
            along: 0.0,
            across: 0.0,
            diameter: 0.0,
        }
    }

    const fn none_pin() -> PinTolerances {
        PinTolerances {
            radius: 0.0,
            length: 0.0,
            placement_position: 0.0,
            placement_yaw: 0.0,
            grasp_yaw: 0.0,
            grasp_tilt: 0.0,
        }
    }

    const fn none_stick() -> StickTolerances {
        StickTolerances {
            size: 0.0,
            placement_position: 0.0,
            placement_yaw: 0.0,
            grasp_yaw: 0.0,
            grasp_pitch: 0.0,
        }
    }

    /// The paper cell's tolerances as estimated (the paper states none; where each figure
    /// comes from: `docs/simulation.md`, "The randomised scene"). Holes ±0.5 mm along and
    /// across; every dimension ±0.05 mm as a drawing states it (the pin's and the holes'
    /// diameters, so the pin's radius ±0.025 mm); grasps ±0.05 rad about both axes; placement
    /// on the table ±3 mm and ±0.02 rad.
    pub const fn paper() -> Self {
        Self {
            holes: HoleTolerances {
                along: 0.0005,
                across: 0.0005,
                diameter: 0.00005,
            },
            pin: PinTolerances {
                radius: 0.000025,
                length: 0.00005,
                placement_position: 0.003,
                placement_yaw: 0.02,
                grasp_yaw: 0.05,
                grasp_tilt: 0.05,
            },
            stick: StickTolerances {
                size: 0.00005,
                placement_position: 0.003,
                placement_yaw: 0.02,
                grasp_yaw: 0.05,
                grasp_pitch: 0.05,
            },
        }
    }

    /// Every bound with its field path and the largest value that still makes sense.
    fn bounds(&self) -> [(&'static str, f64, f64, &'static str); 14] {
        // Angles: beyond 0.5 rad the grasp and placement models mean nothing. Positions: 0.1 m
        // keeps the objects in reach. Holes: 1 cm. Dimensions: 1 mm (more is a unit typo).
        let (h, p, s) = (&self.holes, &self.pin, &self.stick);
        [
            ("tolerances.holes.along", h.along, 0.01, "m"),
            ("tolerances.holes.across", h.across, 0.01, "m"),
            ("tolerances.holes.diameter", h.diameter, 0.001, "m"),
            ("tolerances.pin.radius", p.radius, 0.001, "m"),
            ("tolerances.pin.length", p.length, 0.001, "m"),
            (
                "tolerances.pin.placement_position",
                p.placement_position,
                0.1,
                "m",
            ),
            ("tolerances.pin.placement_yaw", p.placement_yaw, 0.5, "rad"),
            ("tolerances.pin.grasp_yaw", p.grasp_yaw, 0.5, "rad"),
            ("tolerances.pin.grasp_tilt", p.grasp_tilt, 0.5, "rad"),
            ("tolerances.stick.size", s.size, 0.001, "m"),
            (
                "tolerances.stick.placement_position",
                s.placement_position,
                0.1,
                "m",
            ),
            (
                "tolerances.stick.placement_yaw",
                s.placement_yaw,
                0.5,
                "rad",
            ),
            ("tolerances.stick.grasp_yaw", s.grasp_yaw, 0.5, "rad"),
            ("tolerances.stick.grasp_pitch", s.grasp_pitch, 0.5, "rad"),
        ]
    }
}

impl Default for TolerancesConfig {
    fn default() -> Self {
        Self::none()
    }
}

/// Everything the simulated cell needs. [`SimConfig::paper`] is the paper's cell.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default = "SimConfig::paper")]
pub struct SimConfig {
    /// Control (and sensor) period, s. Physics substeps subdivide it.
    pub control_period: f64,
    pub left: ArmConfig,
    pub right: ArmConfig,
    pub workspace: WorkspaceConfig,
    /// Flange → tool point (the closed fingertips' centre).
    #[schemars(with = "SimToolStack")]
    pub tool: ToolStack,
    pub compliance: ComplianceConfig,
    pub contact: ContactConfig,
    pub gripper: GripperConfig,
    pub ft: FtConfig,
    pub tracker: TrackerConfig,
    pub table: TableConfig,
    pub pin: PinConfig,
    pub stick: StickConfig,
    /// How far the true scene of a trial may deviate from this one: ± bounds of uniform draws
    /// made once per seed. All 0 ([`SimConfig::paper`]): the perfect scene.
    pub tolerances: TolerancesConfig,
}

/// Distance between the two arm bases (paper, Section III), m.
pub const ARM_BASE_DISTANCE: f64 = 1.042;

impl Default for SimConfig {
    fn default() -> Self {
        Self::paper()
    }
}

impl SimConfig {
    /// The paper's cell. World frame: z up, the table top is z = 0, the arm bases stand on it at
    /// y = ±0.521 m facing +x (left at +y). The pin lies on the table in front of the left arm,
    /// its axis along world x; the stick lies in front of the right arm, its long side along x,
    /// with three holes on its middle axis at x = −50, 0, +50 mm.
    pub fn paper() -> Self {
        let d = ARM_BASE_DISTANCE / 2.0;
        let arm = |y: f64| ArmConfig {
            base: PoseConfig::new([0.0, y, 0.0], [0.0; 3]),
            home_tool: PoseConfig::new([0.35, 0.0, 0.30], [PI, 0.0, 0.0]),
            servo_lag: 0.015,
            lab_wrist_limits: false,
        };
        let r = 0.004;
        Self {
            control_period: 0.001,
            left: arm(d),
            right: arm(-d),
            workspace: WorkspaceConfig {
                min: [-0.3, -1.0, -0.02],
                max: [1.0, 1.0, 1.2],
            },
            tool: ToolStack::lab_default(),
            compliance: ComplianceConfig {
                lateral_stiffness: 2.0e4,
                axial_stiffness: 3.0e4,
                damping_ratio: 0.7,
                mass: 0.4,
                max_deflection: 0.01,
            },
            contact: ContactConfig {
                stiffness: 4.0e5,
                damping_ratio: 0.3,
                friction: 0.3,
                pad_friction: 0.5,
                materials: MaterialsConfig::default(),
                pairs: PairsConfig::default(),
                regularization_velocity: 1.0e-5,
                omega_h: 0.5,
                max_substeps: 64,
            },
            gripper: GripperConfig {
                pad_width: 0.022,
                pad_length: 0.035,
                tip_probe_radius: 0.0015,
                grasp_friction: 0.4,
                min_grasp_depth: 0.002,
                min_grasp_overlap: 0.003,
                slip_stiffness: 2.0e4,
                pivot_stiffness: 200.0,
                initial_width: 0.085,
                advance_peak: 0.0002,
                advance_peak_width: 0.025,
            },
            ft: FtConfig {
                sensor_offset: 0.024,
                end_effector_mass: 0.9,
                end_effector_com: [0.0, 0.0, 0.07],
                // A 0.9 kg box of 75 x 90 x 140 mm (the 2F-85 and its coupling; Robotiq gives
                // no inertia): m (b² + h²) / 12 per axis.
                end_effector_inertia: [2.08e-3, 1.89e-3, 1.03e-3, 0.0, 0.0, 0.0],
                noise_force: [0.01, 0.01, 0.02],
                noise_torque: [3.0e-4, 3.0e-4, 2.0e-4],
                offset_force_max: 0.5,
                offset_torque_max: 0.02,
            },
            tracker: TrackerConfig {
                rate_hz: 50.0,
                position_error_max: 0.003,
                orientation_error_max: 0.05,
                position_jitter: 1.0e-4,
                orientation_jitter: 5.0e-4,
            },
            table: TableConfig {
                top_z: 0.0,
                extent: [-0.3, 1.2, -1.2, 1.2],
            },
            pin: PinConfig {
                radius: r,
                length: 0.030,
                edge_radius: 0.0004,
                mass: 0.0118,
                pose: PoseConfig::new([0.385, d, r], [0.0, FRAC_PI_2, 0.0]),
            },
            stick: StickConfig {
                size: [0.270, 0.050, 0.020],
                mass: 0.16,
                pose: PoseConfig::new([0.40, -d, 0.010], [0.0; 3]),
                holes: vec![
                    HoleConfig { x: -0.05, y: 0.0 },
                    HoleConfig { x: 0.0, y: 0.0 },
                    HoleConfig { x: 0.05, y: 0.0 },
                ],
                hole_diameter: 0.0081,
                hole_depth: 0.015,
                hole_edge_radius: 0.0002,
            },
            tolerances: TolerancesConfig::none(),
        }
    }

    /// The paper's cell with its tolerances ([`TolerancesConfig::paper`]): a different true
    /// scene for every seed (`trees/cells/paper_varied.yaml`).
    pub fn paper_varied() -> Self {
        Self {
            tolerances: TolerancesConfig::paper(),
            ..Self::paper()
        }
    }

    /// Checks every figure. The first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = |field: &'static str, v: f64| -> Result<(), ConfigError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::NotPositive { field, value: v })
            }
        };
        let nonneg = |field: &'static str, v: f64| -> Result<(), ConfigError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ConfigError::Negative { field, value: v })
            }
        };
        // Sizes bound the simulator's work (contact probes per millimetre, substeps): a typo such
        // as `length: 1e308` must be refused, not tried.
        let dim = |field: &'static str, v: f64, max: f64| -> Result<(), ConfigError> {
            pos(field, v)?;
            if v <= max {
                Ok(())
            } else {
                Err(ConfigError::Invalid {
                    field,
                    reason: format!("{v} is larger than the simulator handles ({max})"),
                })
            }
        };
        pos("control_period", self.control_period)?;
        if !(1e-4..=0.01).contains(&self.control_period) {
            return Err(ConfigError::Invalid {
                field: "control_period",
                reason: format!("{} s is outside [0.1 ms, 10 ms]", self.control_period),
            });
        }
        let pose = |field: &'static str, p: &PoseConfig| -> Result<(), ConfigError> {
            if p.is_plausible() {
                Ok(())
            } else {
                Err(ConfigError::Invalid {
                    field,
                    reason: format!(
                        "xyz {:?} rpy {:?} must be finite, within 100 m and 100 rad",
                        p.xyz, p.rpy
                    ),
                })
            }
        };
        let finite3 = |field: &'static str, v: &[f64; 3], max: f64| -> Result<(), ConfigError> {
            match v.iter().position(|x| !(x.is_finite() && x.abs() <= max)) {
                None => Ok(()),
                Some(i) => Err(ConfigError::Invalid {
                    field,
                    reason: format!("element {i} is {}, not a finite value within {max}", v[i]),
                }),
            }
        };
        // A body's inertia: finite, not negative, and each principal moment at most the sum of
        // the other two (a physical body; the identification refuses others too).
        let check_inertia = |field: &'static str, i: &[f64; 6]| -> Result<(), ConfigError> {
            let bad = |reason: String| Err(ConfigError::Invalid { field, reason });
            if let Some(k) = i.iter().position(|x| !(x.is_finite() && x.abs() <= 10.0)) {
                return bad(format!(
                    "element {k} is {}, not a finite value within 10 kg m²",
                    i[k]
                ));
            }
            let m = nalgebra::Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2]);
            let mut p: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
            p.sort_by(f64::total_cmp);
            if p[0] < -1e-12 || p[2] > p[0] + p[1] + 1e-12 {
                return bad(format!(
                    "principal moments {:.3e}, {:.3e}, {:.3e} kg m² are not a physical body's (each must be positive and at most the sum of the other two)",
                    p[0], p[1], p[2]
                ));
            }
            Ok(())
        };
        pose("left.base", &self.left.base)?;
        pose("left.home_tool", &self.left.home_tool)?;
        pos("left.servo_lag", self.left.servo_lag)?;
        pose("right.base", &self.right.base)?;
        pose("right.home_tool", &self.right.home_tool)?;
        pos("right.servo_lag", self.right.servo_lag)?;
        finite3("workspace.min", &self.workspace.min, 100.0)?;
        finite3("workspace.max", &self.workspace.max, 100.0)?;
        for seg in &self.tool.segments {
            finite3("tool.segments", &seg.origin.xyz, 1.0)?;
            finite3("tool.segments", &seg.origin.rpy, 100.0)?;
        }
        for i in 0..3 {
            if self.workspace.min[i].partial_cmp(&self.workspace.max[i])
                != Some(std::cmp::Ordering::Less)
            {
                return Err(ConfigError::Invalid {
                    field: "workspace",
                    reason: format!("min[{i}] must be below max[{i}]"),
                });
            }
        }
        let c = &self.compliance;
        pos("compliance.lateral_stiffness", c.lateral_stiffness)?;
        pos("compliance.axial_stiffness", c.axial_stiffness)?;
        nonneg("compliance.damping_ratio", c.damping_ratio)?;
        pos("compliance.mass", c.mass)?;
        dim("compliance.max_deflection", c.max_deflection, 0.1)?;
        let k = &self.contact;
        dim("contact.stiffness", k.stiffness, MAX_CONTACT_STIFFNESS)?;
        nonneg("contact.damping_ratio", k.damping_ratio)?;
        nonneg("contact.friction", k.friction)?;
        nonneg("contact.pad_friction", k.pad_friction)?;
        k.validate_materials()?;
        pos("contact.regularization_velocity", k.regularization_velocity)?;
        pos("contact.omega_h", k.omega_h)?;
        if k.omega_h > 1.0 {
            return Err(ConfigError::Invalid {
                field: "contact.omega_h",
                reason: format!(
                    "{} > 1 is not stable for the explicit contact spring",
                    k.omega_h
                ),
            });
        }
        if k.max_substeps > 10_000 {
            return Err(ConfigError::Invalid {
                field: "contact.max_substeps",
                reason: format!("{} is more than 10000 substeps per step", k.max_substeps),
            });
        }
        if k.max_substeps == 0 {
            return Err(ConfigError::NotPositive {
                field: "contact.max_substeps",
                value: 0.0,
            });
        }
        let g = &self.gripper;
        dim("gripper.pad_width", g.pad_width, 0.1)?;
        dim("gripper.pad_length", g.pad_length, 0.2)?;
        dim("gripper.tip_probe_radius", g.tip_probe_radius, 0.05)?;
        nonneg("gripper.grasp_friction", g.grasp_friction)?;
        nonneg("gripper.min_grasp_depth", g.min_grasp_depth)?;
        nonneg("gripper.min_grasp_overlap", g.min_grasp_overlap)?;
        pos("gripper.slip_stiffness", g.slip_stiffness)?;
        pos("gripper.pivot_stiffness", g.pivot_stiffness)?;
        nonneg("gripper.initial_width", g.initial_width)?;
        if g.initial_width > 0.085 {
            return Err(ConfigError::Invalid {
                field: "gripper.initial_width",
                reason: format!("{} m is beyond the 85 mm stroke", g.initial_width),
            });
        }
        dim("gripper.advance_peak_width", g.advance_peak_width, 0.085)?;
        nonneg("gripper.advance_peak", g.advance_peak)?;
        let f = &self.ft;
        nonneg("ft.sensor_offset", f.sensor_offset)?;
        nonneg("ft.end_effector_mass", f.end_effector_mass)?;
        finite3("ft.end_effector_com", &f.end_effector_com, 1.0)?;
        check_inertia("ft.end_effector_inertia", &f.end_effector_inertia)?;
        for v in f.noise_force.iter().chain(f.noise_torque.iter()) {
            nonneg("ft.noise", *v)?;
        }
        nonneg("ft.offset_force_max", f.offset_force_max)?;
        nonneg("ft.offset_torque_max", f.offset_torque_max)?;
        let t = &self.tracker;
        dim("tracker.rate_hz", t.rate_hz, 10000.0)?;
        nonneg("tracker.position_error_max", t.position_error_max)?;
        nonneg("tracker.orientation_error_max", t.orientation_error_max)?;
        nonneg("tracker.position_jitter", t.position_jitter)?;
        nonneg("tracker.orientation_jitter", t.orientation_jitter)?;
        let t = &self.table;
        if !(t.top_z.is_finite() && t.top_z.abs() <= 100.0) {
            return Err(ConfigError::Invalid {
                field: "table.top_z",
                reason: format!("{} is not a finite height within 100 m", t.top_z),
            });
        }
        let e = t.extent;
        if !(e.iter().all(|v| v.is_finite() && v.abs() <= 100.0) && e[0] < e[1] && e[2] < e[3]) {
            return Err(ConfigError::Invalid {
                field: "table.extent",
                reason: format!(
                    "{e:?} must be finite [xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax"
                ),
            });
        }
        let p = &self.pin;
        dim("pin.radius", p.radius, 0.1)?;
        dim("pin.length", p.length, 0.5)?;
        dim("pin.mass", p.mass, 100.0)?;
        nonneg("pin.edge_radius", p.edge_radius)?;
        if 2.0 * p.edge_radius >= p.radius.min(p.length / 2.0) {
            return Err(ConfigError::Invalid {
                field: "pin.edge_radius",
                reason: "the edge round must be smaller than half the radius".into(),
            });
        }
        let s = &self.stick;
        for v in s.size {
            dim("stick.size", v, 2.0)?;
        }
        dim("stick.mass", s.mass, 100.0)?;
        dim("stick.hole_diameter", s.hole_diameter, 0.2)?;
        dim("stick.hole_depth", s.hole_depth, 0.5)?;
        nonneg("stick.hole_edge_radius", s.hole_edge_radius)?;
        if s.hole_depth >= s.size[2] {
            return Err(ConfigError::Invalid {
                field: "stick.hole_depth",
                reason: format!(
                    "{} m is not less than the stick's thickness {} m (holes are blind)",
                    s.hole_depth, s.size[2]
                ),
            });
        }
        if s.hole_diameter <= 2.0 * p.radius {
            return Err(ConfigError::PinDoesNotFit {
                pin_diameter: 2.0 * p.radius,
                hole_diameter: s.hole_diameter,
            });
        }
        let rh = s.hole_diameter / 2.0 + s.hole_edge_radius;
        for (i, h) in s.holes.iter().enumerate() {
            if !(h.x.abs() + rh < s.size[0] / 2.0 && h.y.abs() + rh < s.size[1] / 2.0) {
                return Err(ConfigError::HoleOutsideStick { index: i });
            }
            for (j, o) in s.holes.iter().enumerate().skip(i + 1) {
                if ((h.x - o.x).powi(2) + (h.y - o.y).powi(2)).sqrt() < 2.0 * rh {
                    return Err(ConfigError::HolesOverlap {
                        first: i,
                        second: j,
                    });
                }
            }
        }
        pose("pin.pose", &p.pose)?;
        pose("stick.pose", &s.pose)?;
        self.validate_tolerances()
    }

    /// Each bound is finite, non-negative and plausible, and the worst case they allow is
    /// still a valid scene, so that no seed draws one that is not: the widest pin fits the
    /// narrowest hole, and every hole stays inside the smallest stick and clear of the others.
    fn validate_tolerances(&self) -> Result<(), ConfigError> {
        let t = &self.tolerances;
        for (field, v, max, unit) in t.bounds() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::Negative { field, value: v });
            }
            if v > max {
                return Err(ConfigError::Invalid {
                    field,
                    reason: format!("±{v} is more than the simulator's ±{max} {unit}"),
                });
            }
        }
        let (p, s) = (&self.pin, &self.stick);
        let widest_pin = 2.0 * (p.radius + t.pin.radius);
        let narrowest_hole = s.hole_diameter - t.holes.diameter;
        // 1 nm of slack: the worst case may be a zero-clearance fit (rounding aside).
        if narrowest_hole < widest_pin - 1e-9 {
            return Err(ConfigError::Invalid {
                field: "tolerances.holes.diameter",
                reason: format!(
                    "with tolerances.pin.radius, a seed could draw a pin ⌀{:.4} mm wider than its hole ⌀{:.4} mm",
                    widest_pin * 1e3,
                    narrowest_hole * 1e3
                ),
            });
        }
        let thinnest = (p.radius - t.pin.radius).min((p.length - t.pin.length) / 2.0);
        if 2.0 * p.edge_radius >= thinnest {
            return Err(ConfigError::Invalid {
                field: "tolerances.pin.radius",
                reason: "the smallest pin a seed could draw is too small for its edge round".into(),
            });
        }
        let smallest = s.size.map(|v| v - t.stick.size);
        if s.hole_depth >= smallest[2] {
            return Err(ConfigError::Invalid {
                field: "tolerances.stick.size",
                reason: format!(
                    "a seed could draw a stick {} m thick, not more than the holes' depth {} m",
                    smallest[2], s.hole_depth
                ),
            });
        }
        let rh = (s.hole_diameter + t.holes.diameter) / 2.0 + s.hole_edge_radius;
        for (i, h) in s.holes.iter().enumerate() {
            if h.x.abs() + t.holes.along + rh >= smallest[0] / 2.0 {
                return Err(ConfigError::Invalid {
                    field: "tolerances.holes.along",
                    reason: format!("a seed could draw hole {i} (0-based) off the stick's end"),
                });
            }
            if h.y.abs() + t.holes.across + rh >= smallest[1] / 2.0 {
                return Err(ConfigError::Invalid {
                    field: "tolerances.holes.across",
                    reason: format!("a seed could draw hole {i} (0-based) off the stick's side"),
                });
            }
            for (j, o) in s.holes.iter().enumerate().skip(i + 1) {
                let apart = (h.x - o.x).hypot(h.y - o.y);
                if apart - 2.0 * t.holes.along.hypot(t.holes.across) < 2.0 * rh {
                    return Err(ConfigError::Invalid {
                        field: "tolerances.holes.along",
                        reason: format!("a seed could draw holes {i} and {j} overlapping"),
                    });
                }
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------- reading over the paper's

overlay_by_replacing!(
    f64,
    u32,
    bool,
    [f64; 3],
    [f64; 6],
    [f64; 4],
    Vec<HoleConfig>,
    Vec<ToolSegment>
);
overlay_struct!(PoseConfig, "a pose" { xyz, rpy });
overlay_struct!(ArmConfig, "an arm" { base, home_tool, servo_lag, lab_wrist_limits });
overlay_struct!(WorkspaceConfig, "the workspace box" { min, max });
overlay_struct!(ToolStack, "the tool stack" { segments });
overlay_struct!(ComplianceConfig, "the compliance" {
    lateral_stiffness, axial_stiffness, damping_ratio, mass, max_deflection
});
overlay_struct!(ContactConfig, "the contact model" {
    stiffness, damping_ratio, friction, pad_friction, materials, pairs,
    regularization_velocity, omega_h, max_substeps
});
overlay_struct!(GripperConfig, "the gripper" {
    pad_width, pad_length, tip_probe_radius, grasp_friction, min_grasp_depth,
    min_grasp_overlap, slip_stiffness, pivot_stiffness, initial_width,
    advance_peak, advance_peak_width
});
overlay_struct!(FtConfig, "the F/T sensor" {
    sensor_offset, end_effector_mass, end_effector_com, end_effector_inertia, noise_force,
    noise_torque, offset_force_max, offset_torque_max
});
overlay_struct!(TrackerConfig, "the tracker" {
    rate_hz, position_error_max, orientation_error_max, position_jitter, orientation_jitter
});
overlay_struct!(TableConfig, "the table" { top_z, extent });
overlay_struct!(PinConfig, "the pin" { radius, length, edge_radius, mass, pose });
overlay_struct!(StickConfig, "the stick" {
    size, mass, pose, holes, hole_diameter, hole_depth, hole_edge_radius
});
overlay_struct!(HoleTolerances, "the holes' tolerances" { along, across, diameter });
overlay_struct!(PinTolerances, "the pin's tolerances" {
    radius, length, placement_position, placement_yaw, grasp_yaw, grasp_tilt
});
overlay_struct!(StickTolerances, "the stick's tolerances" {
    size, placement_position, placement_yaw, grasp_yaw, grasp_pitch
});
overlay_struct!(TolerancesConfig, "the tolerances" { holes, pin, stick });
overlay_struct!(SimConfig, "the simulated scene" {
    control_period, left, right, workspace, tool, compliance, contact, gripper, ft, tracker,
    table, pin, stick, tolerances
});

/// A document is read over [`SimConfig::paper`]: what it leaves out is the paper's.
impl<'de> Deserialize<'de> for SimConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        crate::overlay::over(SimConfig::paper(), d)
    }
}

// The schema's view of the same rules: nothing required, the paper's value as each default.

/// A pose in the `sim` section: a part left out keeps the paper's (not 0).
#[derive(schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // schema only
struct SimPose {
    /// Position, m.
    #[schemars(default = "zero3", skip_serializing_if = "no_schema_default")]
    xyz: [f64; 3],
    /// Fixed-axis roll, pitch, yaw, rad.
    #[schemars(default = "zero3", skip_serializing_if = "no_schema_default")]
    rpy: [f64; 3],
}

/// The tool stack in the `sim` section: the segments are replaced whole.
#[derive(schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // schema only
struct SimToolStack {
    /// Segments from the flange outwards.
    #[schemars(default = "paper_tool_segments")]
    segments: Vec<ToolSegment>,
}

fn zero3() -> [f64; 3] {
    [0.0; 3]
}

/// Optional in the schema, without a default: the default depends on where the type is used
/// (the property that holds it carries it).
fn no_schema_default<T>(_: &T) -> bool {
    true
}

fn paper_tool_segments() -> Vec<ToolSegment> {
    ToolStack::lab_default().segments
}

fn paper_arm() -> ArmConfig {
    SimConfig::paper().left
}

fn paper_arm_base() -> PoseConfig {
    SimConfig::paper().left.base
}

fn paper_workspace() -> WorkspaceConfig {
    SimConfig::paper().workspace
}

fn paper_compliance() -> ComplianceConfig {
    SimConfig::paper().compliance
}

fn paper_contact() -> ContactConfig {
    SimConfig::paper().contact
}

fn paper_gripper() -> GripperConfig {
    SimConfig::paper().gripper
}

fn paper_ft() -> FtConfig {
    SimConfig::paper().ft
}

fn paper_tracker() -> TrackerConfig {
    SimConfig::paper().tracker
}

fn paper_table() -> TableConfig {
    SimConfig::paper().table
}

fn paper_pin() -> PinConfig {
    SimConfig::paper().pin
}

fn paper_stick() -> StickConfig {
    SimConfig::paper().stick
}

impl ConfigError {
    /// The offending field's path in the `sim` section (`table.top_z`), when there is one.
    pub fn field(&self) -> Option<String> {
        match self {
            ConfigError::NotPositive { field, .. }
            | ConfigError::Negative { field, .. }
            | ConfigError::Invalid { field, .. } => Some(field.to_string()),
            ConfigError::PinDoesNotFit { .. } => Some("stick.hole_diameter".into()),
            ConfigError::HoleOutsideStick { index } => Some(format!("stick.holes.{index}")),
            ConfigError::HolesOverlap { second, .. } => Some(format!("stick.holes.{second}")),
            ConfigError::HomeUnreachable { side, .. } => Some(format!("{side}.home_tool")),
        }
    }
}

/// Why a [`SimConfig`] is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("{field} must be positive and finite, got {value}")]
    NotPositive { field: &'static str, value: f64 },
    #[error("{field} must be non-negative and finite, got {value}")]
    Negative { field: &'static str, value: f64 },
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    #[error(
        "the pin (diameter {pin_diameter} m) does not fit the holes (diameter {hole_diameter} m)"
    )]
    PinDoesNotFit {
        pin_diameter: f64,
        hole_diameter: f64,
    },
    #[error("stick hole {index} (0-based) does not lie inside the stick's top face")]
    HoleOutsideStick { index: usize },
    #[error("stick holes {first} and {second} overlap")]
    HolesOverlap { first: usize, second: usize },
    #[error("the {side} arm's home pose cannot be reached: {reason}")]
    HomeUnreachable { side: &'static str, reason: String },
}
