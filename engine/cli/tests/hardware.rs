//! `bt-run` on a cell with a real device (the Net F/T driver against its emulator, loopback
//! only): the wall-clock runtime, and a device fault mid-run as the user sees it.

use driver_netft::emulator::NetFtEmulator;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A cell file: mock arms, grippers and tracker; the left wrist sensor is the emulated Net F/T.
fn cell_file(emu: &NetFtEmulator) -> PathBuf {
    assert!(emu.rdt_addr().ip().is_loopback());
    let text = format!(
        "name: netft bench (loopback)
devices:
  left:
    arm: mock
    gripper: mock
    ft:
      netft: {{address: 127.0.0.1, rdt_port: {}, calinfo_port: {}, http_port: {}}}
  right: {{arm: mock, ft: mock, gripper: mock}}
  tracker: mock
# About the sensor, not deadlines: a shared test VM stalls for tens of ms at times.
runtime: {{max_consecutive_misses: 10000}}
",
        emu.rdt_addr().port(),
        emu.calinfo_addr().port(),
        emu.http_addr().port()
    );
    let dir = std::env::temp_dir().join(format!("bt-run-hw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let p = dir.join(format!("cell-{}.yaml", emu.rdt_addr().port()));
    std::fs::write(&p, text).expect("write the cell file");
    p
}

#[test]
fn a_silent_ft_stream_mid_run_is_a_protective_stop_and_exit_1() {
    let emu = NetFtEmulator::start().expect("the emulator binds 127.0.0.1");
    let cell = cell_file(&emu);
    let trace = cell.with_extension("trace.json");
    let started = Instant::now();
    let child = Command::new(env!("CARGO_BIN_EXE_bt-run"))
        .current_dir(root())
        .arg("trees/examples/slow_move.yaml")
        .arg("--cell")
        .arg(&cell)
        .arg("--trace")
        .arg(&trace)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("bt-run starts");
    std::thread::sleep(Duration::from_millis(1500));
    emu.set_silent(true);
    let out = child.wait_with_output().expect("bt-run ends");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(
        started.elapsed() < Duration::from_secs(8),
        "the 10 s move was stopped: {:?}",
        started.elapsed()
    );
    assert!(
        stdout.contains("protective stop on `left`: F/T sensor `left`"),
        "{stdout}"
    );
    assert!(stdout.contains("(hardware, wall clock)"), "{stdout}");
    assert!(
        stdout.contains("force loop "),
        "the loop statistics: {stdout}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    // The force loop's missed deadlines are a trace counter too.
    let trace = std::fs::read_to_string(&trace).expect("the trace was written");
    assert!(
        trace.contains("force loop missed deadlines"),
        "{trace:.300}"
    );
}
