//! `bt-cell identify run` over the real protocols, on the wall clock: the emulated cell (the
//! simulated paper cell served behind b-CAP, RDT, Modbus and NatNet on ephemeral loopback
//! ports, in this process) and the real drivers in the `bt-cell` process. A short trajectory
//! (one period of 4 s, the tool point under the arm's declared 0.25 m/s) so the test takes
//! about half a minute; the paper's gripper stack is identified from it.
//!
//! The tolerances are the wall clock's, not the simulated cell's (docs/force-control.md,
//! "Identification on the wall clock"): the emulated arm follows the 8 ms slvMove targets with
//! a ripple, the stamps jitter, and on a loaded machine the emulator stalls now and then (its
//! readings freeze; masked). The estimator works on the drivers' stamps, so a late wake of the
//! recording loop costs samples, not accuracy. Measured on this 2-core VM (10 runs of this
//! test, 9.4–9.7 s each, 1–70 % of the samples masked): the mass within 0.31 %, the centre of
//! mass within 0.6 mm; the bounds below are 2 % and 2 mm.

use driver_api::Arm;
use driver_sim::{Side, SimCell, SimConfig, WorkspaceConfig};
use emulated_cell::{EmulatedCell, ServePlan};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

const BIN: &str = env!("CARGO_BIN_EXE_bt-cell");

