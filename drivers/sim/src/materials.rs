//! Per-material and per-pair contact parameters: which stiffness and friction a contact between
//! two surfaces uses (the rule and why: `docs/simulation.md`, "Contact materials").
//!
//! Stiffness is a property of each surface: two compliant surfaces pressed together are two
//! springs in series. Friction is a property of the pair (tribology tables list pairs; no
//! per-material combine rule is physics), so it is given per pair. Every new field is optional
//! and, left out, inherits the single figures of [`ContactConfig`] (`stiffness`, `friction`,
//! `pad_friction`), so the defaults are those figures exactly and the old keys keep working.

use crate::ObjectId;
use crate::config::{ConfigError, ContactConfig};
use crate::overlay::{overlay_by_replacing, overlay_struct};
use serde::Serialize;

/// The surfaces that touch in the simulated cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Material {
    Table,
    /// The stick (pine).
    Stick,
    /// The pin (steel).
    Pin,
    /// The finger pads.
    Pad,
}

impl Material {
    /// The material of a part.
    pub fn of(id: ObjectId) -> Self {
        match id {
            ObjectId::Pin => Material::Pin,
            ObjectId::Stick => Material::Stick,
        }
    }
}

/// The pairs of surfaces that can touch in the simulated cell (a free pin is touched by the
/// pads only; a held part touches the table and the other part).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactPair {
    PadTable,
    PadStick,
    PadPin,
    PinTable,
    PinStick,
    StickTable,
}

impl ContactPair {
    pub const ALL: [ContactPair; 6] = [
        ContactPair::PadTable,
        ContactPair::PadStick,
        ContactPair::PadPin,
        ContactPair::PinTable,
        ContactPair::PinStick,
        ContactPair::StickTable,
    ];

    /// The pair of two materials in either order, or `None` for two that never touch here.
    pub fn between(a: Material, b: Material) -> Option<Self> {
        use Material as M;
        Some(match (a, b) {
            (M::Pad, M::Table) | (M::Table, M::Pad) => ContactPair::PadTable,
            (M::Pad, M::Stick) | (M::Stick, M::Pad) => ContactPair::PadStick,
            (M::Pad, M::Pin) | (M::Pin, M::Pad) => ContactPair::PadPin,
            (M::Pin, M::Table) | (M::Table, M::Pin) => ContactPair::PinTable,
            (M::Pin, M::Stick) | (M::Stick, M::Pin) => ContactPair::PinStick,
            (M::Stick, M::Table) | (M::Table, M::Stick) => ContactPair::StickTable,
            _ => return None,
        })
    }

    pub fn materials(self) -> (Material, Material) {
        match self {
            ContactPair::PadTable => (Material::Pad, Material::Table),
            ContactPair::PadStick => (Material::Pad, Material::Stick),
            ContactPair::PadPin => (Material::Pad, Material::Pin),
            ContactPair::PinTable => (Material::Pin, Material::Table),
            ContactPair::PinStick => (Material::Pin, Material::Stick),
            ContactPair::StickTable => (Material::Stick, Material::Table),
        }
    }

    /// Its key under `contact.pairs`.
    pub fn name(self) -> &'static str {
        match self {
            ContactPair::PadTable => "pad_table",
            ContactPair::PadStick => "pad_stick",
            ContactPair::PadPin => "pad_pin",
            ContactPair::PinTable => "pin_table",
            ContactPair::PinStick => "pin_stick",
            ContactPair::StickTable => "stick_table",
        }
    }
}

/// One material's surface.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default)]
pub struct MaterialConfig {
    /// Surface stiffness per contact probe, N/m; a pair's stiffness is its two surfaces' in
    /// series, k_a·k_b/(k_a + k_b). `null`: twice `contact.stiffness` (half of a pair's
    /// compliance), so two such surfaces give `contact.stiffness` exactly.
    pub stiffness: Option<f64>,
}

