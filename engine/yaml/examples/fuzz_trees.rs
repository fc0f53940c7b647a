//! The tree-file no-panic run at scale: `cargo run --release -p bt-yaml --example fuzz_trees --
//! [CASES] [SEED] [FIRST]` or `-- --file PATH...` (default 1,000,000 cases, seed 1, from case 0). Each case is loaded
//! (`load_str`; bytes that are not UTF-8 also through `load_file`, which locates the bad byte),
//! and a tree that loads is ticked 20 times and halted. Prints the counts and the time; on a
//! panic prints the case (its number, and the input escaped) and exits 1. `FUZZ_TRACE=1` prints
//! each case number before it runs (for a crash that is not a panic: a stack overflow or abort);
//! `FUZZ_SHOW=1` prints each case's text.
//! See docs/benchmarks.md, "Fuzzing".

#[path = "../tests/common/trees.rs"]
mod trees;

use bt_core::Registry;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::time::Duration;

static LAST_PANIC: Mutex<String> = Mutex::new(String::new());

enum Outcome {
    Loaded,
    Refused,
}

fn check_diags(diags: &[bt_yaml::Diagnostic]) {
    assert!(!diags.is_empty(), "refused with no diagnostic");
    for d in diags {
        assert!(!d.message.is_empty(), "a diagnostic without a message");
        let _ = d.to_string();
    }
    let _ = bt_yaml::render(diags);
}

fn run(text: &str, registry: &Registry) -> Outcome {
    match bt_yaml::load_str(text, "fuzz.yaml", registry) {
        Ok(mut loaded) => {
            let mut rec = bt_core::Recorder::default();
            let mut now = Duration::ZERO;
            for t in 0..20u64 {
                now += Duration::from_millis(1 + (t * 37) % 200);
                loaded.tree.tick(now, &mut rec);
            }
            loaded.tree.halt(now + Duration::from_millis(1), &mut rec);
            // A halted tree ticks again from the start.
            loaded.tree.tick(now + Duration::from_millis(2), &mut rec);
            loaded.tree.halt(now + Duration::from_millis(3), &mut rec);
            for w in &loaded.warnings {
                let _ = w.to_string();
            }
            Outcome::Loaded
        }
        Err(diags) => {
            check_diags(&diags);
            Outcome::Refused
        }
    }
}

/// One case, as the CLI would see it: UTF-8 text to `load_str`, other bytes through a file.
fn exercise(bytes: &[u8], registry: &Registry, scratch: &std::path::Path) -> Outcome {
    match std::str::from_utf8(bytes) {
        Ok(text) => run(text, registry),
        Err(_) => {
            std::fs::write(scratch, bytes).expect("write the scratch file");
            match bt_yaml::load_file(scratch, registry) {
                Ok(_) => panic!("bytes that are not UTF-8 loaded"),
                Err(d) => check_diags(&d),
            }
            // And the text a lossy reader would pass on.
            let _ = run(&String::from_utf8_lossy(bytes), registry);
            Outcome::Refused
        }
    }
}

fn escaped(bytes: &[u8]) -> String {
    bytes.escape_ascii().to_string().replace("\\n", "\\n\n")
}

/// `--file PATH...`: runs saved cases (say, a fuzz artifact) the same way, with their times.
fn replay(paths: &[String]) -> std::process::ExitCode {
    let registry = Registry::with_builtins();
    let scratch = std::env::temp_dir().join(format!("fuzz_trees-{}.yaml", std::process::id()));
    for p in paths {
        let bytes = std::fs::read(p).expect("read the case");
        let t = std::time::Instant::now();
        let what = match exercise(&bytes, &registry, &scratch) {
            Outcome::Loaded => "loaded",
            Outcome::Refused => "refused",
        };
        println!(
            "{p}: {} bytes, {what}, {:.3} s",
            bytes.len(),
            t.elapsed().as_secs_f64()
        );
    }
    let _ = std::fs::remove_file(&scratch);
    std::process::ExitCode::SUCCESS
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).is_some_and(|a| a == "--file") {
        return replay(&args[2..]);
    }
    let cases: u64 = args
        .get(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let first: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    let seeds = trees::seeds();
    let registry = Registry::with_builtins();
    let scratch = std::env::temp_dir().join(format!("fuzz_trees-{}.yaml", std::process::id()));
    let trace = std::env::var_os("FUZZ_TRACE").is_some();
    let show = std::env::var_os("FUZZ_SHOW").is_some();
    // A panic's message would flood the terminal: it is kept and printed with the case.
    std::panic::set_hook(Box::new(|info| {
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        *LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()) = format!("{info}{at}");
    }));
    let started = std::time::Instant::now();
    let (mut loaded, mut refused, mut utf8, mut bytes_total) = (0u64, 0u64, 0u64, 0u64);
    for n in first..first + cases {
        let bytes = trees::case(&seeds, seed, n);
        if trace {
            eprintln!("case {n}");
        }
        if show {
            eprintln!("--- case {n}\n{}", String::from_utf8_lossy(&bytes));
        }
        bytes_total += bytes.len() as u64;
        utf8 += u64::from(std::str::from_utf8(&bytes).is_ok());
        match catch_unwind(AssertUnwindSafe(|| exercise(&bytes, &registry, &scratch))) {
            Ok(Outcome::Loaded) => loaded += 1,
            Ok(Outcome::Refused) => refused += 1,
            Err(_) => {
                let msg = LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()).clone();
                eprintln!(
                    "case {n} (seed {seed}) panicked: {msg}\nreproduce: cargo run --release -p bt-yaml --example fuzz_trees -- 1 {seed} {n}\ninput ({} bytes, escaped):\n{}",
                    bytes.len(),
                    escaped(&bytes)
                );
                let _ = std::fs::remove_file(&scratch);
                return std::process::ExitCode::FAILURE;
            }
        }
        if !trace && cases >= 100_000 && (n - first + 1).is_multiple_of(100_000) {
            eprintln!(
                "  {} cases, {:.1} s",
                n - first + 1,
                started.elapsed().as_secs_f64()
            );
        }
    }
    let _ = std::fs::remove_file(&scratch);
    println!(
        "{cases} tree files (seed {seed}, from case {first}; {utf8} UTF-8, {:.1} MB): {loaded} loaded, {refused} refused, 0 panics, {:.1} s",
        bytes_total as f64 / 1e6,
        started.elapsed().as_secs_f64()
    );
    std::process::ExitCode::SUCCESS
}
