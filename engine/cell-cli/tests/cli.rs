//! `bt-cell` end to end: `emulate` a cell file's devices on 127.0.0.1, `probe` them, and the
//! errors. Every address is loopback; every process is bounded in time and killed on failure.

use std::io::{BufRead, BufReader};
use std::net::{TcpListener, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_bt-cell");

/// A port that was free a moment ago (bound to 0, then closed).
fn free_tcp_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("bind 127.0.0.1:0")
        .port()
}

fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("bind 127.0.0.1:0")
        .port()
}

/// A fresh directory per test, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let d = std::env::temp_dir().join(format!("bt-cell-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("temp dir");
        Self(d)
    }

    fn write(&self, file: &str, text: &str) -> PathBuf {
        let p = self.0.join(file);
        std::fs::write(&p, text).expect("write cell file");
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A child process killed on drop, so a failing test leaves nothing running.
struct Running {
    child: Child,
    lines: mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Running {
    /// Reads stdout until a line containing `what`, for at most `timeout`.
    fn wait_for_line(&mut self, what: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(l) => {
                    self.seen.push(l.clone());
                    if l.contains(what) {
                        return l;
                    }
                }
                Err(_) => panic!(
                    "no line with `{what}` within {timeout:?}; stdout so far:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    fn wait(&mut self, timeout: Duration) -> ExitStatus {
        wait_bounded(&mut self.child, timeout)
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn wait_bounded(child: &mut Child, timeout: Duration) -> ExitStatus {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(s) = child.try_wait().expect("try_wait") {
            return s;
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("bt-cell did not finish within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn spawn(args: &[&str]) -> Running {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn bt-cell");
    let stdout = child.stdout.take().expect("stdout");
    let (tx, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for l in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    Running {
        child,
        lines,
        seen: Vec::new(),
    }
}

struct Output {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    took: Duration,
}

/// Runs bt-cell to its end, killed (and the test failed) after `timeout`.
fn run(args: &[&str], timeout: Duration) -> Output {
    let start = Instant::now();
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn bt-cell");
    // Read both pipes on threads so a full pipe cannot stall the child.
    let mut out = child.stdout.take().expect("stdout");
    let mut err = child.stderr.take().expect("stderr");
    let o = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut out, &mut s);
        s
    });
    let e = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut s);
        s
    });
    let status = wait_bounded(&mut child, timeout);
    Output {
        code: status.code(),
        stdout: o.join().unwrap_or_default(),
        stderr: e.join().unwrap_or_default(),
        took: start.elapsed(),
    }
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 temp path")
}

struct Ports {
    rdt: u16,
    calinfo: u16,
    http: u16,
    gripper: u16,
}

fn free_ports() -> Ports {
    Ports {
        rdt: free_udp_port(),
        calinfo: free_tcp_port(),
        http: free_tcp_port(),
        gripper: free_tcp_port(),
    }
}

fn loopback_cell(ports: &Ports) -> String {
    format!(
        "name: loopback bench\ndevices:\n  left:\n    arm: mock\n    ft:\n      netft: {{address: 127.0.0.1, rdt_port: {}, calinfo_port: {}, http_port: {}}}\n    gripper:\n      robotiq: {{tcp: \"127.0.0.1:{}\", slave_id: 9}}\n  right: {{arm: mock, ft: mock, gripper: mock}}\n  tracker: mock\n",
        ports.rdt, ports.calinfo, ports.http, ports.gripper
    )
}

/// The number before `unit` on the first line containing `marker`.
fn number_before(text: &str, marker: &str, unit: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.contains(marker))
        .unwrap_or_else(|| panic!("no line with `{marker}` in:\n{text}"));
    let before = line
        .split(unit)
        .next()
        .unwrap_or_default()
        .split_whitespace()
        .last()
        .unwrap_or_default();
    before
        .parse()
        .unwrap_or_else(|_| panic!("no number before `{unit}` in `{line}`"))
}