/// The surface stiffness of each material. Left out, all `null`: every pair has
/// `contact.stiffness`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default)]
pub struct MaterialsConfig {
    /// The table top.
    pub table: MaterialConfig,
    /// The stick (pine).
    pub stick: MaterialConfig,
    /// The pin (steel).
    pub pin: MaterialConfig,
    /// The finger pads.
    pub pad: MaterialConfig,
}

/// One pair's figures, each overriding what the materials and the single figures give.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default)]
pub struct PairConfig {
    /// Normal stiffness per probe, N/m. `null`: the two materials' in series.
    pub stiffness: Option<f64>,
    /// Coulomb friction. `null`: `contact.pad_friction` for a pair with the pads,
    /// `contact.friction` for the others.
    pub friction: Option<f64>,
}

/// Explicit figures per pair of surfaces that can touch. Left out, all `null`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(default)]
pub struct PairsConfig {
    /// The pads on the table.
    pub pad_table: PairConfig,
    /// The pads on the stick, free or held by the other arm.
    pub pad_stick: PairConfig,
    /// The pads on the free pin.
    pub pad_pin: PairConfig,
    /// The held pin on the table.
    pub pin_table: PairConfig,
    /// The held pin on the stick (its top, the hole's mouth, wall and bottom).
    pub pin_stick: PairConfig,
    /// The held stick's corners on the table.
    pub stick_table: PairConfig,
}

impl MaterialsConfig {
    pub fn get(&self, m: Material) -> &MaterialConfig {
        match m {
            Material::Table => &self.table,
            Material::Stick => &self.stick,
            Material::Pin => &self.pin,
            Material::Pad => &self.pad,
        }
    }
}

impl PairsConfig {
    pub fn get(&self, p: ContactPair) -> &PairConfig {
        match p {
            ContactPair::PadTable => &self.pad_table,
            ContactPair::PadStick => &self.pad_stick,
            ContactPair::PadPin => &self.pad_pin,
            ContactPair::PinTable => &self.pin_table,
            ContactPair::PinStick => &self.pin_stick,
            ContactPair::StickTable => &self.stick_table,
        }
    }
}

/// What a contact between one pair of surfaces uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairParams {
    /// Normal stiffness per probe, N/m.
    pub stiffness: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
}

/// Two springs in series, k_a·k_b/(k_a + k_b), written as lo/(1 + lo/hi): symmetric, free of
/// overflow, and exactly k/2 for two equal springs k (so 2k and 2k give k bit for bit).
fn in_series(a: f64, b: f64) -> f64 {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    lo / (1.0 + lo / hi)
}

/// The largest stiffness a contact may have, N/m per probe: beyond it the substeps the
/// stability rule asks for are far past any `max_substeps`.
pub const MAX_CONTACT_STIFFNESS: f64 = 1e12;

impl ContactConfig {
    /// The surface stiffness of a material: its own, else twice the single figure.
    fn surface_stiffness(&self, m: Material) -> f64 {
        self.materials
            .get(m)
            .stiffness
            .unwrap_or(2.0 * self.stiffness)
    }

    /// The stiffness and friction of a pair: its own figure if given, else the materials' in
    /// series (stiffness) and the single figure of its kind (friction).
    pub fn pair(&self, pair: ContactPair) -> PairParams {
        let own = self.pairs.get(pair);
        let (a, b) = pair.materials();
        let stiffness = own
            .stiffness
            .unwrap_or_else(|| in_series(self.surface_stiffness(a), self.surface_stiffness(b)));
        let friction = own.friction.unwrap_or(if a == Material::Pad {
            self.pad_friction
        } else {
            self.friction
        });
        PairParams {
            stiffness,
            friction,
        }
    }

