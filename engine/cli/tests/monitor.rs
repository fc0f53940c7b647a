//! `--monitor` and `replay --monitor`, seen as a person sees them: headless Chromium, driven by
//! chromedriver over WebDriver, loads the page of a simulated pin insertion and reads what it
//! shows (node statuses, Table II rows, the force plots) while the run goes on.
//!
//! Needs Debian's `chromium` and `chromium-driver` (`.ci/run` installs them). Without them the
//! browser tests say so and pass, except under CI (`CI` set), where they fail. The HTTP side of
//! the monitor is tested without a browser too.

use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bt-monitor-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir
}

/// A child process killed when dropped, so a failed assertion leaves nothing running.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `bt-run ARGS` and returns it with the monitor's address, read from its stderr.
fn start_bt_run(args: &[&str]) -> (Running, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_bt-run"))
        .current_dir(root())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("bt-run starts");
    let stderr = child.stderr.take().expect("stderr");
    let mut lines = BufReader::new(stderr).lines();
    let mut seen = Vec::new();
    let url = loop {
        let Some(Ok(line)) = lines.next() else {
            panic!("bt-run ended without a monitor address: {seen:?}");
        };
        if let Some(u) = line.strip_prefix("monitor: http://") {
            break format!("http://{}", u.trim());
        }
        seen.push(line);
    };
    // Keep draining stderr so the child never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    (Running(child), url)
}

/// One HTTP/1.1 request with `Connection: close`; returns (status, body). Enough for
/// chromedriver's JSON and the monitor's pages (a client crate would bring ~40 crates to build).
fn http(addr: &str, method: &str, path: &str, body: Option<&Value>) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap_or_else(|e| panic!("connect {addr}: {e}"));
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let body = body.map(|b| b.to_string()).unwrap_or_default();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    // chromedriver keeps the connection open whatever the request says: read to the body's end.
    let mut raw = Vec::new();
    let mut chunk = [0u8; 64 * 1024];
    let (split, head) = loop {
        let n = s.read(&mut chunk).unwrap();
        raw.extend_from_slice(&chunk[..n]);
        if let Some(split) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            break (split, String::from_utf8_lossy(&raw[..split]).to_lowercase());
        }
        assert!(n > 0, "the connection closed before the head");
    };
    let length = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse::<usize>().ok());
    loop {
        let body = raw.len() - split - 4;
        let done = match length {
            Some(l) => body >= l,
            None if head.contains("transfer-encoding: chunked") => raw.ends_with(b"0\r\n\r\n"),
            None => false,
        };
        if done {
            break;
        }
        let n = s.read(&mut chunk).unwrap();
        if n == 0 {
            break;
        }
        raw.extend_from_slice(&chunk[..n]);
    }
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .expect("a status code");
    let mut rest = raw[split + 4..].to_vec();
    if head.contains("transfer-encoding: chunked") {
        let mut out = Vec::new();
        let mut at = 0;
        while let Some(eol) = rest[at..].windows(2).position(|w| w == b"\r\n") {
            let size =
                usize::from_str_radix(String::from_utf8_lossy(&rest[at..at + eol]).trim(), 16)
                    .unwrap_or(0);
            if size == 0 {
                break;
            }
            let start = at + eol + 2;
            out.extend_from_slice(&rest[start..start + size]);
            at = start + size + 2;
        }
        rest = out;
    }
    (status, rest)
}

fn host_of(url: &str) -> String {
    url.trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string()
}

