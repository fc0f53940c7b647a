//! Hostile cell files for the no-panic tests: valid files with values replaced by hostile
//! scalars, lines dropped or repeated, and bytes flipped, cut or inserted. Seeded, so a failing
//! case is reproducible from its number.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const HOSTILE: &[&str] = &[
    ".nan",
    "-.inf",
    ".inf",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "65536",
    "99999999999999999999",
    "\"\"",
    "x",
    "~",
    "[]",
    "{}",
    "[1, 2]",
    "[.nan, 0, 0]",
    "{a: 1}",
    "!tag 3",
    "true",
    "127.0.0.1",
    "192.168.1.300",
    "\"127.0.0.1:0\"",
    "\"host:99999\"",
    "sim",
    "mock",
    "netft",
    "robotiq",
    "{netft: {address: 127.0.0.1}}",
    "{robotiq: {}}",
    "{netf: {}}",
    "&a 1",
    "*a",
    "given",
    "\"\\u0000\"",
];

/// The files mutations start from.
pub fn seeds() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../trees/cells");
    let mut v: Vec<String> = std::fs::read_dir(&dir)
        .expect("trees/cells")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| std::fs::read_to_string(p).expect("a cell file"))
        .collect();
    v.sort();
    // The whole simulated scene, so every `sim` field is reachable.
    let scene = serde_yaml_ng::to_string(&driver_sim::SimConfig::paper()).expect("serialises");
    let indented: String = scene.lines().map(|l| format!("  {l}\n")).collect();
    v.push(format!("name: scene\nsim:\n{indented}"));
    v
}

/// Case `n` of the stream seeded with `seed`: bytes, maybe not UTF-8.
pub fn case(seeds: &[String], seed: u64, n: u64) -> Vec<u8> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ n.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let base = &seeds[rng.random_range(0..seeds.len())];
    let mut lines: Vec<String> = base.lines().map(str::to_string).collect();
    for _ in 0..rng.random_range(1..4) {
        if lines.is_empty() {
            break;
        }
        let i = rng.random_range(0..lines.len());
        match rng.random_range(0..6) {
            // Replace the value after a key.
            0..=2 => {
                if let Some(colon) = lines[i].find(": ") {
                    let h = HOSTILE[rng.random_range(0..HOSTILE.len())];
                    lines[i] = format!("{}: {h}", &lines[i][..colon]);
                }
            }
            3 => {
                lines.remove(i);
            }
            4 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            _ => {
                let l = &mut lines[i];
                let indent = rng.random_range(0..6);
                *l = format!("{}{}", " ".repeat(indent), l.trim_start());
            }
        }
    }
    let mut bytes = lines.join("\n").into_bytes();
    if rng.random_bool(0.3) && !bytes.is_empty() {
        for _ in 0..rng.random_range(1..4) {
            let i = rng.random_range(0..bytes.len());
            match rng.random_range(0..4) {
                0 => bytes[i] = rng.random(),
                1 => bytes.truncate(i),
                2 => bytes.insert(i, 0),
                _ => bytes.insert(i, 0xE9), // Latin-1 é
            }
            if bytes.is_empty() {
                break;
            }
        }
    }
    bytes
}

/// Parses one case as `CellFile::load` would (UTF-8 first), and builds it when that is safe
/// here (simulated or mock devices only: a real device would connect). Returns whether it
/// parsed. Panics propagate to the caller's `catch_unwind`.
pub fn exercise(bytes: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return false;
    };
    match cell_assembly::CellFile::parse(text, "fuzz.yaml") {
        Ok(cell) => {
            if !cell.has_hardware() {
                let _ = cell.build(1);
            }
            true
        }
        Err(e) => {
            assert!(!e.message.is_empty(), "an error without a message");
            false
        }
    }
}
