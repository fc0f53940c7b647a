//! Bytes → `cell_assembly::CellFile::parse` (UTF-8 only, as `CellFile::load` reads it). A parsed
//! file is not built: building a simulated cell is slow and a real device would connect
//! (`fuzz_cells` builds the safe ones).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = cell_assembly::CellFile::parse(text, "fuzz.yaml") {
        assert!(!e.message.is_empty(), "an error without a message");
    }
});
