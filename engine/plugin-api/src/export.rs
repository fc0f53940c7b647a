//! The generic `extern "C"` shims behind [`export_primitives!`](crate::export_primitives), and the
//! static plugin table they fill. Every entry point catches panics.

use crate::abi::*;
use crate::primitive::{
    Category, Config, ControlMode, Direction, Level, Manifest, PortDefault, PortType, Primitive,
    PrimitiveContext,
};
use std::any::Any;
use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The message of a caught panic.
pub fn panic_message(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

/// One live instance: the primitive, plus its config to rebuild it after a panic.
struct Instance<P> {
    config: Config,
    prim: Option<P>,
}

/// Leaf entry points for primitive `P`.
pub struct Shims<P>(std::marker::PhantomData<P>);

impl<P: Primitive> Shims<P> {
    unsafe extern "C" fn create(cfg: BtStr, out: *mut *mut c_void, err: *mut BtStrBuf) -> BtCode {
        let write_err = |msg: &str| {
            if !err.is_null() {
                // SAFETY: the host passes a valid, writable buffer.
                unsafe { (*err).write(msg) };
            }
        };
        if out.is_null() {
            write_err("null output pointer");
            return BtCode::BAD_ARGUMENT;
        }
        // SAFETY: the host's config string is valid during the call.
        let json = unsafe { cfg.as_str() }.into_owned();
        let r = catch_unwind(AssertUnwindSafe(|| {
            let config = Config::from_json(&json, &P::manifest())?;
            let prim = P::create(&config)?;
            Ok::<_, String>(Instance {
                config,
                prim: Some(prim),
            })
        }));
        match r {
            Ok(Ok(inst)) => {
                // SAFETY: `out` checked non-null.
                unsafe { *out = Box::into_raw(Box::new(inst)).cast() };
                BtCode::OK
            }
            Ok(Err(msg)) => {
                write_err(&msg);
                BtCode::BAD_ARGUMENT
            }
            Err(p) => {
                write_err(&format!(
                    "primitive panicked in create: {}",
                    panic_message(&*p)
                ));
                BtCode::PANIC
            }
        }
    }

    fn with_instance(
        leaf: *mut c_void,
        host: *const HostVTable,
        ctx: *mut BtHostCtx,
        what: &str,
        f: impl FnOnce(&mut P, &mut PrimitiveContext<'_>) -> BtStatus,
    ) -> BtStatus {
        if leaf.is_null() {
            return BtStatus::FAILURE;
        }
        // Refuse a host table of another version, or one shorter than ours, before reading past
        // its header. No host callback can be trusted then, so the reason goes to stderr.
        // SAFETY: every host table starts with the version/size header.
        if let Err(e) = unsafe { HostVTable::check(host) } {
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "bt plugin: refusing to {what}: {e}");
            return BtStatus::FAILURE;
        }
        // SAFETY: `leaf` came from `create` and is exclusively ours during the call; `host`
        // and `ctx` are valid for this call by the host contract.
        let inst = unsafe { &mut *leaf.cast::<Instance<P>>() };
        let host = unsafe { &*host };
        let mut cx = unsafe { PrimitiveContext::from_raw(host, ctx) };
        if inst.prim.is_none() {
            // Poisoned by an earlier panic: start afresh from the same config.
            match catch_unwind(AssertUnwindSafe(|| P::create(&inst.config))) {
                Ok(Ok(p)) => inst.prim = Some(p),
                Ok(Err(e)) => {
                    cx.error(&format!(
                        "could not re-create the primitive after a panic: {e}"
                    ));
                    return BtStatus::FAILURE;
                }
                Err(p) => {
                    cx.error(&format!(
                        "primitive panicked in create: {}",
                        panic_message(&*p)
                    ));
                    return BtStatus::PANICKED;
                }
            }
        }
        let Some(prim) = inst.prim.as_mut() else {
            return BtStatus::FAILURE;
        };
        match catch_unwind(AssertUnwindSafe(|| f(prim, &mut cx))) {
            Ok(s) => s,
            Err(p) => {
                let msg = format!("primitive panicked in {what}: {}", panic_message(&*p));
                // The instance may be half-updated: drop it (catching a panicking Drop) and
                // rebuild it on the next tick.
                if let Some(old) = inst.prim.take() {
                    let _ = catch_unwind(AssertUnwindSafe(move || drop(old)));
                }
                let _ = catch_unwind(AssertUnwindSafe(|| cx.log(Level::Error, &msg)));
                BtStatus::PANICKED
            }
        }
    }

    unsafe extern "C" fn tick(
        leaf: *mut c_void,
        host: *const HostVTable,
        ctx: *mut BtHostCtx,
    ) -> BtStatus {
        Self::with_instance(leaf, host, ctx, "tick", |p, cx| p.tick(cx).into())
    }

    unsafe extern "C" fn halt(leaf: *mut c_void, host: *const HostVTable, ctx: *mut BtHostCtx) {
        Self::with_instance(leaf, host, ctx, "halt", |p, cx| {
            p.halt(cx);
            BtStatus::IDLE
        });
    }

    unsafe extern "C" fn drop(leaf: *mut c_void) {
        if leaf.is_null() {
            return;
        }
        // SAFETY: `leaf` came from `create`; the host drops it exactly once.
        let b = unsafe { Box::from_raw(leaf.cast::<Instance<P>>()) };
        let _ = catch_unwind(AssertUnwindSafe(move || std::mem::drop(b)));
    }
}

/// Owned storage behind a [`BtManifest`]'s pointers.
struct ManifestStore {
    strings: Vec<String>,
    taxonomy: Vec<u32>,
    ports: Vec<BtPortDecl>,
    /// Per port, its `one_of` strings and the `BtStr`s pointing into them.
    _one_of: Vec<(Vec<String>, Vec<BtStr>)>,
}

/// A plugin table and everything its pointers point into. Built once, kept for the life of the
/// process (in a `static` of the plugin), so the pointers never dangle.
pub struct TableHolder {
    _stores: Vec<ManifestStore>,
    _version: String,
    vtables: Vec<LeafVTable>,
    table: BtPluginTable,
}

// SAFETY: the holder is immutable after construction; its raw pointers point into its own heap
// allocations, which never move or change.
unsafe impl Send for TableHolder {}
// SAFETY: as above.
unsafe impl Sync for TableHolder {}

/// What one primitive contributes to the table.
pub struct Described {
    manifest: Manifest,
    create: unsafe extern "C" fn(BtStr, *mut *mut c_void, *mut BtStrBuf) -> BtCode,
    tick: unsafe extern "C" fn(*mut c_void, *const HostVTable, *mut BtHostCtx) -> BtStatus,
    halt: unsafe extern "C" fn(*mut c_void, *const HostVTable, *mut BtHostCtx),
    drop: unsafe extern "C" fn(*mut c_void),
}

/// Describes primitive `P` for the table.
pub fn describe<P: Primitive>() -> Described {
    Described {
        manifest: P::manifest(),
        create: Shims::<P>::create,
        tick: Shims::<P>::tick,
        halt: Shims::<P>::halt,
        drop: Shims::<P>::drop,
    }
}

fn port_type(t: PortType) -> BtPortType {
    match t {
        PortType::Bool => BtPortType::BOOL,
        PortType::Int => BtPortType::INT,
        PortType::Float => BtPortType::FLOAT,
        PortType::String => BtPortType::STRING,
        PortType::Vec3 => BtPortType::VEC3,
        PortType::Pose => BtPortType::POSE,
        PortType::Wrench => BtPortType::WRENCH,
    }
}

/// A port's constraints in ABI form; `one_of` points into the store.
fn port_constraints(c: &crate::primitive::Constraints, one_of: &[BtStr]) -> BtPortConstraints {
    let mut out = BtPortConstraints::default();
    if let Some((v, exclusive)) = c.min {
        out.flags = out.flags | BtConstraintFlags::MIN;
        if exclusive {
            out.flags = out.flags | BtConstraintFlags::MIN_EXCLUSIVE;
        }
        out.min = v;
    }
    if let Some((v, exclusive)) = c.max {
        out.flags = out.flags | BtConstraintFlags::MAX;
        if exclusive {
            out.flags = out.flags | BtConstraintFlags::MAX_EXCLUSIVE;
        }
        out.max = v;
    }
    if c.non_zero {
        out.flags = out.flags | BtConstraintFlags::NON_ZERO;
    }
    if c.unit {
        out.flags = out.flags | BtConstraintFlags::UNIT;
    }
    if c.names_arm {
        out.flags = out.flags | BtConstraintFlags::NAMES_ARM;
    }
    if !one_of.is_empty() {
        out.one_of = one_of.as_ptr();
        out.one_of_len = one_of.len();
    }
    out
}

impl TableHolder {
    pub fn new(primitives: Vec<Described>) -> TableHolder {
        let mut stores = Vec::new();
        let mut vtables = Vec::new();
        for d in primitives {
            let m = &d.manifest;
            // Strings first, so their heap buffers are final before we point at them.
            let mut strings = vec![m.name.clone(), m.doc.clone()];
            for p in &m.ports {
                strings.push(p.name.clone());
                strings.push(p.doc.clone());
                strings.push(match &p.default {
                    PortDefault::Key(k) => k.clone(),
                    PortDefault::Value(crate::primitive::PortValue::String(s)) => s.clone(),
                    _ => String::new(),
                });
            }
            let s = |i: usize| BtStr::new(&strings[i]);
            let one_of: Vec<(Vec<String>, Vec<BtStr>)> = m
                .ports
                .iter()
                .map(|p| {
                    let owned = p.constraints.one_of.clone();
                    let strs = owned.iter().map(|o| BtStr::new(o)).collect();
                    (owned, strs)
                })
                .collect();
            let ports: Vec<BtPortDecl> = m
                .ports
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let base = 2 + 3 * k;
                    let (default_kind, mut default_value, default_key) = match &p.default {
                        PortDefault::Required => {
                            (BtDefaultKind::REQUIRED, BtValue::default(), BtStr::EMPTY)
                        }
                        PortDefault::Optional => {
                            (BtDefaultKind::OPTIONAL, BtValue::default(), BtStr::EMPTY)
                        }
                        PortDefault::Value(v) => (BtDefaultKind::VALUE, v.to_bt(), BtStr::EMPTY),
                        PortDefault::Key(_) => {
                            (BtDefaultKind::KEY, BtValue::default(), s(base + 2))
                        }
                    };
                    if default_value.tag == BtValueTag::STRING {
                        default_value.s = s(base + 2);
                    }
                    BtPortDecl {
                        name: s(base),
                        ty: port_type(p.ty),
                        direction: match p.direction {
                            Direction::Input => BtDirection::INPUT,
                            Direction::Output => BtDirection::OUTPUT,
                            Direction::InOut => BtDirection::INOUT,
                        },
                        default_kind,
                        default_value,
                        default_key,
                        doc: s(base + 1),
                        constraints: port_constraints(&p.constraints, &one_of[k].1),
                    }
                })
                .collect();
            let store = ManifestStore {
                taxonomy: m.taxonomy.clone(),
                strings,
                ports,
                _one_of: one_of,
            };
            let manifest = BtManifest {
                name: BtStr::new(&store.strings[0]),
                doc: BtStr::new(&store.strings[1]),
                taxonomy: store.taxonomy.as_ptr(),
                taxonomy_len: store.taxonomy.len(),
                control_mode: match m.control_mode {
                    None => BtControlMode::NONE,
                    Some(ControlMode::Position) => BtControlMode::POSITION,
                    Some(ControlMode::Compliant) => BtControlMode::COMPLIANT,
                    Some(ControlMode::Impedance) => BtControlMode::IMPEDANCE,
                },
                category: match m.category {
                    Category::Action => BtCategory::ACTION,
                    Category::Condition => BtCategory::CONDITION,
                },
                ports: store.ports.as_ptr(),
                ports_len: store.ports.len(),
            };
            stores.push(store);
            vtables.push(LeafVTable {
                manifest,
                create: Some(d.create),
                tick: Some(d.tick),
                halt: Some(d.halt),
                drop: Some(d.drop),
            });
        }
        let version = concat!("bt-plugin-api ", env!("CARGO_PKG_VERSION")).to_string();
        let table = BtPluginTable {
            abi_version: ABI_VERSION,
            size: std::mem::size_of::<BtPluginTable>(),
            api_crate_version: BtStr::new(&version),
            primitives: vtables.as_ptr(),
            primitives_len: vtables.len(),
        };
        TableHolder {
            _stores: stores,
            _version: version,
            vtables,
            table,
        }
    }

    pub fn table(&self) -> &BtPluginTable {
        &self.table
    }

    pub fn vtables(&self) -> &[LeafVTable] {
        &self.vtables
    }
}