#[test]
fn the_monitor_serves_its_page_read_only_and_streams_the_run() {
    let (_run, url) = start_bt_run(&[
        "trees/examples/try_catch.yaml",
        "-q",
        "--monitor",
        "127.0.0.1:0",
        "--speed",
        "0",
        "--linger",
        "30",
    ]);
    let addr = host_of(&url);
    let (code, page) = http(&addr, "GET", "/", None);
    assert_eq!(code, 200);
    let page = String::from_utf8_lossy(&page);
    assert!(page.contains("<script src=\"/monitor.js\">"), "{page}");
    assert_eq!(http(&addr, "GET", "/monitor.js", None).0, 200);
    assert_eq!(http(&addr, "GET", "/nothing-here", None).0, 404);
    // Read-only: nothing but GET and HEAD.
    for method in ["POST", "PUT", "DELETE"] {
        assert_eq!(http(&addr, method, "/events", None).0, 405, "{method}");
    }
    let (code, info) = http(&addr, "GET", "/info", None);
    assert_eq!(code, 200);
    let info: Value = serde_json::from_slice(&info).unwrap();
    assert_eq!(info["mode"], "live");
    // The run is unpaced, so by now it is over and the stream is whole: the tree first, then
    // the run's status changes, its samples and its end.
    let (code, stream) = http(&addr, "GET", "/events", None);
    assert_eq!(code, 200);
    let stream = String::from_utf8_lossy(&stream);
    let records: Vec<Value> = stream
        .lines()
        .filter_map(|l| l.strip_prefix("data: "))
        .filter_map(|d| serde_json::from_str(d).ok())
        .collect();
    assert_eq!(records[0]["event"], "tree", "{stream}");
    let kinds: Vec<&str> = records.iter().filter_map(|r| r["event"].as_str()).collect();
    assert!(kinds.contains(&"status"), "{kinds:?}");
    assert!(kinds.contains(&"sample"), "{kinds:?}");
    assert!(
        !kinds.contains(&"enter") && !kinds.contains(&"tick"),
        "{kinds:?}"
    );
    assert!(stream.contains("event: end"), "{stream}");
    // A reconnect resumes after the last id it saw.
    let (_, rest) = {
        let mut s = TcpStream::connect(&addr).unwrap();
        write!(
            s,
            "GET /events HTTP/1.1\r\nHost: {addr}\r\nLast-Event-ID: {}\r\nConnection: close\r\n\r\n",
            stream.matches("\nid: ").count() - 1
        )
        .unwrap();
        let mut raw = String::new();
        s.read_to_string(&mut raw).unwrap();
        (0, raw)
    };
    assert_eq!(rest.matches("data: {\"tick\"").count(), 1, "{rest}");
}

// --- the browser ------------------------------------------------------------------------------

fn chromedriver() -> Option<(PathBuf, Option<PathBuf>)> {
    let driver = std::env::var_os("CHROMEDRIVER")
        .map(PathBuf::from)
        .or_else(|| {
            ["/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver"]
                .into_iter()
                .map(PathBuf::from)
                .find(|p| p.exists())
        })?;
    let browser = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .map(PathBuf::from)
        .find(|p| p.exists());
    Some((driver, browser))
}

/// A WebDriver session on a headless Chromium.
struct Browser {
    addr: String,
    session: String,
    _driver: Running,
}

impl Browser {
    fn start() -> Option<Browser> {
        let Some((driver, binary)) = chromedriver() else {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI needs chromium and chromium-driver for the monitor's browser test (.ci/run installs them)"
            );
            eprintln!("skipped: no chromedriver (apt install chromium chromium-driver)");
            return None;
        };
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let child = Command::new(driver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let addr = format!("127.0.0.1:{port}");
        let deadline = Instant::now() + Duration::from_secs(30);
        while TcpStream::connect(&addr).is_err() {
            assert!(Instant::now() < deadline, "chromedriver did not listen");
            std::thread::sleep(Duration::from_millis(100));
        }
        let profile = tmp_dir("chromium-profile");
        // The flags keep Chromium off the network (this machine has none beyond loopback).
        let mut options = json!({ "args": [
            "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--disable-quic", "--no-first-run", "--window-size=1400,1000",
            format!("--user-data-dir={}", profile.display()),
        ]});
        if let Some(b) = binary {
            options["binary"] = json!(b);
        }
        let caps = json!({ "capabilities": { "alwaysMatch": {
            "browserName": "chrome", "goog:chromeOptions": options } } });
        let (code, body) = http(&addr, "POST", "/session", Some(&caps));
        let v: Value = serde_json::from_slice(&body).unwrap_or(Value::Null);
        assert_eq!(code, 200, "new session: {v}");
        let session = v["value"]["sessionId"]
            .as_str()
            .expect("a session id")
            .to_string();
        Some(Browser {
            addr,
            session,
            _driver: Running(child),
        })
    }

