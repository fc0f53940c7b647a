//! The tool on the flange: the F/T sensor with its couplers, the gripper housing and the two
//! fingers, as boxes and a cylinder in the flange frame (z out of the flange, fingers closing
//! along y, as the simulator's tool frame).
//!
//! The lengths along z come from the arm's [`ToolStack`] (the sensor segment, then the gripper
//! segment to the tool point), so the geometry and the kinematics agree on where the tool point
//! is. The cross-sections are estimates of an ATI Gamma and a Robotiq 2F-85 from their data
//! sheets' outline figures, not CAD.

use arm_kinematics::{Pose, ToolStack};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::Vector as GVec;
use parry3d_f64::shape::{Cuboid, Cylinder, SharedShape};

use crate::parts::CellModelError;

/// Which piece of the tool a shape is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ToolPart {
    /// The F/T sensor and its couplers.
    Sensor,
    /// The gripper's housing and linkages.
    GripperBody,
    /// Finger 0 (on +y) or 1 (on −y).
    Finger(u8),
}

/// The gripper's outline. Lengths in m, in the gripper's frame (z along the approach, fingers
/// closing along y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripperGeometry {
    /// The housing box's size across x, y and along z, from the coupler face.
    pub housing: [f64; 3],
    /// Each finger's thickness along the closing direction y.
    pub finger_thickness: f64,
    /// Each finger's width across x.
    pub finger_width: f64,
    /// The pad length along z; the pads are centred on the tool point.
    pub pad_length: f64,
    /// The largest opening between the pads.
    pub max_opening: f64,
}

impl GripperGeometry {
    /// A Robotiq 2F-85: 85 mm stroke, 22 × 35 mm pads (the simulator's `pad_width`,
    /// `pad_length`), a housing of 75 × 90 × 95 mm (estimate).
    pub const fn robotiq_2f85() -> Self {
        GripperGeometry {
            housing: [0.075, 0.090, 0.095],
            finger_thickness: 0.012,
            finger_width: 0.022,
            pad_length: 0.035,
            max_opening: 0.085,
        }
    }
}

/// The tool's shapes in the flange frame, for one finger opening.
#[derive(Clone, Debug)]
pub struct ToolGeometry {
    sensor_radius: f64,
    sensor_length: f64,
    gripper_length: f64,
    gripper: GripperGeometry,
    opening: f64,
}

impl ToolGeometry {
    /// The tool of a two-segment stack along the flange z axis (sensor, then gripper to the tool
    /// point), as [`ToolStack::lab_default`], with an ATI Gamma (Ø 76 mm) sensor and the given
    /// gripper, fingers fully open.
    pub fn from_stack(stack: &ToolStack, gripper: GripperGeometry) -> Result<Self, CellModelError> {
        let along_z = |i: usize| -> Result<f64, CellModelError> {
            let seg = stack.segments.get(i).ok_or_else(|| {
                CellModelError::BadTool(format!(
                    "the tool stack has {} segments; the tool geometry needs two (sensor, gripper)",
                    stack.segments.len()
                ))
            })?;
            let [x, y, z] = seg.origin.xyz;
            let straight = x == 0.0 && y == 0.0 && seg.origin.rpy == [0.0; 3];
            if !(straight && z.is_finite() && z > 0.0) {
                return Err(CellModelError::BadTool(format!(
                    "segment `{}` must be a positive offset along z, got {:?}",
                    seg.name, seg.origin
                )));
            }
            Ok(z)
        };
        let sensor_length = along_z(0)?;
        let gripper_length = along_z(1)?;
        let dims = [
            gripper.housing[0],
            gripper.housing[1],
            gripper.housing[2],
            gripper.finger_thickness,
            gripper.finger_width,
            gripper.pad_length,
            gripper.max_opening,
        ];
        if dims.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(CellModelError::BadTool(format!(
                "gripper dimensions must be positive and finite: {gripper:?}"
            )));
        }
        if gripper.housing[2] >= gripper_length {
            return Err(CellModelError::BadTool(format!(
                "the gripper housing ({} m) reaches past the tool point ({gripper_length} m)",
                gripper.housing[2]
            )));
        }
        Ok(ToolGeometry {
            sensor_radius: 0.038,
            sensor_length,
            gripper_length,
            gripper,
            opening: gripper.max_opening,
        })
    }

    /// The lab's tool: [`ToolStack::lab_default`] with a Robotiq 2F-85.
    pub fn lab_default() -> Self {
        Self::from_stack(&ToolStack::lab_default(), GripperGeometry::robotiq_2f85())
            .expect("the lab's tool stack is two segments along z")
    }

    /// The opening between the pads, m.
    pub fn opening(&self) -> f64 {
        self.opening
    }

    /// Sets the opening between the pads (0 closed … `max_opening`).
    pub fn set_opening(&mut self, opening: f64) -> Result<(), CellModelError> {
        if !(opening.is_finite() && (0.0..=self.gripper.max_opening).contains(&opening)) {
            return Err(CellModelError::BadOpening {
                opening,
                max: self.gripper.max_opening,
            });
        }
        self.opening = opening;
        Ok(())
    }

    /// The flange → tool point distance along z.
    pub fn tool_point_z(&self) -> f64 {
        self.sensor_length + self.gripper_length
    }

    /// The shapes and their poses in the flange frame.
    pub fn shapes(&self) -> Vec<(ToolPart, SharedShape, Pose)> {
        let at = |x: f64, y: f64, z: f64| {
            Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
        };
        let cuboid =
            |hx: f64, hy: f64, hz: f64| SharedShape::new(Cuboid::new(GVec::new(hx, hy, hz)));
        let g = &self.gripper;
        let mut out = Vec::with_capacity(4);
        // parry's cylinder is along y; turn it onto the flange z.
        let sensor_pose = at(0.0, 0.0, 0.5 * self.sensor_length)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        out.push((
            ToolPart::Sensor,
            SharedShape::new(Cylinder::new(0.5 * self.sensor_length, self.sensor_radius)),
            sensor_pose,
        ));
        let coupler = self.sensor_length;
        out.push((
            ToolPart::GripperBody,
            cuboid(0.5 * g.housing[0], 0.5 * g.housing[1], 0.5 * g.housing[2]),
            at(0.0, 0.0, coupler + 0.5 * g.housing[2]),
        ));
        // Each finger runs from the housing to half a pad past the tool point.
        let z0 = coupler + g.housing[2];
        let z1 = self.tool_point_z() + 0.5 * g.pad_length;
        let y = 0.5 * self.opening + 0.5 * g.finger_thickness;
        for (k, side) in [(0u8, 1.0), (1u8, -1.0)] {
            out.push((
                ToolPart::Finger(k),
                cuboid(
                    0.5 * g.finger_width,
                    0.5 * g.finger_thickness,
                    0.5 * (z1 - z0),
                ),
                at(0.0, side * y, 0.5 * (z0 + z1)),
            ));
        }
        out
    }
}