#[test]
fn probe_reads_what_emulate_serves_and_emulate_stops_on_sigterm() {
    let dir = TempDir::new("emulated");
    let ports = free_ports();
    let cell = dir.write("cell.yaml", &loopback_cell(&ports));
    let mut emu = spawn(&["emulate", p(&cell), "--for", "8"]);
    let ft_line = emu.wait_for_line("devices.left.ft:", Duration::from_secs(10));
    assert!(
        ft_line.contains(&format!("udp://127.0.0.1:{}", ports.rdt))
            && ft_line.contains(&format!("tcp 127.0.0.1:{}", ports.calinfo))
            && ft_line.contains(&format!("http 127.0.0.1:{}", ports.http)),
        "{ft_line}"
    );
    let g_line = emu.wait_for_line("devices.left.gripper:", Duration::from_secs(5));
    assert!(
        g_line.contains(&format!("tcp://127.0.0.1:{}", ports.gripper)),
        "{g_line}"
    );
    emu.wait_for_line("emulating 2 devices", Duration::from_secs(5));

    let out = run(
        &["probe", p(&cell), "--seconds", "0.5"],
        Duration::from_secs(20),
    );
    assert_eq!(
        out.code,
        Some(0),
        "stdout:\n{}\nstderr:\n{}",
        out.stdout,
        out.stderr
    );
    let s = &out.stdout;
    assert!(s.contains("serial number EMULATED-LEFT"), "{s}");
    assert!(s.contains("firmware emulator-0.1"), "{s}");
    assert!(s.contains("1000000 counts per N"), "{s}");
    assert!(s.contains("RDT configured: 1000 Hz"), "{s}");
    let records = number_before(s, "records/s measured", "records/s");
    assert!(records > 0.0, "{s}");
    // The weight of the default 0.9 kg tool along +z, within the noise.
    let fz = number_before(s, "reading: force", "] N");
    assert!((fz - 0.9 * 9.806_65).abs() < 0.1, "{s}");
    assert!(s.contains("no firmware version or serial number"), "{s}");
    assert!(s.contains("slave id 9 answered"), "{s}");
    assert!(
        s.contains("not activated"),
        "the probe must not activate: {s}"
    );
    let polls = number_before(s, "status polls:", "/s");
    assert!(polls > 0.0, "{s}");
    assert!(
        s.contains("devices.left.arm: mock (driver-mock), nothing to probe"),
        "{s}"
    );
    assert!(s.contains("every real device answered (2)"), "{s}");

    // SIGTERM stops it well before --for, with exit 0.
    let killed = Command::new("kill")
        .args(["-TERM", &emu.child.id().to_string()])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if killed {
        let status = emu.wait(Duration::from_secs(5));
        assert_eq!(status.code(), Some(0));
        emu.wait_for_line("stopping the emulators (a signal)", Duration::from_secs(2));
    } else {
        // No `kill` on this machine: --for stops it.
        let status = emu.wait(Duration::from_secs(15));
        assert_eq!(status.code(), Some(0));
    }
}

#[test]
fn emulate_stops_by_itself_after_for() {
    let dir = TempDir::new("for");
    let cell = dir.write("cell.yaml", &loopback_cell(&free_ports()));
    let start = Instant::now();
    let mut emu = spawn(&["emulate", p(&cell), "--for", "0.5"]);
    emu.wait_for_line("emulating 2 devices for 0.5 s", Duration::from_secs(10));
    let status = emu.wait(Duration::from_secs(10));
    assert_eq!(status.code(), Some(0));
    emu.wait_for_line("stopping the emulators (--for)", Duration::from_secs(2));
    assert!(start.elapsed() >= Duration::from_millis(500));
}

#[test]
fn probe_with_nothing_listening_names_both_devices() {
    let dir = TempDir::new("silent");
    let cell = dir.write("cell.yaml", &loopback_cell(&free_ports()));
    let out = run(
        &["probe", p(&cell), "--seconds", "0.5"],
        Duration::from_secs(20),
    );
    assert_eq!(out.code, Some(1), "{}\n{}", out.stdout, out.stderr);
    let e = &out.stderr;
    assert!(e.contains("2 of 2 real devices did not answer"), "{e}");
    assert!(e.contains("devices.left.ft: "), "{e}");
    assert!(e.contains("devices.left.gripper: "), "{e}");
    assert!(
        e.contains("Connection refused") || e.contains("refused"),
        "{e}"
    );
    // Refused connections fail at once; the settings' timeouts (1 s) bound the rest.
    assert!(out.took < Duration::from_secs(10), "{:?}", out.took);
}

