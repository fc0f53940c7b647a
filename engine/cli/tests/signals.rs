//! Signals: Ctrl-C, SIGTERM and SIGHUP stop a run the same way (halt the tree, make the cell
//! safe, print the summary, exit 3), for one run and for `--trials`.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_bt-run"))
        .current_dir(root())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("bt-run starts")
}

fn kill(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{signal} failed");
}

/// Waits for the child to exit (at most 60 s; then kills it and fails), returning its output
/// with `stderr_head` (what was read of stderr before) put back in front.
fn wait(mut child: Child, stderr_head: String) -> Output {
    let start = Instant::now();
    while child.try_wait().expect("try_wait").is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("bt-run did not exit within 60 s of the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut out = child.wait_with_output().expect("output");
    let mut stderr = stderr_head.into_bytes();
    stderr.append(&mut out.stderr);
    out.stderr = stderr;
    out
}

/// Runs the paper's task in real time, waits until a primitive runs, sends `signal`.
fn stop_a_wall_clock_run(signal: &str) {
    let mut child = spawn(&["trees/pin_insertion.yaml", "--clock", "wall"]);
    // The live view prints a line when a leaf starts: then the arms are moving.
    let mut stderr = BufReader::new(child.stderr.take().expect("stderr"));
    let mut head = String::new();
    loop {
        let mut line = String::new();
        if stderr.read_line(&mut line).expect("read stderr") == 0 {
            panic!("bt-run ended before a primitive started:\n{head}");
        }
        head.push_str(&line);
        if line.contains("start    ") {
            break;
        }
    }
    kill(&child, signal);
    // Put the reader back so that wait() can collect the rest.
    let mut rest = String::new();
    stderr.read_to_string(&mut rest).expect("read stderr");
    head.push_str(&rest);
    let out = wait(child, head);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(3),
        "SIG{signal}: {:?}\n{stdout}\n{stderr}",
        out.status
    );
    assert!(
        stdout.contains("outcome    stopped by a signal") && stdout.contains("ticks      "),
        "SIG{signal}: no summary:\n{stdout}"
    );
    // The running primitive was halted (its halt stops the arm and releases force control).
    assert!(stderr.contains("halted   "), "SIG{signal}:\n{stderr}");
}

#[test]
fn sigterm_halts_the_tree_and_prints_the_summary() {
    stop_a_wall_clock_run("TERM");
}

#[test]
fn sighup_halts_the_tree_and_prints_the_summary() {
    stop_a_wall_clock_run("HUP");
}

#[test]
fn sigint_halts_the_tree_and_prints_the_summary() {
    stop_a_wall_clock_run("INT");
}

/// Starts `--trials`, lets some finish, sends `signal`: a partial summary, exit 3.
fn stop_trials(args: &[&str], signal: &str, after: Duration) -> String {
    let child = spawn(args);
    std::thread::sleep(after);
    kill(&child, signal);
    let out = wait(child, String::new());
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(3),
        "SIG{signal}: {:?}\n{stdout}\n{stderr}",
        out.status
    );
    assert!(
        stdout.contains("stopped    by a signal") && stdout.contains("success    "),
        "SIG{signal}: no partial summary:\n{stdout}\n{stderr}"
    );
    stdout
}

#[test]
fn a_signal_during_trials_prints_a_partial_summary() {
    for signal in ["INT", "TERM"] {
        let stdout = stop_trials(
            &["trees/pin_insertion.yaml", "--trials", "1000", "-q"],
            signal,
            Duration::from_secs(4),
        );
        // A simulated trial takes about a second (longer on a loaded machine): most did not start.
        let completed: u64 = stdout
            .lines()
            .find_map(|l| l.strip_prefix("trials     "))
            .and_then(|l| l.split(" of 1000 completed").next())
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or_else(|| panic!("no `N of 1000 completed` in:\n{stdout}"));
        assert!(completed < 1000, "{completed}:\n{stdout}");
        if completed > 0 {
            assert!(stdout.contains(&format!("/{completed} = ")), "{stdout}");
        }
    }
}

#[test]
fn a_huge_trial_count_streams_instead_of_allocating() {
    // Allocating per trial up front aborts here; streamed, it runs until the signal.
    let stdout = stop_trials(
        &[
            "trees/pin_insertion.yaml",
            "--trials",
            "1000000000000",
            "--max-ticks",
            "1",
            "-q",
        ],
        "TERM",
        Duration::from_secs(2),
    );
    assert!(stdout.contains(" of 1000000000000 completed"), "{stdout}");
}