/// The wall-clock tests take turns: two emulated cells at once would starve each other.
fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static ONE: Mutex<()> = Mutex::new(());
    ONE.lock().unwrap_or_else(|p| p.into_inner())
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bt-cell-emulated-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn bt_cell(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The paper's simulated cell with its workspace box opened to the arm's reach (as
/// `trees/cells/identification/gripper.yaml`), served on ephemeral ports, and the cell file of
/// real drivers for it. The bounds a stalled 2-core test machine trips in a healthy run are
/// raised (as `tests/emulated_cell.rs` does): they are not what this tests.
fn serve(dir: &Path) -> (EmulatedCell, PathBuf) {
    let mut config = SimConfig::paper();
    config.workspace = WorkspaceConfig {
        min: [-1.5, -1.5, -0.02],
        max: [1.5, 1.5, 1.5],
    };
    let sim = SimCell::new(config, 1).expect("the configuration is valid");
    let emulated = EmulatedCell::start(sim, &ServePlan::ephemeral()).expect("the emulators bind");
    let text = emulated
        .cell_file()
        .replace(
            "arm: {bcap: {",
            "arm: {bcap: {slave_call_timeout_ms: 250, stale_after_ms: 500, ",
        )
        .replace("ft: {netft: {", "ft: {netft: {stale_after_ms: 300, ");
    let cell = dir.join("emulated.yaml");
    std::fs::write(&cell, text).unwrap();
    (emulated, cell)
}

fn field(text: &str, key: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{key}:")))
        .unwrap_or_else(|| panic!("no {key} in\n{text}"));
    line.split_once(':')
        .unwrap()
        .1
        .trim()
        .trim_matches(['[', ']'])
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect()
}

#[test]
fn the_gripper_is_identified_over_the_real_protocols_on_the_wall_clock() {
    let _one = one_at_a_time();
    let dir = temp("identify");
    let (emulated, cell) = serve(&dir);
    let right_before = emulated
        .sim()
        .arm(Side::Right)
        .joint_state()
        .unwrap()
        .positions;
    let traj = dir.join("short.json");
    let (code, stdout, stderr) = bt_cell(&[
        "identify",
        "plan",
        s(&cell),
        "--arm",
        "left",
        "--seed",
        "1",
        "--max-tool-speed",
        "0.25",
        "--base-frequency",
        "0.25",
        "-o",
        s(&traj),
    ]);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    let payload = dir.join("payload.yaml");
    let (code, stdout, stderr) = bt_cell(&[
        "identify",
        "run",
        s(&cell),
        "--arm",
        "left",
        s(&traj),
        "-o",
        s(&payload),
    ]);
    println!("{stdout}\n{stderr}");
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    for want in [
        "loopback, an emulator",
        "within every limit and the workspace box",
        "resampled on the drivers' stamps",
        "Newey–West",
    ] {
        assert!(stdout.contains(want), "no `{want}` in:\n{stdout}");
    }
    let p = cell_assembly::load_payload_file(&payload).expect("the payload file loads");
    // The simulator's gripper: 0.9 kg, the centre of mass (0, 0, 70) mm.
    assert!((p.mass - 0.9).abs() < 0.02 * 0.9, "mass {}", p.mass);
    let com_err = (p.com[0].powi(2) + p.com[1].powi(2) + (p.com[2] - 0.07).powi(2)).sqrt();
    assert!(com_err < 2e-3, "com {:?}", p.com);
    let text = std::fs::read_to_string(&payload).unwrap();
    assert!(text.contains("Newey–West"), "{text}");
    assert!(field(&text, "inertia").len() == 6, "{text}");
    // Only the left arm was connected and moved; it ended where the trajectory ends, q(0).
    let right_after = emulated
        .sim()
        .arm(Side::Right)
        .joint_state()
        .unwrap()
        .positions;
    assert!((right_after - right_before).amax() < 1e-9);
    let file = payload_identification::ExcitationFile::load(&traj).unwrap();
    let left = emulated
        .sim()
        .arm(Side::Left)
        .joint_state()
        .unwrap()
        .positions;
    assert!(
        (left - file.trajectory.sample(0.0).q).amax() < 0.01,
        "{left:?}"
    );
    let stats = emulated.stop();
    assert_eq!(stats.arm_refused, [0, 0], "{stats:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Checked before anything connects: a trajectory faster than the arm declares is refused on
/// a loopback cell that serves nothing (exit 1, nothing moved), and a real cell needs
/// `--execute` (exit 2, after the check); a mock cell cannot be identified on.
#[test]
fn the_trajectory_is_checked_and_a_real_cell_needs_execute() {
    let dir = temp("refusals");
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    // The identification cells' open workspace boxes: the plans leave the paper's.
    let open = "    workspace: {min: [-1.5, -1.5, -0.02], max: [1.5, 1.5, 1.5]}\n";
    let opened = |file: &str, name: &str| {
        let text = std::fs::read_to_string(repo.join(file)).unwrap();
        let text = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("workspace:"))
            .map(|l| {
                if l == "  left:" || l == "  right:" {
                    format!("{l}\n{open}")
                } else {
                    format!("{l}\n")
                }
            })
            .collect::<String>();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let emulated = opened("trees/cells/paper_emulated.yaml", "emulated.yaml");
    let real = opened("trees/cells/paper_real.yaml", "real.yaml");
    let fast = dir.join("fast.json");
    let (code, stdout, stderr) = bt_cell(&[
        "identify",
        "plan",
        s(&emulated),
        "--arm",
        "left",
        "-o",
        s(&fast),
    ]);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    // Nothing serves paper_emulated.yaml's ports here: the check comes first.
    let (code, stdout, stderr) =
        bt_cell(&["identify", "run", s(&emulated), "--arm", "left", s(&fast)]);
    assert_eq!(code, Some(1), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("not executed") && stderr.contains("declared linear speed 0.2500 m/s"),
        "{stderr}"
    );
    assert!(stdout.contains("REFUSED"), "{stdout}");
    let slow = dir.join("slow.json");
    let (code, _, stderr) = bt_cell(&[
        "identify",
        "plan",
        s(&real),
        "--arm",
        "left",
        "--max-tool-speed",
        "0.25",
        "-o",
        s(&slow),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let (code, stdout, stderr) = bt_cell(&["identify", "run", s(&real), "--arm", "left", s(&slow)]);
    assert_eq!(code, Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("not on loopback") && stderr.contains("--execute"),
        "{stderr}"
    );
    assert!(
        stdout.contains("within every limit and the workspace box"),
        "{stdout}"
    );
    let (code, _, stderr) = bt_cell(&[
        "identify",
        "check",
        s(&repo.join("trees/cells/dry_run_mock.yaml")),
        "--arm",
        "left",
        s(&slow),
        "--payload",
        s(&dir.join("none.yaml")),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("mock devices do not measure"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