#[test]
fn a_misspelt_backend_is_exit_2_with_its_location() {
    let dir = TempDir::new("misspelt");
    let cell = dir.write(
        "cell.yaml",
        "name: typo\ndevices:\n  left:\n    arm: mock\n    ft: {netf: {address: 127.0.0.1}}\n    gripper: mock\n  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: mock\n",
    );
    for cmd in ["probe", "emulate"] {
        let out = run(&[cmd, p(&cell)], Duration::from_secs(10));
        assert_eq!(out.code, Some(2), "{cmd}: {}", out.stderr);
        let at = format!("{}:5:", cell.display());
        assert!(
            out.stderr.contains(&at),
            "{cmd}: want {at} in {}",
            out.stderr
        );
        assert!(
            out.stderr.contains("unknown variant `netf`") && out.stderr.contains("netft"),
            "{cmd}: {}",
            out.stderr
        );
    }
}

#[test]
fn emulate_refuses_a_non_loopback_address_before_opening_anything() {
    let dir = TempDir::new("remote");
    // The loopback gripper comes first in the file's order. Its port is held here: had emulate
    // bound anything before checking every address, it would fail on this port (exit 1,
    // "cannot serve") instead of refusing the address (exit 2).
    let held = TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = held.local_addr().expect("addr").port();
    // 192.0.2.0/24 is reserved for documentation: nothing is there, and nothing is sent.
    let cell = dir.write(
        "cell.yaml",
        &format!(
            "name: remote\ndevices:\n  left:\n    arm: mock\n    ft: mock\n    gripper: {{robotiq: {{tcp: \"127.0.0.1:{port}\"}}}}\n  right:\n    arm: mock\n    ft: {{netft: {{address: 192.0.2.10}}}}\n    gripper: mock\n  tracker: mock\n"
        ),
    );
    let out = run(
        &["emulate", p(&cell), "--for", "1"],
        Duration::from_secs(10),
    );
    assert_eq!(out.code, Some(2), "{}\n{}", out.stdout, out.stderr);
    let e = &out.stderr;
    assert!(
        e.contains("devices.right.ft: address 192.0.2.10 is not loopback"),
        "{e}"
    );
    assert!(!e.contains("cannot serve"), "{e}");
    assert!(!out.stdout.contains("emulator on"), "{}", out.stdout);
    drop(held);
}

#[test]
fn emulate_refuses_a_host_name_and_a_fixed_serial_path() {
    let dir = TempDir::new("names");
    let cell = dir.write(
        "cell.yaml",
        "name: names\ndevices:\n  left:\n    arm: mock\n    ft: mock\n    gripper: {robotiq: {tcp: \"gripper.lab:54321\"}}\n  right:\n    arm: mock\n    ft: mock\n    gripper: {robotiq: {serial: /dev/ttyUSB0}}\n  tracker: mock\n",
    );
    let out = run(
        &["emulate", p(&cell), "--for", "1"],
        Duration::from_secs(10),
    );
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    assert!(
        out.stderr
            .contains("devices.left.gripper: `gripper.lab:54321` is not a loopback"),
        "{}",
        out.stderr
    );
    assert!(
        out.stderr.contains("devices.right.gripper:") && out.stderr.contains("--pty"),
        "{}",
        out.stderr
    );
}

#[test]
fn a_serial_gripper_is_emulated_on_a_pty_and_probed_there() {
    let dir = TempDir::new("pty");
    let cell = dir.write(
        "cell.yaml",
        "name: serial\ndevices:\n  left:\n    arm: mock\n    ft: mock\n    gripper: {robotiq: {serial: /dev/ttyUSB0, slave_id: 5}}\n  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: mock\n",
    );
    let mut emu = spawn(&["emulate", p(&cell), "--pty", "--for", "8"]);
    let line = emu.wait_for_line("devices.left.gripper:", Duration::from_secs(10));
    let pts = line
        .split_whitespace()
        .find(|w| w.starts_with("/dev/pts/"))
        .unwrap_or_else(|| panic!("no pty path in `{line}`"))
        .to_string();
    assert!(line.contains("slave id 5"), "{line}");
    emu.wait_for_line("emulating 1 device ", Duration::from_secs(5));
    let probed = dir.write(
        "probed.yaml",
        &format!(
            "name: serial\ndevices:\n  left:\n    arm: mock\n    ft: mock\n    gripper: {{robotiq: {{serial: {pts}, slave_id: 5}}}}\n  right: {{arm: mock, ft: mock, gripper: mock}}\n  tracker: mock\n"
        ),
    );
    let out = run(
        &["probe", p(&probed), "--seconds", "0.3"],
        Duration::from_secs(20),
    );
    assert_eq!(out.code, Some(0), "{}\n{}", out.stdout, out.stderr);
    assert!(out.stdout.contains("slave id 5 answered"), "{}", out.stdout);
    assert!(number_before(&out.stdout, "status polls:", "/s") > 0.0);
}

