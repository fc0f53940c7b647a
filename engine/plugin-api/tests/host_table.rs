//! The SDK's shims check the host's table before reading it: a table of another ABI version, or
//! one shorter than this build's `HostVTable`, is refused (FAILURE) without touching a callback.

use bt_plugin_api::abi::*;
use bt_plugin_api::prelude::*;
use std::ffi::c_void;
use std::sync::atomic::{AtomicBool, Ordering};

static TICKED: AtomicBool = AtomicBool::new(false);

struct Probe;

impl Primitive for Probe {
    fn manifest() -> Manifest {
        Manifest::action("Probe")
    }
    fn create(_: &Config) -> Result<Self, String> {
        Ok(Probe)
    }
    fn tick(&mut self, ctx: &mut PrimitiveContext<'_>) -> Status {
        TICKED.store(true, Ordering::SeqCst);
        ctx.info("ticked");
        Status::Success
    }
}

bt_plugin_api::export_primitives!(Probe);

/// A host table's header, followed by zeroes: any callback read would be a null call.
#[repr(C, align(8))]
struct FakeTable {
    abi_version: u32,
    size: usize,
    rest: [usize; 32],
}

fn tick_with(table: &FakeTable) -> BtStatus {
    let vt = &bt_plugin_table_vtables()[0];
    let cfg = r#"{"path": "/main/Probe", "ports": {}}"#;
    let mut leaf: *mut c_void = std::ptr::null_mut();
    let mut buf = [0u8; 256];
    let mut err = BtStrBuf {
        ptr: buf.as_mut_ptr(),
        cap: buf.len(),
        len: 0,
    };
    let create = vt.create.expect("create");
    // SAFETY: the shim's own entry points with valid arguments; the fake table carries a valid
    // header, which is all the check reads.
    unsafe {
        assert_eq!(create(BtStr::new(cfg), &mut leaf, &mut err), BtCode::OK);
        let host = (table as *const FakeTable).cast::<HostVTable>();
        let st = (vt.tick.expect("tick"))(leaf, host, std::ptr::null_mut());
        (vt.halt.expect("halt"))(leaf, host, std::ptr::null_mut());
        (vt.drop.expect("drop"))(leaf);
        st
    }
}

fn bt_plugin_table_vtables() -> &'static [LeafVTable] {
    let t = bt_plugin_table();
    // SAFETY: the table built by the export macro.
    unsafe { std::slice::from_raw_parts(t.primitives, t.primitives_len) }
}

#[test]
fn a_host_table_of_another_version_or_too_small_is_refused() {
    let full = std::mem::size_of::<HostVTable>();
    let other_version = FakeTable {
        abi_version: ABI_VERSION + 1,
        size: full,
        rest: [0; 32],
    };
    assert_eq!(tick_with(&other_version), BtStatus::FAILURE);
    let smaller = FakeTable {
        abi_version: ABI_VERSION,
        size: full - 8,
        rest: [0; 32],
    };
    assert_eq!(tick_with(&smaller), BtStatus::FAILURE);
    assert!(
        !TICKED.load(Ordering::SeqCst),
        "the primitive ran on a bad table"
    );

    // SAFETY: a null table is refused by the check itself.
    assert!(unsafe { HostVTable::check(std::ptr::null()) }.is_err());
}