    /// Each material and pair figure given is finite, positive (stiffness, at most
    /// [`MAX_CONTACT_STIFFNESS`]) or non-negative (friction), and located at its field.
    pub(crate) fn validate_materials(&self) -> Result<(), ConfigError> {
        let stiffness = |field: &'static str, v: Option<f64>| match v {
            Some(v) if !(v.is_finite() && v > 0.0) => {
                Err(ConfigError::NotPositive { field, value: v })
            }
            Some(v) if v > MAX_CONTACT_STIFFNESS => Err(ConfigError::Invalid {
                field,
                reason: format!(
                    "{v} N/m is larger than the simulator handles ({MAX_CONTACT_STIFFNESS})"
                ),
            }),
            _ => Ok(()),
        };
        let m = &self.materials;
        stiffness("contact.materials.table.stiffness", m.table.stiffness)?;
        stiffness("contact.materials.stick.stiffness", m.stick.stiffness)?;
        stiffness("contact.materials.pin.stiffness", m.pin.stiffness)?;
        stiffness("contact.materials.pad.stiffness", m.pad.stiffness)?;
        let p = &self.pairs;
        for (field, pair) in [
            ("contact.pairs.pad_table.stiffness", &p.pad_table),
            ("contact.pairs.pad_stick.stiffness", &p.pad_stick),
            ("contact.pairs.pad_pin.stiffness", &p.pad_pin),
            ("contact.pairs.pin_table.stiffness", &p.pin_table),
            ("contact.pairs.pin_stick.stiffness", &p.pin_stick),
            ("contact.pairs.stick_table.stiffness", &p.stick_table),
        ] {
            stiffness(field, pair.stiffness)?;
        }
        for (field, pair) in [
            ("contact.pairs.pad_table.friction", &p.pad_table),
            ("contact.pairs.pad_stick.friction", &p.pad_stick),
            ("contact.pairs.pad_pin.friction", &p.pad_pin),
            ("contact.pairs.pin_table.friction", &p.pin_table),
            ("contact.pairs.pin_stick.friction", &p.pin_stick),
            ("contact.pairs.stick_table.friction", &p.stick_table),
        ] {
            if let Some(v) = pair.friction
                && !(v.is_finite() && v >= 0.0)
            {
                return Err(ConfigError::Negative { field, value: v });
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------- reading over the paper's

overlay_by_replacing!(Option<f64>);
overlay_struct!(MaterialConfig, "a material" { stiffness });
overlay_struct!(MaterialsConfig, "the materials" { table, stick, pin, pad });
overlay_struct!(PairConfig, "a pair of surfaces" { stiffness, friction });
overlay_struct!(PairsConfig, "the pairs of surfaces" {
    pad_table, pad_stick, pad_pin, pin_table, pin_stick, stick_table
});

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SimConfig;

    #[test]
    fn the_paper_defaults_are_the_single_figures_exactly() {
        let c = SimConfig::paper().contact;
        for p in ContactPair::ALL {
            let want = if p.materials().0 == Material::Pad {
                0.5
            } else {
                0.3
            };
            assert_eq!(
                c.pair(p),
                PairParams {
                    stiffness: 4.0e5,
                    friction: want
                },
                "{}",
                p.name()
            );
        }
    }

    #[test]
    fn springs_in_series_are_symmetric_and_exact_for_equal_springs() {
        for k in [0.1, 3.0e-7, 4.0e5, 1.0e4, 7.77e11] {
            assert_eq!(in_series(2.0 * k, 2.0 * k).to_bits(), k.to_bits(), "{k}");
        }
        assert_eq!(in_series(1.0e5, 8.0e5), in_series(8.0e5, 1.0e5));
        let k = in_series(1.0e5, 8.0e5);
        assert!((k - 8.0e5 / 9.0).abs() < 1e-9, "{k}");
    }

    #[test]
    fn every_pair_has_two_materials_that_give_it_back() {
        for p in ContactPair::ALL {
            let (a, b) = p.materials();
            assert_eq!(ContactPair::between(a, b), Some(p));
            assert_eq!(ContactPair::between(b, a), Some(p));
        }
        assert_eq!(ContactPair::between(Material::Pad, Material::Pad), None);
    }
}
