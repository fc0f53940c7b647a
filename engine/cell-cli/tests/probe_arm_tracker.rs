//! `bt-cell probe` on an RC8 (b-CAP) and a Motive (NatNet) emulator, loopback only: it reports
//! both and moves nothing.

use driver_bcap::emulator::{EmulatorConfig, Rc8Emulator};
use driver_natnet::emulator::{EmulatedBody, NatNetEmulator};
use std::process::Command;

#[test]
fn probe_reports_an_rc8_and_a_natnet_server_without_taking_the_arm() {
    let rc8 = Rc8Emulator::start(EmulatorConfig::ephemeral()).expect("RC8 emulator");
    let motive = NatNetEmulator::start().expect("NatNet emulator");
    motive.set_body(EmulatedBody::at("pin", 3, [0.4, 0.02, -0.1]));
    let text = format!(
        "name: probe bench\ndevices:\n  left:\n    arm: {{bcap: {{address: 127.0.0.1, port: {}}}}}\n    ft: mock\n    gripper: mock\n  right: {{arm: mock, ft: mock, gripper: mock}}\n  tracker: {{natnet: {{server: 127.0.0.1, command_port: {}, data_port: {}}}}}\n",
        rc8.port(),
        motive.command_addr().port(),
        motive.data_port()
    );
    let path = std::env::temp_dir().join(format!("bt-cell-probe-{}.yaml", std::process::id()));
    std::fs::write(&path, text).expect("write the cell file");
    let out = Command::new(env!("CARGO_BIN_EXE_bt-cell"))
        .args(["probe", "--seconds", "0.3"])
        .arg(&path)
        .output()
        .expect("bt-cell runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("Denso RC8 at 127.0.0.1"), "{stdout}");
    assert!(stdout.contains("robots: Arm"), "{stdout}");
    assert!(stdout.contains("rigid bodies: pin (id 3)"), "{stdout}");
    assert!(
        stdout.contains("every real device answered (2)"),
        "{stdout}"
    );
    assert!(!rc8.arm_taken() && !rc8.motor_on(), "a probe moves nothing");
    drop(motive);
    drop(rc8);
    // Nothing listening: exit 1, both named.
    let out = Command::new(env!("CARGO_BIN_EXE_bt-cell"))
        .args(["probe", "--seconds", "0.1"])
        .arg(&path)
        .output()
        .expect("bt-cell runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("devices.left.arm") && stderr.contains("devices.tracker"),
        "{stderr}"
    );
}
