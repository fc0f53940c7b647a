//! `--monitor [ADDR]` and `bt-run replay FILE --monitor [ADDR]`: the browser monitor's CLI side
//! (the server and the page are `bt-monitor`; `docs/monitor.md`).

use crate::signals;
use anyhow::{Context, bail};
use bt_monitor::{Feed, Mode, Monitor};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// `--monitor` with no address: loopback only. Binding elsewhere takes an explicit address.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// `PORT`, `HOST:PORT` with an IP literal or `localhost`, or `[v6]:PORT`.
pub fn parse_addr(text: &str) -> anyhow::Result<SocketAddr> {
    let t = text.trim();
    if let Ok(port) = t.parse::<u16>() {
        return Ok(SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port));
    }
    if let Ok(a) = t.parse::<SocketAddr>() {
        return Ok(a);
    }
    if let Some(port) = t.strip_prefix("localhost:")
        && let Ok(port) = port.parse::<u16>()
    {
        return Ok(SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port));
    }
    bail!(
        "--monitor `{text}`: not an address; expected PORT (on 127.0.0.1), HOST:PORT with an IP address (0 for a free port), or nothing for {DEFAULT_ADDR}; a tree file goes before --monitor, or write --monitor=ADDR"
    )
}

/// Starts the monitor on `addr` and says where on stderr (also with `-q`: it is what the
/// person came for).
pub fn start(addr: &str, feed: Feed, mode: Mode, title: &str) -> anyhow::Result<Monitor> {
    let addr = parse_addr(addr)?;
    let monitor = Monitor::start(addr, feed, mode, title).map_err(|e| {
        let hint = if e.reason.contains("in use") {
            " (another monitor? pass --monitor 127.0.0.1:0 for a free port)"
        } else {
            ""
        };
        anyhow::anyhow!("{e}{hint}")
    })?;
    if !addr.ip().is_loopback() {
        eprintln!(
            "monitor: listening on {} beyond loopback: anyone who can reach it can watch the run",
            monitor.addr()
        );
    }
    eprintln!("monitor: {}", monitor.url());
    Ok(monitor)
}

/// After the run: keep the page up for `linger` seconds, or until a signal.
pub fn linger(monitor: Monitor, linger: Option<f64>) {
    let until = linger.map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0)));
    if until.is_none() {
        eprintln!(
            "monitor: the run is over; still serving {} (Ctrl-C to exit)",
            monitor.url()
        );
    }
    while !signals::stop_requested() && until.is_none_or(|u| Instant::now() < u) {
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(monitor);
}

/// Checks `--linger` and `--speed`.
pub fn check_number(flag: &str, v: Option<f64>) -> anyhow::Result<()> {
    if let Some(v) = v
        && !(v.is_finite() && v >= 0.0)
    {
        bail!("{flag} {v}: expected a number of at least 0");
    }
    Ok(())
}

/// The lines of a recording, checked: each a JSON object with an `event`. `enter` and `tick`
/// lines are dropped (the page draws from status changes). Without a `tree` line (an older
/// recording), one is made from the node paths, so the page can still draw the tree.
pub fn read_recording(path: &Path) -> anyhow::Result<Vec<String>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = Vec::new();
    let mut has_tree = false;
    let mut paths: Vec<String> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = || format!("{}:{}", path.display(), n + 1);
        let v: serde_json::Value = serde_json::from_str(line)
            .map_err(|e| anyhow::anyhow!("{}: not a JSON line: {e}", at()))?;
        let Some(event) = v.get("event").and_then(|e| e.as_str()) else {
            bail!(
                "{}: not a bt-run events line (no \"event\" field; record one with --events FILE.jsonl)",
                at()
            );
        };
        if v.get("time").is_some_and(|t| !t.is_number()) {
            bail!("{}: \"time\" is not a number", at());
        }
        match event {
            "enter" | "tick" => continue,
            "tree" => has_tree = true,
            _ => {}
        }
        if let Some(node) = v.get("node").and_then(|p| p.as_str())
            && !node.is_empty()
            && !paths.iter().any(|p| p == node)
        {
            paths.push(node.to_string());
        }
        lines.push(line.to_string());
    }
    if lines.is_empty() {
        bail!("{}: no events to replay", path.display());
    }
    if !has_tree {
        lines.insert(0, tree_from_paths(&paths));
    }
    Ok(lines)
}

/// A `tree` line from node paths alone: parents from the path prefixes, kinds unknown.
fn tree_from_paths(paths: &[String]) -> String {
    let mut all: Vec<String> = Vec::new();
    for p in paths {
        let parts: Vec<&str> = p.split('/').collect();
        for k in 1..=parts.len() {
            let prefix = parts[..k].join("/");
            if !all.contains(&prefix) {
                all.push(prefix);
            }
        }
    }
    let nodes: Vec<serde_json::Value> = all
        .iter()
        .map(|p| {
            let parent = p
                .rsplit_once('/')
                .and_then(|(parent, _)| all.iter().position(|q| q == parent));
            let name = p.rsplit('/').next().unwrap_or(p);
            serde_json::json!({ "path": p, "name": name, "kind": "", "category": "", "parent": parent })
        })
        .collect();
    serde_json::json!({ "tick": 0, "time": 0.0, "node": "", "event": "tree", "nodes": nodes })
        .to_string()
}

/// `bt-run replay FILE --monitor [ADDR]`.
pub fn replay(file: &Path, addr: &str, linger_for: Option<f64>) -> anyhow::Result<ExitCode> {
    check_number("--linger", linger_for)?;
    let lines = read_recording(file)?;
    let count = lines.len();
    let feed = Feed::recorded(lines);
    signals::install();
    let title = format!("replay of {}", file.display());
    let monitor = start(addr, feed, Mode::Replay, &title)?;
    eprintln!("monitor: {count} records from {}", file.display());
    linger(monitor, linger_for);
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses() {
        assert_eq!(parse_addr("9000").unwrap().to_string(), "127.0.0.1:9000");
        assert_eq!(parse_addr("0.0.0.0:80").unwrap().to_string(), "0.0.0.0:80");
        assert_eq!(
            parse_addr("localhost:0").unwrap().to_string(),
            "127.0.0.1:0"
        );
        assert_eq!(parse_addr("[::1]:8080").unwrap().to_string(), "[::1]:8080");
        let e = parse_addr("trees/pin_insertion.yaml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("not an address") && e.contains("--monitor=ADDR"),
            "{e}"
        );
        assert!(parse_addr("example.com:80").is_err());
    }

    #[test]
    fn a_tree_is_made_from_paths_when_a_recording_has_none() {
        let t: serde_json::Value =
            serde_json::from_str(&tree_from_paths(&["a/b".into(), "a/c/d".into()])).unwrap();
        let nodes = t["nodes"].as_array().unwrap();
        let paths: Vec<&str> = nodes.iter().map(|n| n["path"].as_str().unwrap()).collect();
        assert_eq!(paths, ["a", "a/b", "a/c", "a/c/d"]);
        assert_eq!(nodes[0]["parent"], serde_json::Value::Null);
        assert_eq!(nodes[3]["parent"], 2);
    }
}