#[test]
fn bad_options_are_exit_2_and_say_what_is_valid() {
    let dir = TempDir::new("options");
    let cell = dir.write("cell.yaml", &loopback_cell(&free_ports()));
    for bad in ["0", "-1", "61", "NaN", "inf", "soon"] {
        let out = run(
            &["probe", p(&cell), &format!("--seconds={bad}")],
            Duration::from_secs(10),
        );
        assert_eq!(out.code, Some(2), "--seconds {bad}: {}", out.stderr);
        assert!(out.stderr.contains("seconds"), "{}", out.stderr);
    }
    let out = run(&["emulate", p(&cell), "--for=0"], Duration::from_secs(10));
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    let out = run(
        &["probe", p(&dir.0.join("missing.yaml"))],
        Duration::from_secs(10),
    );
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    assert!(
        out.stderr.contains("cannot read the cell file"),
        "{}",
        out.stderr
    );
}

#[test]
fn a_cell_without_real_devices_has_nothing_to_probe_or_emulate() {
    let out = run(
        &[
            "probe",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../trees/cells/paper_sim.yaml"
            ),
        ],
        Duration::from_secs(10),
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    assert!(
        out.stdout
            .contains("devices.left.ft: simulated (driver-sim), nothing to probe"),
        "{}",
        out.stdout
    );
    let out = run(
        &[
            "emulate",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../trees/cells/dry_run_mock.yaml"
            ),
        ],
        Duration::from_secs(10),
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    assert!(
        out.stdout.contains("no real device to emulate"),
        "{}",
        out.stdout
    );
}

#[test]
fn emulate_sim_serves_the_simulated_cell_to_probe_and_stops_on_sigterm() {
    let dir = TempDir::new("emulated-sim");
    let ports = free_ports();
    let cell = dir.write("cell.yaml", &loopback_cell(&ports));
    let mut emu = spawn(&["emulate", p(&cell), "--sim", "--seed", "2", "--for", "20"]);
    emu.wait_for_line(
        "the simulated cell (seed 2) in real time",
        Duration::from_secs(10),
    );
    let ft_line = emu.wait_for_line("devices.left.ft:", Duration::from_secs(5));
    assert!(
        ft_line.contains(&format!("udp://127.0.0.1:{}", ports.rdt))
            && ft_line.contains("streaming the simulated sensor"),
        "{ft_line}"
    );
    let g_line = emu.wait_for_line("devices.left.gripper:", Duration::from_secs(5));
    assert!(
        g_line.contains(&format!("tcp://127.0.0.1:{}", ports.gripper))
            && g_line.contains("driving the simulated gripper"),
        "{g_line}"
    );
    emu.wait_for_line("emulating 2 devices", Duration::from_secs(5));
    let out = run(
        &["probe", p(&cell), "--seconds", "0.5"],
        Duration::from_secs(20),
    );
    assert_eq!(out.code, Some(0), "{}\n{}", out.stdout, out.stderr);
    let s = &out.stdout;
    assert!(s.contains("serial number EMULATED-LEFT"), "{s}");
    // The simulated 0.9 kg tool, with the simulated sensor's offset (up to 0.5 N) and noise.
    let fz = number_before(s, "reading: force", "] N");
    assert!((fz - 0.9 * 9.806_65).abs() < 0.8, "{s}");
    assert!(s.contains("slave id 9 answered"), "{s}");
    assert!(s.contains("every real device answered (2)"), "{s}");
    let killed = Command::new("kill")
        .args(["-TERM", &emu.child.id().to_string()])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    let status = emu.wait(Duration::from_secs(if killed { 5 } else { 30 }));
    assert_eq!(status.code(), Some(0));
    let why = if killed { "a signal" } else { "--for" };
    let end = emu.wait_for_line("stopping the emulated cell", Duration::from_secs(2));
    assert!(end.contains(why) && end.contains("0 stalls"), "{end}");
}

