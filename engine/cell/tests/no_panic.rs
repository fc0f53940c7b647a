//! Nothing in a cell file may panic the loader or the assembly: 10,000 mangled files (a larger
//! run is `cargo run --release -p cell-assembly --example fuzz_cells -- 100000`).

#[path = "common/mangle.rs"]
mod mangle;

#[test]
fn ten_thousand_mangled_cell_files_never_panic() {
    let seeds = mangle::seeds();
    let mut parsed = 0;
    let cases = 10_000;
    for n in 0..cases {
        let bytes = mangle::case(&seeds, 1, n);
        let r = std::panic::catch_unwind(|| mangle::exercise(&bytes));
        match r {
            Ok(true) => parsed += 1,
            Ok(false) => {}
            Err(_) => panic!("case {n} panicked:\n{}", String::from_utf8_lossy(&bytes)),
        }
    }
    // The generator must produce both kinds, or it tests nothing.
    assert!(
        parsed > 100 && parsed < cases - 100,
        "{parsed} of {cases} parsed"
    );
}
