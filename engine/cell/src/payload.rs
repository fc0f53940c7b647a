//! The identified payload: `devices.<role>.payload` in a cell file, and the payload file
//! `bt-cell identify run` writes (`payload: {mass, com, inertia}`, the same section).

use crate::{CellFileError, unknown_field_location, without_position};
use bt_yaml::Seg;
use force_control::{InertialParameters, Payload};
use nalgebra::Vector3;
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::Path;

/// The inertial parameters of what hangs below the wrist sensor, for the force controller's
/// compensation (weight and inertia). On a real arm it replaces `tool`'s mass and centre of
/// mass; on a simulated arm it replaces the simulator's own figures in the compensation only
/// (the simulated end-effector stays the `sim` section's), so an identified payload can be
/// tried against the truth.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PayloadConfig {
    /// kg, in (0, 100).
    pub mass: f64,
    /// The centre of mass in the sensor frame, m (within 1 m).
    pub com: [f64; 3],
    /// The inertia about the centre of mass, sensor axes, kg·m²: `[Ixx, Iyy, Izz, Ixy, Ixz,
    /// Iyz]`; positive definite, each principal moment at most the sum of the other two.
    pub inertia: [f64; 6],
}

impl PayloadConfig {
    pub fn payload(&self) -> Payload {
        let i = self.inertia;
        Payload {
            mass: self.mass,
            com_in_sensor: Vector3::from(self.com),
            inertia: Payload::inertia_from_components(&i),
        }
    }

    pub fn inertial_parameters(&self) -> InertialParameters {
        self.payload().inertial_parameters()
    }

    /// The field at fault and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.mass.is_finite() && self.mass > 0.0 && self.mass < 100.0) {
            return Err(("mass", format!("{} kg is not in (0, 100)", self.mass)));
        }
        if !self.com.iter().all(|v| v.is_finite() && v.abs() <= 1.0) {
            return Err(("com", "must be finite and within 1 m of the sensor".into()));
        }
        if !self
            .inertia
            .iter()
            .all(|v| v.is_finite() && v.abs() < 100.0)
        {
            return Err(("inertia", "must be finite (kg·m²)".into()));
        }
        self.inertial_parameters()
            .check_physical()
            .map_err(|e| ("inertia", e))
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadFile {
    payload: PayloadConfig,
}

/// Reads a payload file (`payload: {mass, com, inertia}`), every error located.
pub fn load_payload_file(path: &Path) -> Result<PayloadConfig, CellFileError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CellFileError {
        file: file.clone(),
        location: None,
        message: e.to_string(),
    })?;
    parse_payload_file(&text, &file)
}

/// Parses a payload file's text; `file` names it in errors.
pub fn parse_payload_file(text: &str, file: &str) -> Result<PayloadConfig, CellFileError> {
    let parsed: PayloadFile = serde_yaml_ng::from_str(text).map_err(|e| {
        let message = without_position(&e.to_string());
        CellFileError {
            file: file.to_string(),
            location: unknown_field_location(text, &message)
                .or(e.location().map(|l| (l.line(), l.column()))),
            message,
        }
    })?;
    parsed.payload.validate().map_err(|(field, why)| {
        let path = [Seg::Key("payload".into()), Seg::Key(field.into())];
        CellFileError {
            file: file.to_string(),
            location: bt_yaml::locate(text, &path),
            message: format!("payload.{field}: {why}"),
        }
    })?;
    Ok(parsed.payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "# identified\npayload:\n  mass: 0.9\n  com: [0.0, 0.001, 0.07]\n  inertia: [2.0e-3, 1.9e-3, 1.0e-3, 0.0, 0.0, 0.0]\n";

    #[test]
    fn a_payload_file_reads_and_its_errors_are_located() {
        let p = parse_payload_file(GOOD, "p.yaml").unwrap();
        assert_eq!(p.mass, 0.9);
        assert_eq!(p.payload().inertia[(1, 1)], 1.9e-3);
        let bad = GOOD.replace("mass: 0.9", "mass: -0.9");
        let e = parse_payload_file(&bad, "p.yaml").unwrap_err();
        assert_eq!(e.location, Some((3, 9)), "{e}");
        assert!(e.message.starts_with("payload.mass"), "{e}");
        let bad = GOOD.replace("1.0e-3, 0.0", "5.0e-3, 0.0");
        let e = parse_payload_file(&bad, "p.yaml").unwrap_err();
        assert!(e.message.contains("triangle"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(5), "{e}");
        let bad = GOOD.replace("  com:", "  comm:");
        let e = parse_payload_file(&bad, "p.yaml").unwrap_err();
        assert!(e.message.contains("unknown field `comm`"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
        let e = parse_payload_file("payload: {mass: 1, com: [0, 0], inertia: []}", "p.yaml")
            .unwrap_err();
        assert!(e.location.is_some(), "{e}");
        assert!(parse_payload_file("\u{0}", "p.yaml").is_err());
    }

    #[test]
    fn a_cell_files_payload_reaches_that_arms_force_controller() {
        let text = "name: x\ndevices:\n  left:\n    payload: {mass: 1.5, com: [0.01, -0.02, 0.05], inertia: [4.0e-3, 3.0e-3, 2.0e-3, 1.0e-4, 0.0, 0.0]}\n";
        let cell = crate::CellFile::parse(text, "c.yaml").unwrap();
        let built = cell.build(1).unwrap();
        let mut c = bt_host::lock_cell(&built.shared);
        let seen = |c: &mut bt_host::Cell, role: &str| {
            let mut p = None;
            c.configure_force(role, |fc| p = Some(fc.compensator.payload))
                .unwrap();
            p.unwrap()
        };
        let left = seen(&mut c, "left");
        assert_eq!(left.mass, 1.5);
        assert_eq!(left.com_in_sensor, Vector3::new(0.01, -0.02, 0.05));
        assert_eq!(left.inertia[(0, 1)], 1.0e-4);
        // The other arm keeps the simulator's own figures.
        assert_eq!(seen(&mut c, "right").mass, 0.9);
        // Validated in the cell file too, at the field.
        let bad = text.replace("mass: 1.5", "mass: 0");
        let e = crate::CellFile::parse(&bad, "c.yaml").unwrap_err();
        assert!(e.message.starts_with("devices.left.payload.mass"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(4), "{e}");
    }
}
