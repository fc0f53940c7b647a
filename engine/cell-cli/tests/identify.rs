//! `bt-cell identify plan` end to end: the paper's simulated cell, the file it writes, the
//! figure, and the errors (exit 2 for a bad cell file or arm).

use payload_identification::ExcitationFile;
use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bt-cell");

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bt-cell-identify-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn plan_writes_a_trajectory_that_loads_and_a_figure() {
    let dir = temp("plan");
    let (traj, fig) = (dir.join("t.json"), dir.join("fig4.svg"));
    let out = Command::new(BIN)
        .args(["identify", "plan"])
        .arg(repo("trees/cells/paper_sim.yaml"))
        .args(["--arm", "left", "--seed", "2", "-o"])
        .arg(&traj)
        .arg("--plot")
        .arg(&fig)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for want in [
        "log det M = ",
        "condition number",
        "<- weakest",
        "joint 6: q in",
        "rad/s²",
        "collision clearance: at least ",
        "certified in between",
        "the closest pair: left ",
    ] {
        assert!(stdout.contains(want), "no `{want}` in:\n{stdout}");
    }
    let file = ExcitationFile::load(&traj).expect("the written file loads");
    assert_eq!(file.arm.role, "left");
    let design = file.design.expect("the design summary");
    assert_eq!(design.seed, 2);
    assert!(design.condition_number.is_finite() && design.condition_number >= 1.0);
    let svg = std::fs::read_to_string(&fig).unwrap();
    assert_eq!(svg.matches("<path ").count(), 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_arm_or_cell_file_is_exit_2_with_the_reason() {
    let dir = temp("bad");
    let run = |args: &[&str]| {
        let out = Command::new(BIN)
            .current_dir(&dir)
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let cell = repo("trees/cells/paper_sim.yaml");
    let cell = cell.to_str().unwrap();
    let (code, err) = run(&["identify", "plan", cell, "--arm", "middle"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no arm `middle`"), "{err}");
    std::fs::write(
        dir.join("bad.yaml"),
        "name: x\ndevices: {left: {arm: robot}}\n",
    )
    .unwrap();
    let (code, err) = run(&["identify", "plan", "bad.yaml", "--arm", "left"]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("bad.yaml:2:") && err.contains("unknown variant `robot`"),
        "{err}"
    );
    let (code, _) = run(&[
        "identify",
        "plan",
        cell,
        "--arm",
        "left",
        "--max-tool-speed",
        "0",
    ]);
    assert_eq!(code, Some(2));
    let (code, err) = run(&[
        "identify",
        "plan",
        cell,
        "--arm",
        "left",
        "--collision-margin",
        "-1",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(!dir.join("excitation_left.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_cell_files_collision_section_is_part_of_the_model() {
    let dir = temp("collision");
    let traj = dir.join("t.json");
    // The cluttered cell's wall (collision.obstacles) is kept clear like the table.
    let out = Command::new(BIN)
        .args(["identify", "plan"])
        .arg(repo("trees/cells/cluttered.yaml"))
        .args(["--arm", "left", "--seed", "3", "-o"])
        .arg(&traj)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains("collision clearance: at least 0.0"),
        "{stdout}"
    );
    // An arm URDF the file names but that is not there: a located error, exit 2.
    let cell = dir.join("urdf.yaml");
    std::fs::write(
        &cell,
        "name: x\ndevices:\n  left: {arm: sim, gripper: sim, ft: sim}\n  right: {arm: sim, gripper: sim, ft: sim}\n  tracker: sim\ncollision:\n  arms: {left: missing.urdf}\n",
    )
    .unwrap();
    let out = Command::new(BIN)
        .args(["identify", "plan"])
        .arg(&cell)
        .args(["--arm", "left", "-o"])
        .arg(&traj)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("collision.arms.left") && stderr.contains("missing.urdf"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
