//! The `mock:` section of a cell file: a plausible world for the mock devices, so a tree can be
//! dry-run on them (`trees/cells/dry_run_mock.yaml`). No physics: the tracker knows fixed
//! bodies, a gripper closes onto an object of a given width, and a wrist sensor feels a flat
//! surface as a spring, in its arm's base frame.

use driver_mock::{MockCell, Side, Spring, WrenchFrame};
use driver_sim::PoseConfig;
use schemars::JsonSchema;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The scripted world of the mock devices.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MockScene {
    /// Rigid bodies the mock tracker reports, by name: their pose in the world (tracker) frame.
    #[serde(default)]
    pub bodies: BTreeMap<String, PoseConfig>,
    #[serde(default)]
    pub left: MockSideScene,
    #[serde(default)]
    pub right: MockSideScene,
}

/// One arm's scripted world.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MockSideScene {
    /// The gripper closes onto an object this wide, m (and reports it); left out, it closes on
    /// nothing.
    #[serde(default)]
    pub object_width: Option<f64>,
    /// A flat surface the wrist sensor feels when the tool point goes below it: its height in
    /// the arm's base frame, m.
    #[serde(default)]
    pub surface_z: Option<f64>,
    /// The surface's stiffness, N/m (the sensor's and fingers' series compliance).
    #[serde(default = "default_stiffness")]
    pub surface_stiffness: f64,
}

fn default_stiffness() -> f64 {
    1e4
}

impl Default for MockSideScene {
    fn default() -> Self {
        Self {
            object_width: None,
            surface_z: None,
            surface_stiffness: default_stiffness(),
        }
    }
}

impl MockScene {
    /// A value out of range: (the path below `mock`, why).
    pub fn validate(&self) -> Result<(), (Vec<String>, String)> {
        for (name, p) in &self.bodies {
            if name.is_empty() {
                return Err((vec!["bodies".into()], "a body needs a name".into()));
            }
            if !p
                .xyz
                .iter()
                .chain(&p.rpy)
                .all(|v| v.is_finite() && v.abs() < 100.0)
            {
                return Err((
                    vec!["bodies".into(), name.clone()],
                    "must be finite, within 100 m and 100 rad".into(),
                ));
            }
        }
        for (role, s) in [("left", &self.left), ("right", &self.right)] {
            if let Some(w) = s.object_width
                && !(w.is_finite() && (0.0..=0.2).contains(&w))
            {
                return Err((
                    vec![role.into(), "object_width".into()],
                    format!("must be in [0, 0.2] m, got {w}"),
                ));
            }
            if let Some(z) = s.surface_z
                && !(z.is_finite() && z.abs() < 10.0)
            {
                return Err((
                    vec![role.into(), "surface_z".into()],
                    format!("must be finite and within 10 m, got {z}"),
                ));
            }
            if !(s.surface_stiffness.is_finite() && (1.0..=1e9).contains(&s.surface_stiffness)) {
                return Err((
                    vec![role.into(), "surface_stiffness".into()],
                    format!("must be in [1, 1e9] N/m, got {}", s.surface_stiffness),
                ));
            }
        }
        Ok(())
    }

    /// Scripts the mock devices.
    pub fn apply(&self, mock: &MockCell) {
        for (name, p) in &self.bodies {
            mock.tracker().set_body(name, p.pose());
        }
        for (side, s) in [(Side::Left, &self.left), (Side::Right, &self.right)] {
            if let Some(w) = s.object_width {
                mock.gripper(side).set_object_width(Some(w));
            }
            if let Some(z) = s.surface_z {
                mock.ft(side)
                    .set_spring(Spring::new(z, s.surface_stiffness, WrenchFrame::Tool));
            }
        }
    }
}