/// Runs the table builder behind the entry symbol, turning a panic into a null table.
pub fn entry(build: fn() -> &'static TableHolder) -> *const BtPluginTable {
    match catch_unwind(build) {
        Ok(h) => h.table(),
        Err(_) => std::ptr::null(),
    }
}

/// Exports primitives from a plugin crate.
///
/// ```ignore
/// bt_plugin_api::export_primitives!(Approach, Grasp);
/// ```
///
/// It defines:
/// - `pub fn bt_plugin_table() -> &'static bt_plugin_api::abi::BtPluginTable`, for in-process use
///   through the rlib (the test host registers it without dlopen);
/// - the entry symbol `bt_plugin_entry_v2_<crate name>`, for the host's loader. The crate name is
///   in the symbol so that several primitive rlibs link into one binary.
#[macro_export]
macro_rules! export_primitives {
    ($($ty:ty),+ $(,)?) => {
        #[doc(hidden)]
        pub fn __bt_plugin_holder() -> &'static $crate::export::TableHolder {
            static HOLDER: ::std::sync::OnceLock<$crate::export::TableHolder> =
                ::std::sync::OnceLock::new();
            HOLDER.get_or_init(|| {
                $crate::export::TableHolder::new(::std::vec![$($crate::export::describe::<$ty>()),+])
            })
        }

        /// This crate's plugin table (in-process registration through the rlib).
        pub fn bt_plugin_table() -> &'static $crate::abi::BtPluginTable {
            __bt_plugin_holder().table()
        }

        const _: () = assert!($crate::abi::ABI_VERSION == 2, "update the entry symbol's version");

        #[doc(hidden)]
        #[unsafe(export_name = concat!("bt_plugin_entry_v2_", env!("CARGO_CRATE_NAME")))]
        pub extern "C" fn __bt_plugin_entry() -> *const $crate::abi::BtPluginTable {
            $crate::export::entry(__bt_plugin_holder)
        }
    };
}
