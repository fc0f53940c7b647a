//! Bytes → `bt_yaml::load_str` with the built-in kinds; a tree that loads is ticked and halted.
//! Bytes that are not UTF-8 are passed on as a lossy reader would (the file loader refuses them
//! before parsing; `fuzz_trees` covers that path).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::time::Duration;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let registry = bt_core::Registry::with_builtins();
    match bt_yaml::load_str(&text, "fuzz.yaml", &registry) {
        Ok(mut loaded) => {
            let mut rec = bt_core::Recorder::default();
            let mut now = Duration::ZERO;
            for t in 0..20u64 {
                now += Duration::from_millis(1 + (t * 37) % 200);
                loaded.tree.tick(now, &mut rec);
            }
            loaded.tree.halt(now + Duration::from_millis(1), &mut rec);
        }
        Err(diags) => {
            assert!(!diags.is_empty(), "refused with no diagnostic");
            for d in &diags {
                assert!(!d.message.is_empty(), "a diagnostic without a message");
                let _ = d.to_string();
            }
        }
    }
});