    fn call(&self, method: &str, what: &str, body: Option<Value>) -> Value {
        let path = format!("/session/{}/{what}", self.session);
        let (code, out) = http(&self.addr, method, &path, body.as_ref());
        let v: Value = serde_json::from_slice(&out).unwrap_or(Value::Null);
        assert_eq!(code, 200, "{method} {what}: {v}");
        v["value"].clone()
    }

    fn open(&self, url: &str) {
        self.call("POST", "url", Some(json!({ "url": url })));
    }

    fn run(&self, script: &str) -> Value {
        self.call(
            "POST",
            "execute/sync",
            Some(json!({ "script": script, "args": [] })),
        )
    }

    fn screenshot(&self, to: &Path) {
        use base64::Engine as _;
        let png = self.call("GET", "screenshot", None);
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(png.as_str().expect("base64 text"))
            .expect("a PNG");
        assert!(bytes.starts_with(b"\x89PNG"), "a PNG");
        std::fs::write(to, bytes).expect("write the screenshot");
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let path = format!("/session/{}", self.session);
        let _ = http(&self.addr, "DELETE", &path, None);
    }
}

/// What a person sees, read off the page.
const LOOK: &str = r#"
const q = (s) => [...document.querySelectorAll(s)];
return {
  nodes: q('#tree .node').map(n => [n.dataset.path, n.dataset.status]),
  rows: q('#table2 tbody tr').map(r => [...r.cells].map(c => c.textContent)),
  boxes: q('#timeline g.run').map(g => g.dataset.primitive),
  force: q('#force svg').map(s => [s.dataset.arm, Number(s.dataset.points),
           s.querySelectorAll('polyline.series').length,
           (s.querySelector('polyline.series') || {getAttribute: () => ''}).getAttribute('points').split(' ').length]),
  current: document.getElementById('current').textContent,
  outcome: document.getElementById('outcome').textContent,
  ended: document.body.dataset.ended === 'true',
  slider: document.getElementById('scrub').hidden ? null : Number(document.getElementById('slider').max),
};"#;

