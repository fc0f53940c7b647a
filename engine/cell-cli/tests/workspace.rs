//! `bt-cell workspace` end to end: the paper's simulated cell, the `d = X.XXX m` line, the
//! figure, and exit 2 for a bad cell file.

use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bt-cell");

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

#[test]
fn workspace_prints_d_on_its_own_line_and_draws_the_figure() {
    let dir = std::env::temp_dir().join(format!("bt-cell-workspace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fig = dir.join("fig3.svg");
    let out = Command::new(BIN)
        .arg("workspace")
        .arg(repo("trees/cells/paper_sim.yaml"))
        .args(["--grid", "12", "--orientations", "down", "--svg"])
        .arg(&fig)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("d = "))
        .unwrap_or_else(|| panic!("no d line: {stdout}"));
    let d: f64 = line
        .strip_prefix("d = ")
        .and_then(|r| r.strip_suffix(" m"))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("bad d line `{line}`"));
    assert!(d > 0.1 && d < 1.8, "{d}");
    assert_eq!(line, format!("d = {d:.3} m"));
    // 12 cells (h = 0.143 m) are coarse against the default smoothing (±0.1 m): said so.
    assert!(
        stdout.contains("smoothed over ±0.100 m") && stdout.contains("note: the grid's spacing"),
        "{stdout}"
    );
    let svg = std::fs::read_to_string(&fig).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("intersection") && svg.matches("<rect").count() > 100);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_cell_file_is_exit_2_with_its_location() {
    let dir = std::env::temp_dir().join(format!("bt-cell-workspace-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "devices:\n  left: {arm: robot}\n").unwrap();
    let out = Command::new(BIN)
        .arg("workspace")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bad.yaml:2:"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
