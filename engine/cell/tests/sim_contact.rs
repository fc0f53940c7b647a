//! The `sim.contact` section of a cell file: the robustness table's files that set the single
//! figures still set every pair of their kind, and the per-material and per-pair keys are
//! merged, validated and located like every other sim field.

use cell_assembly::{CellFile, CellFileError};
use driver_sim::{ContactPair, Material, SimConfig};
use std::path::{Path, PathBuf};

fn variation(name: &str) -> SimConfig {
    let dir: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../trees/cells/variation");
    CellFile::load(&dir.join(name))
        .expect("loads")
        .sim
        .expect("a sim cell")
}

fn err(text: &str) -> CellFileError {
    CellFile::parse(text, "c.yaml").unwrap_err()
}

#[test]
fn the_robustness_tables_single_figures_set_every_pair_of_their_kind() {
    for (file, k) in [
        ("stiffness_1e4.yaml", 1e4),
        ("stiffness_1e5.yaml", 1e5),
        ("stiffness_1e6.yaml", 1e6),
        ("stiffness_1e7.yaml", 1e7),
    ] {
        let c = variation(file).contact;
        for p in ContactPair::ALL {
            assert_eq!(c.pair(p).stiffness, k, "{file}: {}", p.name());
        }
    }
    for (file, mu) in [
        ("friction_0_15.yaml", 0.15),
        ("friction_0_30.yaml", 0.30),
        ("friction_0_45.yaml", 0.45),
        ("friction_0_60.yaml", 0.60),
    ] {
        let c = variation(file).contact;
        for p in ContactPair::ALL {
            let want = if p.materials().0 == Material::Pad {
                0.5
            } else {
                mu
            };
            assert_eq!(c.pair(p).friction, want, "{file}: {}", p.name());
        }
    }
}

#[test]
fn a_partial_contact_section_merges_and_the_new_keys_win_for_their_pair() {
    let c = CellFile::parse(
        "name: x\nsim:\n  contact:\n    stiffness: 1.0e6\n    friction: 0.2\n    materials: {table: {stiffness: 5.0e5}}\n    pairs:\n      pin_stick: {friction: 0.6}\n",
        "c.yaml",
    )
    .expect("parses")
    .sim
    .expect("sim")
    .contact;
    let mut want = SimConfig::paper().contact;
    want.stiffness = 1e6;
    want.friction = 0.2;
    want.materials.table.stiffness = Some(5e5);
    want.pairs.pin_stick.friction = Some(0.6);
    assert_eq!(c, want);
    let table_pair = 5e5 * 2e6 / (5e5 + 2e6);
    for p in ContactPair::ALL {
        let (k, mu) = (c.pair(p).stiffness, c.pair(p).friction);
        let (a, b) = p.materials();
        if a == Material::Table || b == Material::Table {
            assert!((k - table_pair).abs() < 1e-6, "{}: {k}", p.name());
        } else {
            assert_eq!(k, 1e6, "{}", p.name());
        }
        let want = match p {
            ContactPair::PinStick => 0.6,
            _ if a == Material::Pad => 0.5,
            _ => 0.2,
        };
        assert_eq!(mu, want, "{}", p.name());
    }
}

#[test]
fn a_misspelt_or_bad_contact_figure_is_located() {
    let e = err("name: x\nsim:\n  contact:\n    pairs:\n      pin_stik: {friction: 0.2}\n");
    assert_eq!(e.location.map(|l| l.0), Some(5), "{e}");
    assert!(
        e.message
            .contains("unknown field `pin_stik` (did you mean `pin_stick`?)"),
        "{e}"
    );
    let e = err("name: x\nsim:\n  contact:\n    materials:\n      pads: {stiffness: 1e5}\n");
    assert_eq!(e.location.map(|l| l.0), Some(5), "{e}");
    assert!(e.message.contains("did you mean `pad`"), "{e}");
    for (text, field, line) in [
        (
            "    pairs:\n      pin_stick: {friction: -0.1}\n",
            "sim.contact.pairs.pin_stick.friction",
            5,
        ),
        (
            "    materials:\n      stick:\n        stiffness: 0.0\n",
            "sim.contact.materials.stick.stiffness",
            6,
        ),
        (
            "    pairs: {stick_table: {stiffness: .inf}}\n",
            "sim.contact.pairs.stick_table.stiffness",
            4,
        ),
    ] {
        let e = err(&format!("name: x\nsim:\n  contact:\n{text}"));
        assert!(e.message.starts_with(field), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(line), "{e}");
    }
}