fn screenshot_path(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("monitor");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn a_person_watching_the_pin_insertion_sees_it_happen() {
    let Some(browser) = Browser::start() else {
        return;
    };
    let events = tmp_dir("live").join("run.jsonl");
    // Paced at 10x so that the run lasts seconds and the page sees it going on.
    let (_run, url) = start_bt_run(&[
        "trees/pin_insertion.yaml",
        "-q",
        "--monitor",
        "127.0.0.1:0",
        "--speed",
        "10",
        "--linger",
        "120",
        "--events",
        events.to_str().unwrap(),
    ]);
    browser.open(&url);
    let deadline = Instant::now() + Duration::from_secs(300);
    let mut looks: Vec<Value> = Vec::new();
    let mut seen_running = std::collections::BTreeSet::new();
    let mut seen_finished = std::collections::BTreeSet::new();
    let mut current_primitives = std::collections::BTreeSet::new();
    let mut mid_shot = false;
    loop {
        let look = browser.run(LOOK);
        for n in look["nodes"].as_array().unwrap() {
            let (path, status) = (n[0].as_str().unwrap(), n[1].as_str().unwrap());
            match status {
                "running" => seen_running.insert(path.to_string()),
                "success" | "failure" => seen_finished.insert(path.to_string()),
                _ => false,
            };
        }
        current_primitives.insert(look["current"].as_str().unwrap_or("").to_string());
        let ended = look["ended"].as_bool().unwrap();
        // Mid-run, for docs/monitor.md and the README (UPDATE_SCREENSHOT=1 writes it there).
        if !mid_shot && look["rows"].as_array().unwrap().len() >= 22 && !ended {
            mid_shot = true;
            browser.screenshot(&screenshot_path("live-mid-run.png"));
            if std::env::var_os("UPDATE_SCREENSHOT").is_some() {
                browser.screenshot(&root().join("docs/images/monitor.png"));
            }
        }
        looks.push(look);
        if ended {
            break;
        }
        assert!(Instant::now() < deadline, "the run did not end on the page");
        std::thread::sleep(Duration::from_millis(300));
    }
    let last = looks.last().unwrap();
    // Watched while it ran: several looks, with nodes running and nodes finished.
    assert!(
        looks.len() >= 5,
        "only {} looks before the end",
        looks.len()
    );
    assert!(
        seen_running.iter().any(|p| p.ends_with("/insert")),
        "never saw the insertion running: {seen_running:?}"
    );
    assert!(seen_running.iter().any(|p| seen_finished.contains(p)));
    // The running primitive was named with its number and name ("left: 14 contact-push — …").
    assert!(
        current_primitives
            .iter()
            .any(|c| c.contains(": 14 contact-push — ")),
        "{current_primitives:?}"
    );
    // Table II grew while the page watched, and names every primitive beside its number.
    let counts: Vec<usize> = looks
        .iter()
        .map(|l| l["rows"].as_array().unwrap().len())
        .collect();
    let middle = counts[counts.len() / 2];
    assert!(
        0 < middle && middle < *counts.last().unwrap(),
        "rows did not grow: {counts:?}"
    );
    let rows = last["rows"].as_array().unwrap();
    let primitives: Vec<&str> = rows.iter().map(|r| r[2].as_str().unwrap()).collect();
    for want in [
        "2 approach",
        "5 contact",
        "9 grasp",
        "16 slide",
        "14 contact-push",
        "3 release",
    ] {
        assert!(primitives.contains(&want), "no {want} in {primitives:?}");
    }
    assert!(
        rows.iter()
            .all(|r| r[4].as_str() == Some("left") || r[4].as_str() == Some("right")),
        "{rows:?}"
    );
    assert_eq!(
        last["boxes"].as_array().unwrap().len(),
        rows.len(),
        "one box per row"
    );
    // The force plots: one per arm, three series each, with data.
    let force = last["force"].as_array().unwrap();
    assert_eq!(force.len(), 2, "{force:?}");
    for f in force {
        assert!(f[1].as_u64().unwrap() > 100, "{f:?}");
        assert_eq!(f[2], 3, "{f:?}");
        assert_eq!(f[1], f[3], "every sample drawn: {f:?}");
    }
    assert!(
        last["outcome"]
            .as_str()
            .unwrap()
            .contains("truth: pin inserted in hole"),
        "{last}"
    );
    assert!(mid_shot, "no look with 22 rows before the end: {counts:?}");
    browser.screenshot(&screenshot_path("live-end.png"));

    // The same run replayed from its --events file, with the slider moved back to the middle.
    let (_replay, replay_url) = start_bt_run(&[
        "replay",
        events.to_str().unwrap(),
        "--monitor",
        "127.0.0.1:0",
        "--linger",
        "120",
    ]);
    browser.open(&replay_url);
    let deadline = Instant::now() + Duration::from_secs(60);
    let whole = loop {
        let look = browser.run(LOOK);
        if look["ended"].as_bool() == Some(true) {
            break look;
        }
        assert!(Instant::now() < deadline, "the replay did not load");
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(
        whole["rows"], last["rows"],
        "the replay shows the run as it was"
    );
    let end = whole["slider"].as_f64().expect("a slider");
    assert!(end > 20.0, "{end}");
    browser.run(&format!(
        "const s = document.getElementById('slider'); s.value = {}; s.dispatchEvent(new Event('input')); return true;",
        end / 2.0
    ));
    std::thread::sleep(Duration::from_millis(300));
    let half = browser.run(LOOK);
    let half_rows = half["rows"].as_array().unwrap().len();
    assert!(
        0 < half_rows && half_rows < rows.len(),
        "{half_rows} rows at half time of {}",
        rows.len()
    );
    assert!(
        half["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n[1] == "running"),
        "something runs at half time"
    );
    browser.screenshot(&screenshot_path("replay-half.png"));
}
