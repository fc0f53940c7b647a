//! The HTTP side: the bundled page, `/info`, and `/events` as server-sent events.

use crate::feed::Feed;
use std::io::Write;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tiny_http::{Header, Method, Request, Response, Server};

const INDEX_HTML: &str = include_str!("../assets/index.html");
const MONITOR_JS: &str = include_str!("../assets/monitor.js");
const MONITOR_CSS: &str = include_str!("../assets/monitor.css");

/// More streams than this at once are refused (503): each holds a thread.
const MAX_STREAMS: usize = 32;
/// How long a stream waits for new lines before it looks at the stop flag again.
const POLL: Duration = Duration::from_millis(500);
/// A stream sends at most this often: a page draws at about this rate anyway, and waking per
/// line would take CPU from the run it watches.
const BATCH: Duration = Duration::from_millis(50);
/// A comment line this often keeps proxies from closing an idle stream, and finds a closed tab.
const KEEPALIVE: Duration = Duration::from_secs(15);

/// Whether the feed is a run going on now or a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Live,
    Replay,
}

impl Mode {
    fn as_str(self) -> &'static str {
        match self {
            Mode::Live => "live",
            Mode::Replay => "replay",
        }
    }
}

#[derive(Debug)]
pub struct MonitorError {
    pub addr: String,
    pub reason: String,
}

impl std::fmt::Display for MonitorError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "cannot serve the monitor on {}: {}",
            self.addr, self.reason
        )
    }
}

impl std::error::Error for MonitorError {}

struct Shared {
    feed: Feed,
    info: String,
    stop: AtomicBool,
    streams: AtomicUsize,
    /// Streams ever opened, for callers that wait for a first viewer.
    opened: AtomicUsize,
}

/// A running monitor server. Dropping it stops the server and its streams.
pub struct Monitor {
    addr: SocketAddr,
    shared: Arc<Shared>,
    server: Arc<Server>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Monitor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Monitor").field("addr", &self.addr).finish()
    }
}

impl Monitor {
    /// Binds `addr` (port 0: a free port) and serves `feed` from a thread of its own.
    pub fn start(
        addr: SocketAddr,
        feed: Feed,
        mode: Mode,
        title: &str,
    ) -> Result<Monitor, MonitorError> {
        let server = Server::http(addr).map_err(|e| MonitorError {
            addr: addr.to_string(),
            reason: e.to_string(),
        })?;
        let bound = server.server_addr().to_ip().ok_or_else(|| MonitorError {
            addr: addr.to_string(),
            reason: "not an IP socket".into(),
        })?;
        let info = serde_json::json!({ "mode": mode.as_str(), "title": title }).to_string();
        let shared = Arc::new(Shared {
            feed,
            info,
            stop: AtomicBool::new(false),
            streams: AtomicUsize::new(0),
            opened: AtomicUsize::new(0),
        });
        let server = Arc::new(server);
        let thread = {
            let (server, shared) = (server.clone(), shared.clone());
            std::thread::Builder::new()
                .name("bt-monitor".into())
                .spawn(move || serve(&server, &shared))
                .map_err(|e| MonitorError {
                    addr: addr.to_string(),
                    reason: e.to_string(),
                })?
        };
        Ok(Monitor {
            addr: bound,
            shared,
            server,
            thread: Some(thread),
        })
    }

    /// The address actually bound.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address, `http://127.0.0.1:PORT/`.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// How many event streams browsers have opened so far.
    pub fn streams_opened(&self) -> usize {
        self.shared.opened.load(Ordering::Relaxed)
    }
}

impl Drop for Monitor {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.server.unblock();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn serve(server: &Server, shared: &Arc<Shared>) {
    while !shared.stop.load(Ordering::Relaxed) {
        match server.recv_timeout(POLL) {
            Ok(Some(request)) => answer(request, shared),
            Ok(None) => {}
            Err(_) => break,
        }
    }
}

fn header(name: &str, value: &str) -> Header {
    // Only our own constant names and values come here.
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("a valid header")
}

fn answer(request: Request, shared: &Arc<Shared>) {
    if !matches!(request.method(), Method::Get | Method::Head) {
        let r = Response::from_string("the monitor is read-only: GET only\n")
            .with_status_code(405)
            .with_header(header("Allow", "GET, HEAD"));
        let _ = request.respond(r);
        return;
    }
    let path = request.url().split(['?', '#']).next().unwrap_or("/");
    let (body, kind) = match path {
        "/" | "/index.html" => (INDEX_HTML, "text/html; charset=utf-8"),
        "/monitor.js" => (MONITOR_JS, "text/javascript; charset=utf-8"),
        "/monitor.css" => (MONITOR_CSS, "text/css; charset=utf-8"),
        "/info" => (shared.info.as_str(), "application/json"),
        "/events" => return stream(request, shared),
        _ => {
            let _ = request.respond(Response::from_string("not found\n").with_status_code(404));
            return;
        }
    };
    let r = Response::from_string(body)
        .with_header(header("Content-Type", kind))
        .with_header(header("Cache-Control", "no-store"))
        .with_header(header("X-Content-Type-Options", "nosniff"));
    let _ = request.respond(r);
}

/// `/events`: the feed from `Last-Event-ID` (a reconnect) or the start, on a thread of its own.
fn stream(request: Request, shared: &Arc<Shared>) {
    if shared.streams.fetch_add(1, Ordering::Relaxed) >= MAX_STREAMS {
        shared.streams.fetch_sub(1, Ordering::Relaxed);
        let _ = request.respond(
            Response::from_string("too many monitor streams open\n").with_status_code(503),
        );
        return;
    }
    shared.opened.fetch_add(1, Ordering::Relaxed);
    let cursor = request
        .headers()
        .iter()
        .find(|h| h.field.equiv("Last-Event-ID"))
        .and_then(|h| h.value.as_str().trim().parse::<usize>().ok())
        .unwrap_or(0);
    let shared = shared.clone();
    let spawned = std::thread::Builder::new()
        .name("bt-monitor-stream".into())
        .spawn({
            let shared = shared.clone();
            move || {
                let mut out = request.into_writer();
                let _ = send(&mut out, &shared, cursor);
                shared.streams.fetch_sub(1, Ordering::Relaxed);
            }
        });
    if spawned.is_err() {
        shared.streams.fetch_sub(1, Ordering::Relaxed);
    }
}

fn send(out: &mut dyn Write, shared: &Shared, mut cursor: usize) -> std::io::Result<()> {
    out.write_all(
        b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\n\
          Connection: close\r\nX-Content-Type-Options: nosniff\r\n\r\nretry: 1000\n\n",
    )?;
    out.flush()?;
    let mut quiet_since = Instant::now();
    let mut batch = Vec::with_capacity(64 * 1024);
    while !shared.stop.load(Ordering::Relaxed) {
        let (lines, finished) = shared.feed.wait_from(cursor, POLL);
        batch.clear();
        for line in &lines {
            cursor += 1;
            // A JSON line has no raw newline, so one `data:` field carries it.
            let _ = write!(batch, "id: {cursor}\ndata: {line}\n\n");
        }
        if finished {
            batch.extend_from_slice(b"event: end\ndata: {}\n\n");
        } else if lines.is_empty() {
            if quiet_since.elapsed() < KEEPALIVE {
                continue;
            }
            batch.extend_from_slice(b": keepalive\n\n");
        }
        out.write_all(&batch)?;
        out.flush()?;
        quiet_since = Instant::now();
        if finished {
            break;
        }
        std::thread::sleep(BATCH);
    }
    Ok(())
}
