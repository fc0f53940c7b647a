//! The cell-file no-panic run at scale: `cargo run --release -p cell-assembly --example
//! fuzz_cells -- [CASES] [SEED]` (default 100,000 cases, seed 1). Prints the counts and the
//! first panicking case, if any; exits 1 on a panic. See docs/benchmarks.md.

#[path = "../tests/common/mangle.rs"]
mod mangle;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let cases: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let seeds = mangle::seeds();
    // A panic's message would flood the terminal; the case is printed instead.
    std::panic::set_hook(Box::new(|_| {}));
    let started = std::time::Instant::now();
    let (mut parsed, mut refused) = (0u64, 0u64);
    for n in 0..cases {
        let bytes = mangle::case(&seeds, seed, n);
        if std::env::var_os("FUZZ_TRACE").is_some() {
            eprintln!("case {n}");
        }
        match std::panic::catch_unwind(|| mangle::exercise(&bytes)) {
            Ok(true) => parsed += 1,
            Ok(false) => refused += 1,
            Err(_) => {
                eprintln!(
                    "case {n} (seed {seed}) panicked:\n{}",
                    String::from_utf8_lossy(&bytes)
                );
                return std::process::ExitCode::FAILURE;
            }
        }
    }
    println!(
        "{cases} cell files (seed {seed}): {parsed} parsed, {refused} refused, 0 panics, {:.1} s",
        started.elapsed().as_secs_f64()
    );
    std::process::ExitCode::SUCCESS
}
