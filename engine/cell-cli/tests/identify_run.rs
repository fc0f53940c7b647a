//! `bt-cell identify run|check` end to end on the simulated cell (issue 14 §3): the paper's
//! gripper stack identified within the bounds, a trajectory that does not excite a
//! parameter refused naming it, a payload with its mass 10 % off caught on a second trajectory,
//! and a real cell's trajectory checked before anything connects.

use payload_identification::{ExcitationFile, FourierTrajectory, JointSeries};
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bt-cell");

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bt-cell-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CELL: &str = "trees/cells/identification/gripper.yaml";

/// `bt-cell ARGS`: exit code, stdout, stderr.
fn bt_cell(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn plan(dir: &Path, seed: &str) -> PathBuf {
    let out = dir.join(format!("plan{seed}.json"));
    let cell = repo(CELL);
    let (code, stdout, stderr) = bt_cell(&[
        "identify",
        "plan",
        s(&cell),
        "--arm",
        "left",
        "--seed",
        seed,
        "--max-tool-speed",
        "1.0",
        "-o",
        s(&out),
    ]);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    out
}

/// The planned trajectory with every joint but those in `keep` held at its offset.
fn only_joints(planned: &Path, keep: &[usize], out: &Path) {
    let mut file = ExcitationFile::load(planned).unwrap();
    let t = &file.trajectory;
    let joints: [JointSeries; 6] = std::array::from_fn(|j| {
        let mut js = t.joints()[j].clone();
        if !keep.contains(&j) {
            js.a.iter_mut().for_each(|v| *v = 0.0);
            js.b.iter_mut().for_each(|v| *v = 0.0);
        }
        js
    });
    file.trajectory = FourierTrajectory::new(t.base_frequency_hz(), t.harmonics(), joints).unwrap();
    file.design = None;
    std::fs::write(out, file.to_json()).unwrap();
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
fn the_gripper_is_identified_and_a_wrong_mass_is_caught_on_another_trajectory() {
    let dir = temp("gripper");
    let (a, b) = (plan(&dir, "1"), plan(&dir, "2"));
    let payload = dir.join("payload.yaml");
    let cell = repo(CELL);
    let (code, stdout, stderr) = bt_cell(&[
        "identify",
        "run",
        s(&cell),
        "--arm",
        "left",
        s(&a),
        "-o",
        s(&payload),
    ]);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    // The payload file is what a cell file reads, and it is right to the bounds (the
    // simulator's gripper: 0.9 kg, com (0, 0, 0.07) m, inertia diag 2.08e-3, 1.89e-3, 1.03e-3).
    let p = cell_assembly::load_payload_file(&payload).expect("the payload file loads");
    assert!((p.mass - 0.9).abs() < 0.009, "mass {}", p.mass);
    let com_err = ((p.com[0]).powi(2) + p.com[1].powi(2) + (p.com[2] - 0.07).powi(2)).sqrt();
    assert!(com_err < 1e-3, "com {:?}", p.com);
    for (got, want) in p.inertia[..3].iter().zip([2.08e-3, 1.89e-3, 1.03e-3]) {
        assert!(
            (got - want).abs() < 0.1 * 2.08e-3,
            "inertia {:?}",
            p.inertia
        );
    }
    let text = std::fs::read_to_string(&payload).unwrap();
    assert!(
        text.contains("# sensor bias:") && text.contains("±"),
        "{text}"
    );
    // On a second trajectory: the identified payload explains the recording, the same with
    // its mass 10 % higher does not.
    let check = |file: &Path| {
        bt_cell(&[
            "identify",
            "check",
            s(&cell),
            "--arm",
            "left",
            s(&b),
            "--payload",
            s(file),
            "--seed",
            "3",
        ])
    };
    let (code, stdout, stderr) = check(&payload);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("explains the recording"), "{stdout}");
    let mass = field(&text, "mass")[0];
    let wrong = dir.join("wrong.yaml");
    std::fs::write(
        &wrong,
        text.replacen(
            &format!("mass: {mass:.6}"),
            &format!("mass: {:.6}", mass * 1.1),
            1,
        ),
    )
    .unwrap();
    let (code, stdout, stderr) = check(&wrong);
    assert_eq!(code, Some(1), "{stdout}\n{stderr}");
    assert!(stderr.contains("does not explain"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_trajectory_that_does_not_excite_a_parameter_is_refused_naming_it() {
    let dir = temp("unexcited");
    let planned = plan(&dir, "1");
    let cell = repo(CELL);
    for (name, keep) in [("joint1", &[0usize][..]), ("still", &[][..])] {
        let t = dir.join(format!("{name}.json"));
        only_joints(&planned, keep, &t);
        let out = dir.join(format!("{name}.yaml"));
        let (code, stdout, stderr) = bt_cell(&[
            "identify",
            "run",
            s(&cell),
            "--arm",
            "left",
            s(&t),
            "-o",
            s(&out),
        ]);
        assert_eq!(code, Some(1), "{name}: {stdout}\n{stderr}");
        assert!(
            stderr.contains("refused: the trajectory did not excite"),
            "{name}: {stderr}"
        );
        // Turning about the vertical alone leaves gravity fixed in the sensor and spins the
        // tool about one axis: the inertia is not seen whole. Holding still shows no inertia
        // at all, and the mass at most through the servo's last settling (0.2 s at rest):
        // named as too weakly excited, or with the unexcited ones, depending on the plan's
        // q(0) (the move there ends differently).
        let want: &[&str] = if keep.is_empty() {
            &["Ixx", "Iyz"]
        } else {
            &["Ixx"]
        };
        for w in want {
            assert!(stderr.contains(w), "{name}: no `{w}` in {stderr}");
        }
        if keep.is_empty() {
            assert!(
                stderr.contains("excited m too weakly") || stderr.contains("did not excite m, "),
                "{name}: the mass is not named in {stderr}"
            );
        }
        assert!(!out.exists(), "{name}: a refused result was written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_real_cell_checks_the_trajectory_before_anything_else() {
    // The 1 m/s plan is faster than the RC8 declares (0.25 m/s at the tool point): refused
    // before connecting (tests/identify_emulated.rs runs a cell with real devices).
    let dir = temp("real");
    let planned = plan(&dir, "1");
    let cell = repo("trees/cells/paper_real.yaml");
    let (code, _, stderr) = bt_cell(&["identify", "run", s(&cell), "--arm", "left", s(&planned)]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("not executed") && stderr.contains("declared linear speed"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