#[test]
fn emulate_sim_serves_bcap_and_natnet_at_the_files_ports_and_refuses_other_addresses() {
    let dir = TempDir::new("emulated-bcap");
    let (arm, nn) = (free_tcp_port(), free_udp_port());
    let cell = dir.write(
        "cell.yaml",
        &format!(
            "name: t\ndevices:\n  left: {{arm: {{bcap: {{address: 127.0.0.1, port: {arm}}}}}, ft: mock, gripper: mock}}\n  right: {{arm: mock, ft: mock, gripper: mock}}\n  tracker: {{natnet: {{server: 127.0.0.1, command_port: {nn}, data_port: {}}}}}\n",
            nn + 1
        ),
    );
    let mut emu = spawn(&["emulate", p(&cell), "--sim", "--for", "0.5"]);
    let a = emu.wait_for_line("devices.left.arm:", Duration::from_secs(10));
    assert!(a.contains(&format!("tcp://127.0.0.1:{arm}")), "{a}");
    let t = emu.wait_for_line("devices.tracker:", Duration::from_secs(5));
    assert!(t.contains(&format!("udp://127.0.0.1:{nn}")), "{t}");
    emu.wait_for_line("emulating 2 devices for 0.5 s", Duration::from_secs(5));
    assert!(std::net::TcpStream::connect(("127.0.0.1", arm)).is_ok());
    assert_eq!(emu.wait(Duration::from_secs(10)).code(), Some(0));

    // Without --sim the arm and the tracker have no scripted emulator: a hint.
    let out = run(&["emulate", p(&cell)], Duration::from_secs(10));
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    assert!(out.stderr.contains("add --sim"), "{}", out.stderr);

    let bad = dir.write(
        "bad.yaml",
        "name: t\ndevices:\n  left: {arm: {bcap: {address: 192.168.0.1}}, ft: mock, gripper: mock}\n  right: {arm: mock, ft: mock, gripper: mock}\n  tracker: {natnet: {server: 10.0.0.1}}\n",
    );
    let out = run(&["emulate", p(&bad), "--sim"], Duration::from_secs(10));
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    assert!(
        out.stderr
            .contains("devices.left.arm: address: 192.168.0.1 is not loopback")
            && out
                .stderr
                .contains("devices.tracker: server: 10.0.0.1 is not loopback"),
        "{}",
        out.stderr
    );
}

#[test]
fn a_simulated_cell_file_is_served_on_the_paper_emulated_ports() {
    let out = run(
        &[
            "emulate",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../trees/cells/paper_sim.yaml"
            ),
            "--for",
            "0.3",
        ],
        Duration::from_secs(20),
    );
    // Exit 1 only if another emulated cell already holds the fixed ports.
    if out.code == Some(1) && out.stderr.contains("in use") {
        eprintln!(
            "skipped: the paper_emulated.yaml ports are in use: {}",
            out.stderr
        );
        return;
    }
    assert_eq!(out.code, Some(0), "{}\n{}", out.stdout, out.stderr);
    for needle in [
        "devices.left.arm: RC8 (b-CAP) on tcp://127.0.0.1:28007",
        "devices.right.arm: RC8 (b-CAP) on tcp://127.0.0.1:28017",
        "devices.left.ft: Net F/T on udp://127.0.0.1:28152",
        "devices.right.ft: Net F/T on udp://127.0.0.1:28252",
        "devices.left.gripper: Robotiq 2F-85 on tcp://127.0.0.1:28502",
        "devices.right.gripper: Robotiq 2F-85 on tcp://127.0.0.1:28503",
        "devices.tracker: Motive (NatNet 4.1, unicast) on udp://127.0.0.1:28510",
        "emulating 7 devices for 0.3 s",
        "stopping the emulated cell (--for)",
    ] {
        assert!(out.stdout.contains(needle), "{needle}:\n{}", out.stdout);
    }
}
