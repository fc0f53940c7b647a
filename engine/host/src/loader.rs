//! Plugin discovery, loading, manifest checking and registration into bt-core's `Registry`.
//!
//! **Libraries are never unloaded.** A loaded library is leaked (`&'static Library`): its plugin
//! table, manifests and function pointers point into it, live leaf instances and their vtables
//! live in it, and a Rust cdylib's thread-locals and statics cannot be torn down safely. The
//! memory cost is one mapping per plugin for the life of the process.
//!
//! **Libraries are loaded once per process.** Opened libraries and their tables are cached by
//! canonical path, so a second `PluginSet` (e.g. one per trial of `bt-run --trials`) reuses the
//! mapping and the table instead of opening the file and calling its entry point again.

use crate::abi::{LeafFns, PluginFactory};
use crate::cell::SharedCell;
use crate::convert::{port_to_value, port_type};
use bt_core::{
    Bound, KindMeta, LeafKindDecl, NodeCategory, PortConstraints, PortDefault, PortDirection,
    PortSpec, Registry, RegistryError,
};
use bt_plugin_api::abi::*;
use bt_plugin_api::{PortType, PortValue};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

/// Why plugins could not be loaded or registered.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("plugin file `{0}` does not exist")]
    MissingFile(PathBuf),
    #[error("plugin directory `{0}` does not exist")]
    MissingDir(PathBuf),
    #[error(
        "plugin file `{0}` is a directory, not a library (a directory of plugins goes on the plugin search path)"
    )]
    IsDirectory(PathBuf),
    #[error("plugin directory `{0}` is not a directory")]
    NotADirectory(PathBuf),
    #[error("cannot load plugin library `{path}`: {message}")]
    LoadFailed { path: PathBuf, message: String },
    #[error(
        "`{path}` is not a bt plugin: it exports no entry symbol (looked for {})",
        quoted(tried)
    )]
    MissingSymbol { path: PathBuf, tried: Vec<String> },
    #[error(
        "`{path}` was built for plugin ABI v{found} (symbol `{symbol}`), but this host speaks v{expected}; rebuild the plugin against this bt-plugin-api"
    )]
    MisversionedSymbol {
        path: PathBuf,
        symbol: String,
        found: u32,
        expected: u32,
    },
    #[error(
        "`{path}`: its plugin table says ABI v{found} (table size {size}), but this host speaks v{expected}"
    )]
    AbiMismatch {
        path: PathBuf,
        found: u32,
        size: usize,
        expected: u32,
    },
    #[error("`{path}`: the plugin's entry point failed (it returned no table)")]
    EntryFailed { path: PathBuf },
    #[error("`{path}`: bad manifest{}: {message}", primitive.as_ref().map(|p| format!(" of `{p}`")).unwrap_or_default())]
    BadManifest {
        path: PathBuf,
        primitive: Option<String>,
        message: String,
    },
    #[error("primitive `{name}` is defined twice: by `{first}` and by `{second}`")]
    DuplicatePrimitive {
        name: String,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("cannot register primitive `{name}` from `{path}`: {source}")]
    Register {
        name: String,
        path: PathBuf,
        source: RegistryError,
    },
}

fn quoted(names: &[String]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    q.join(" and ")
}

/// A port as a manifest declares it, in owned form.
#[derive(Debug, Clone, PartialEq)]
pub struct PortInfo {
    pub name: String,
    pub ty: PortType,
    pub direction: PortDirection,
    pub default: bt_plugin_api::PortDefault,
    pub doc: String,
    /// What the port accepts beyond its type (none for a v1 plugin).
    pub constraints: PortConstraints,
}

/// One primitive, as `bt-run --list-primitives` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveInfo {
    pub name: String,
    pub doc: String,
    pub taxonomy: Vec<u32>,
    /// `position`, `compliant`, `impedance`.
    pub control_mode: Option<&'static str>,
    pub category: NodeCategory,
    pub ports: Vec<PortInfo>,
    /// The library file, or `in-process:<crate>` for an rlib.
    pub provider: PathBuf,
    /// The plugin ABI version of its table (1 or 2).
    pub abi_version: u32,
}

impl PrimitiveInfo {
    /// The port's default as text, for listings.
    pub fn default_text(p: &PortInfo) -> String {
        match &p.default {
            bt_plugin_api::PortDefault::Required => "required".into(),
            bt_plugin_api::PortDefault::Optional => "optional".into(),
            bt_plugin_api::PortDefault::Key(k) => format!("{{{k}}}"),
            bt_plugin_api::PortDefault::Value(v) => {
                bt_plugin_api::json::value_to_json(v).to_string()
            }
        }
    }
}

/// The loaded primitives, ready to register.
#[derive(Default)]
pub struct PluginSet {
    entries: Vec<(PrimitiveInfo, LeafFns)>,
}

impl std::fmt::Debug for PluginSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.entries.iter().map(|(i, _)| (&i.name, &i.provider)))
            .finish()
    }
}

/// Where to look for plugins, in order: `--plugin-path` dirs, then `BT_PLUGIN_PATH`
/// (colon-separated), then the running executable's directory. Files outside those take
/// [`PluginSearch::file`].
#[derive(Debug, Clone, Default)]
pub struct PluginSearch {
    pub plugin_paths: Vec<PathBuf>,
    pub env_paths: Vec<PathBuf>,
    pub exe_dir: Option<PathBuf>,
    pub files: Vec<PathBuf>,
}

impl PluginSearch {
    /// The standard search: the given dirs, `BT_PLUGIN_PATH`, and `current_exe()`'s directory.
    pub fn standard(plugin_paths: &[PathBuf]) -> Self {
        let env_paths = std::env::var_os("BT_PLUGIN_PATH")
            .map(|v| {
                std::env::split_paths(&v)
                    .filter(|p| !p.as_os_str().is_empty())
                    .collect()
            })
            .unwrap_or_default();
        let exe_dir = std::env::current_exe()
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf));
        Self {
            plugin_paths: plugin_paths.to_vec(),
            env_paths,
            exe_dir,
            files: Vec::new(),
        }
    }

    /// Only these dirs (no environment, no executable dir): for tests.
    pub fn only(dirs: &[PathBuf]) -> Self {
        Self {
            plugin_paths: dirs.to_vec(),
            ..Self::default()
        }
    }

    /// Also loads this file, wherever it is (the explicit opt-in).
    pub fn file(mut self, path: impl Into<PathBuf>) -> Self {
        self.files.push(path.into());
        self
    }

    /// The directories searched, in order, without duplicates.
    pub fn dirs(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = Vec::new();
        for d in self
            .plugin_paths
            .iter()
            .chain(&self.env_paths)
            .chain(self.exe_dir.iter())
        {
            let c = d.canonicalize().unwrap_or_else(|_| d.clone());
            if !out.contains(&c) {
                out.push(c);
            }
        }
        out
    }

    /// Loads every plugin in the dirs, then the explicit files. Missing `--plugin-path` dirs are
    /// an error; a missing env or exe dir is skipped. A library without an entry symbol in a
    /// searched dir is skipped (dirs may hold other libraries); an explicit file must be a plugin.
    pub fn load(&self) -> Result<PluginSet, LoadError> {
        for d in &self.plugin_paths {
            if d.is_file() {
                return Err(LoadError::NotADirectory(d.clone()));
            }
            if !d.is_dir() {
                return Err(LoadError::MissingDir(d.clone()));
            }
        }
        let mut set = PluginSet::default();
        let mut seen: Vec<PathBuf> = Vec::new();
        for dir in self.dirs() {
            let Ok(rd) = std::fs::read_dir(&dir) else {
                continue;
            };
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| is_library(p))
                .collect();
            files.sort();
            for f in files {
                let c = f.canonicalize().unwrap_or(f);
                if seen.contains(&c) {
                    continue;
                }
                seen.push(c.clone());
                match set.load_file(&c) {
                    Ok(()) | Err(LoadError::MissingSymbol { .. }) => {}
                    Err(e) => return Err(e),
                }
            }
        }
        for f in &self.files {
            let c = f.canonicalize().unwrap_or_else(|_| f.clone());
            if !seen.contains(&c) {
                seen.push(c);
                // The path as given, so that errors name what the user wrote.
                set.load_file(f)?;
            }
        }
        Ok(set)
    }
}

/// Whether a file in a searched directory is a plugin candidate: the platform's library naming
/// rule, `lib<name>.so` on Linux (`<name>.dll` on Windows), not hidden. Other files, including
/// versioned `libfoo.so.1` and `foo.so`, are ignored there; an explicit file is loaded whatever
/// its name.
pub fn is_library(p: &Path) -> bool {
    let Some(name) = p.file_name().and_then(|n| n.to_str()) else {
        return false;
    };
    let suffix = std::env::consts::DLL_SUFFIX;
    let Some(stem) = name
        .strip_prefix(std::env::consts::DLL_PREFIX)
        .and_then(|n| n.strip_suffix(suffix))
    else {
        return false;
    };
    !stem.is_empty() && !name.starts_with('.') && p.is_file()
}

/// A library opened by this process, and its table once its entry point returned one.
struct Opened {
    lib: &'static libloading::Library,
    table: Option<&'static BtPluginTable>,
}

// SAFETY: the table is immutable static data in a never-unloaded library (see the module docs);
// the cache only hands it out, it never writes through it.
unsafe impl Send for Opened {}

/// Every library this process opened, by canonical path.
fn opened() -> std::sync::MutexGuard<'static, HashMap<PathBuf, Opened>> {
    static CACHE: OnceLock<Mutex<HashMap<PathBuf, Opened>>> = OnceLock::new();
    CACHE
        .get_or_init(Default::default)
        .lock()
        // The map stays consistent whatever panicked while it was held: entries are inserted whole.
        .unwrap_or_else(|e| e.into_inner())
}

/// An error and its sources, `: `-separated: libloading's "dlopen failed" carries dlerror's text
/// ("invalid ELF header", "file too short") only in its source.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        let t = s.to_string();
        if !msg.contains(&t) {
            msg.push_str(": ");
            msg.push_str(&t);
        }
        src = s.source();
    }
    msg
}

/// The crate name a library file was built from: `libprimitive_approach.so` → `primitive_approach`.
pub fn crate_name_of(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = stem
        .strip_prefix(std::env::consts::DLL_PREFIX)
        .unwrap_or(&stem);
    stem.replace('-', "_")
}

fn str_of(s: &BtStr) -> Result<String, String> {
    if s.ptr.is_null() && s.len > 0 {
        return Err("null string with a length".into());
    }
    if s.ptr.is_null() {
        return Ok(String::new());
    }
    // SAFETY: the table's strings live in the never-unloaded library.
    let bytes = unsafe { std::slice::from_raw_parts(s.ptr, s.len) };
    String::from_utf8(bytes.to_vec()).map_err(|_| "a string is not UTF-8".into())
}

impl PluginSet {
    /// Loads one library file (any path: this is the explicit API). A file this process already
    /// loaded (same canonical path) is not opened again: its cached table is reused.
    pub fn load_file(&mut self, path: &Path) -> Result<(), LoadError> {
        let failed = |message: String| LoadError::LoadFailed {
            path: path.to_path_buf(),
            message,
        };
        match std::fs::metadata(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(LoadError::MissingFile(path.to_path_buf()));
            }
            Err(e) => return Err(failed(e.to_string())),
            Ok(m) if m.is_dir() => return Err(LoadError::IsDirectory(path.to_path_buf())),
            Ok(m) if !m.is_file() => return Err(failed("not a regular file".into())),
            Ok(_) => {}
        }
        let canonical = path.canonicalize().map_err(|e| failed(e.to_string()))?;
        let table = {
            // Held across dlopen and the entry call, so that two threads loading one file open
            // it once.
            let mut cache = opened();
            if let Some(t) = cache.get(&canonical).and_then(|o| o.table) {
                t
            } else {
                let lib = match cache.get(&canonical) {
                    Some(o) => o.lib,
                    None => {
                        // SAFETY: loading a library runs its initialisers; loading plugins is the
                        // point, and only files from the search path or named explicitly are loaded.
                        let lib = unsafe { libloading::Library::new(&canonical) }
                            .map_err(|e| failed(error_chain(&e)))?;
                        // Never unloaded; see the module docs.
                        let lib: &'static libloading::Library = Box::leak(Box::new(lib));
                        cache.insert(canonical.clone(), Opened { lib, table: None });
                        lib
                    }
                };
                let t = Self::call_entry(lib, path)?;
                if let Some(o) = cache.get_mut(&canonical) {
                    o.table = Some(t);
                }
                t
            }
        };
        self.add_table(table, path.to_path_buf())
    }

    /// Finds the entry symbol in `lib` and calls it.
    fn call_entry(
        lib: &'static libloading::Library,
        path: &Path,
    ) -> Result<&'static BtPluginTable, LoadError> {
        let krate = crate_name_of(path);
        // This ABI first, then v1 (whose plugins load without constraints).
        let tried = vec![
            entry_symbol_for(ABI_VERSION, &krate),
            entry_symbol_for(ABI_VERSION, ""),
            entry_symbol_for(ABI_VERSION_V1, &krate),
            entry_symbol_for(ABI_VERSION_V1, ""),
        ];
        let mut entry = None;
        let mut version = ABI_VERSION;
        for (k, name) in tried.iter().enumerate() {
            // SAFETY: the symbol's type is the ABI's entry signature by the naming contract;
            // read as an `Option` so that a null symbol (a weak, undefined one) is `None`.
            if let Ok(sym) = unsafe { lib.get::<Option<BtPluginEntry>>(name.as_bytes()) } {
                match *sym {
                    Some(f) => {
                        entry = Some(f);
                        version = if k < 2 { ABI_VERSION } else { ABI_VERSION_V1 };
                        break;
                    }
                    None => {
                        return Err(LoadError::LoadFailed {
                            path: path.to_path_buf(),
                            message: format!("its entry symbol `{name}` is null"),
                        });
                    }
                }
            }
        }
        let Some(entry) = entry else {
            for v in (0..=9).filter(|v| *v != ABI_VERSION && *v != ABI_VERSION_V1) {
                for name in [entry_symbol_for(v, &krate), entry_symbol_for(v, "")] {
                    // SAFETY: only probing for presence; never called.
                    if unsafe { lib.get::<*const u8>(name.as_bytes()) }.is_ok() {
                        return Err(LoadError::MisversionedSymbol {
                            path: path.to_path_buf(),
                            symbol: name,
                            found: v,
                            expected: ABI_VERSION,
                        });
                    }
                }
            }
            return Err(LoadError::MissingSymbol {
                path: path.to_path_buf(),
                tried,
            });
        };
        // SAFETY: calling an entry point of ABI `version`; it catches its own panics.
        let table = unsafe { entry() };
        if table.is_null() {
            return Err(LoadError::EntryFailed {
                path: path.to_path_buf(),
            });
        }
        if !table.is_aligned() {
            return Err(LoadError::BadManifest {
                path: path.to_path_buf(),
                primitive: None,
                message: "the plugin table is misaligned".into(),
            });
        }
        // The header first, by raw reads: a table of another version may be shorter than ours.
        // SAFETY: non-null and aligned; every version's table starts with these two fields.
        // v1 and v2 tables have one layout; the symbol's version must match the table's.
        let (found, size) = unsafe { ((*table).abi_version, (*table).size) };
        if found != version || size != std::mem::size_of::<BtPluginTable>() {
            return Err(LoadError::AbiMismatch {
                path: path.to_path_buf(),
                found,
                size,
                expected: version,
            });
        }
        // SAFETY: non-null, aligned, of our size, and it points into the library's static.
        Ok(unsafe { &*table })
    }

    /// Adds an in-process plugin table (a primitive linked as an rlib).
    pub fn add_static(
        &mut self,
        table: &'static BtPluginTable,
        provider: &str,
    ) -> Result<(), LoadError> {
        self.add_table(table, PathBuf::from(format!("in-process:{provider}")))
    }

    fn add_table(&mut self, table: &'static BtPluginTable, path: PathBuf) -> Result<(), LoadError> {
        let abi = table.abi_version;
        if !(abi == ABI_VERSION || abi == ABI_VERSION_V1)
            || table.size != std::mem::size_of::<BtPluginTable>()
        {
            return Err(LoadError::AbiMismatch {
                path,
                found: table.abi_version,
                size: table.size,
                expected: ABI_VERSION,
            });
        }
        let bad = |primitive: Option<String>, message: String| LoadError::BadManifest {
            path: path.clone(),
            primitive,
            message,
        };
        if table.primitives.is_null() && table.primitives_len > 0 {
            return Err(bad(None, "null primitive list".into()));
        }
        if table.primitives_len > 0 && !table.primitives.is_aligned() {
            return Err(bad(None, "misaligned primitive list".into()));
        }
        let vts: &[LeafVTable] = if table.primitives_len == 0 {
            &[]
        } else {
            // SAFETY: checked non-null; the list lives in the library.
            unsafe { std::slice::from_raw_parts(table.primitives, table.primitives_len) }
        };
        let mut new = Vec::new();
        for (i, vt) in vts.iter().enumerate() {
            // Entry points first: a zero-filled C table should name the null entry, not its
            // (also empty) name.
            let fns = LeafFns::from_vtable(vt, abi).map_err(|entry| {
                let who = match str_of(&vt.manifest.name) {
                    Ok(n) if !n.is_empty() => n,
                    _ => format!("#{i}"),
                };
                bad(Some(who), format!("its `{entry}` entry point is null"))
            })?;
            let info = manifest_info(&vt.manifest, &path, abi).map_err(|(p, m)| bad(p, m))?;
            if let Some((first, _)) = self
                .entries
                .iter()
                .chain(new.iter())
                .find(|(i, _): &&(PrimitiveInfo, LeafFns)| i.name == info.name)
            {
                return Err(LoadError::DuplicatePrimitive {
                    name: info.name,
                    first: first.provider.clone(),
                    second: path,
                });
            }
            new.push((info, fns));
        }
        self.entries.extend(new);
        Ok(())
    }

    /// Every loaded primitive, for `--list-primitives`, sorted by name.
    pub fn list_primitives(&self) -> Vec<PrimitiveInfo> {
        let mut v: Vec<PrimitiveInfo> = self.entries.iter().map(|(i, _)| i.clone()).collect();
        v.sort_by(|a, b| a.name.cmp(&b.name));
        v
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Registers every primitive as a leaf kind; leaves reach devices through `cell` (if none,
    /// device calls fail with `NO_CELL`).
    pub fn register_into(
        &self,
        registry: &mut Registry,
        cell: Option<SharedCell>,
    ) -> Result<(), LoadError> {
        for (info, vt) in &self.entries {
            let decl = leaf_decl(info);
            let ports = info.ports.iter().map(|p| (p.name.clone(), p.ty)).collect();
            let factory = PluginFactory::new(
                *vt,
                cell.clone(),
                info.provider.display().to_string(),
                ports,
            );
            registry
                .register_leaf(decl, Arc::new(factory))
                .map_err(|source| LoadError::Register {
                    name: info.name.clone(),
                    path: info.provider.clone(),
                    source,
                })?;
        }
        Ok(())
    }
}

/// A manifest as bt-core's leaf declaration.
pub fn leaf_decl(info: &PrimitiveInfo) -> LeafKindDecl {
    let ports = info
        .ports
        .iter()
        .map(|p| {
            let mut spec = PortSpec {
                name: p.name.clone(),
                ty: port_type(p.ty),
                direction: p.direction,
                default: PortDefault::Required,
                doc: p.doc.clone(),
                literal_only: false,
                constraints: p.constraints.clone(),
            };
            spec.default = match &p.default {
                bt_plugin_api::PortDefault::Required => PortDefault::Required,
                bt_plugin_api::PortDefault::Optional => PortDefault::Optional,
                bt_plugin_api::PortDefault::Key(k) => PortDefault::Key(k.clone()),
                bt_plugin_api::PortDefault::Value(v) => match port_to_value(v) {
                    Some(val) => PortDefault::Literal(val.to_literal()),
                    None => PortDefault::Required,
                },
            };
            spec
        })
        .collect();
    LeafKindDecl {
        name: info.name.clone(),
        category: info.category,
        ports,
        doc: info.doc.clone(),
        meta: KindMeta {
            taxonomy: info.taxonomy.clone(),
            control_mode: info.control_mode.map(str::to_string),
            provider: info.provider.display().to_string(),
        },
    }
}

/// A manifest's port constraints as bt-core's, checked: known check bits (an unknown metadata
/// bit, from a newer SDK, is ignored), no NaN bound, UTF-8 strings, and only constraints that
/// apply to the port's type.
fn constraints_of(c: &BtPortConstraints, ty: PortType) -> Result<PortConstraints, String> {
    use BtConstraintFlags as F;
    let known = F::ALL.iter().fold(0, |a, (_, f)| a | f.0);
    let unknown = c.flags.0 & !known & !F::METADATA.0;
    if unknown != 0 {
        return Err(format!("unknown constraint flags {unknown:#x}"));
    }
    let bound = |has: F, exclusive: F, value: f64| {
        c.flags.has(has).then_some(Bound {
            value,
            exclusive: c.flags.has(exclusive),
        })
    };
    let mut out = PortConstraints {
        min: bound(F::MIN, F::MIN_EXCLUSIVE, c.min),
        max: bound(F::MAX, F::MAX_EXCLUSIVE, c.max),
        one_of: Vec::new(),
        non_zero: c.flags.has(F::NON_ZERO),
        unit: c.flags.has(F::UNIT),
        names_arm: c.flags.has(F::NAMES_ARM),
    };
    if c.one_of_len > 0 {
        if c.one_of.is_null() {
            return Err("null `one_of` list".into());
        }
        if !c.one_of.is_aligned() {
            return Err("misaligned `one_of` list".into());
        }
        // SAFETY: checked non-null and aligned; lives in the library.
        let list = unsafe { std::slice::from_raw_parts(c.one_of, c.one_of_len) };
        for s in list {
            out.one_of.push(str_of(s)?);
        }
    }
    out.applies_to(port_type(ty))?;
    Ok(out)
}

fn manifest_info(
    m: &BtManifest,
    path: &Path,
    abi: u32,
) -> Result<PrimitiveInfo, (Option<String>, String)> {
    let name = str_of(&m.name).map_err(|e| (None, e))?;
    let err = |msg: String| (Some(name.clone()), msg);
    if name.is_empty() {
        return Err((None, "a primitive has an empty name".into()));
    }
    let doc = str_of(&m.doc).map_err(err)?;
    let taxonomy = if m.taxonomy_len == 0 {
        Vec::new()
    } else if m.taxonomy.is_null() {
        return Err(err("null taxonomy list".into()));
    } else if !m.taxonomy.is_aligned() {
        return Err(err("misaligned taxonomy list".into()));
    } else {
        // SAFETY: checked non-null; lives in the library.
        unsafe { std::slice::from_raw_parts(m.taxonomy, m.taxonomy_len) }.to_vec()
    };
    let control_mode = match m.control_mode {
        BtControlMode::NONE => None,
        BtControlMode::POSITION => Some("position"),
        BtControlMode::COMPLIANT => Some("compliant"),
        BtControlMode::IMPEDANCE => Some("impedance"),
        other => return Err(err(format!("unknown control mode code {}", other.0))),
    };
    let category = match m.category {
        BtCategory::ACTION => NodeCategory::Action,
        BtCategory::CONDITION => NodeCategory::Condition,
        other => return Err(err(format!("unknown category code {}", other.0))),
    };
    let decls: Vec<BtPortDecl> = if m.ports_len == 0 {
        Vec::new()
    } else if m.ports.is_null() {
        return Err(err("null port list".into()));
    } else if !m.ports.is_aligned() {
        return Err(err("misaligned port list".into()));
    } else if abi == ABI_VERSION_V1 {
        // A v1 plugin's ports are the shorter v1 declarations (same alignment).
        let v1 = m.ports.cast::<BtPortDeclV1>();
        // SAFETY: checked non-null and aligned; lives in the library, laid out as v1.
        let v1 = unsafe { std::slice::from_raw_parts(v1, m.ports_len) };
        v1.iter().map(|d| BtPortDecl::from(*d)).collect()
    } else {
        // SAFETY: checked non-null; lives in the library.
        unsafe { std::slice::from_raw_parts(m.ports, m.ports_len) }.to_vec()
    };
    let mut ports: Vec<PortInfo> = Vec::new();
    for d in &decls {
        let pname = str_of(&d.name).map_err(err)?;
        let perr = |msg: String| err(format!("port `{pname}`: {msg}"));
        if pname.is_empty() {
            return Err(err("a port has an empty name".into()));
        }
        if ports.iter().any(|p| p.name == pname) {
            return Err(perr("declared twice".into()));
        }
        let ty = match d.ty {
            BtPortType::BOOL => PortType::Bool,
            BtPortType::INT => PortType::Int,
            BtPortType::FLOAT => PortType::Float,
            BtPortType::STRING => PortType::String,
            BtPortType::VEC3 => PortType::Vec3,
            BtPortType::POSE => PortType::Pose,
            BtPortType::WRENCH => PortType::Wrench,
            other => return Err(perr(format!("unknown type code {}", other.0))),
        };
        let direction = match d.direction {
            BtDirection::INPUT => PortDirection::Input,
            BtDirection::OUTPUT => PortDirection::Output,
            BtDirection::INOUT => PortDirection::InOut,
            other => return Err(perr(format!("unknown direction code {}", other.0))),
        };
        let default = match d.default_kind {
            BtDefaultKind::REQUIRED => bt_plugin_api::PortDefault::Required,
            BtDefaultKind::OPTIONAL => bt_plugin_api::PortDefault::Optional,
            BtDefaultKind::KEY => {
                bt_plugin_api::PortDefault::Key(str_of(&d.default_key).map_err(perr)?)
            }
            BtDefaultKind::VALUE => {
                if d.default_value.tag == BtValueTag::STRING {
                    str_of(&d.default_value.s).map_err(perr)?;
                }
                // SAFETY: the string (checked above) lives in the library.
                let v = unsafe { PortValue::from_bt(&d.default_value) }
                    .ok_or_else(|| perr("unknown default value tag".into()))?;
                let v = match (ty, v) {
                    (PortType::Float, PortValue::Int(i)) => PortValue::Float(i as f64),
                    (_, v) => v,
                };
                if v.port_type() != ty {
                    return Err(perr(format!(
                        "default is a {}, but the port is a {}",
                        v.port_type().name(),
                        ty.name()
                    )));
                }
                bt_plugin_api::PortDefault::Value(v)
            }
            other => return Err(perr(format!("unknown default kind {}", other.0))),
        };
        let constraints = constraints_of(&d.constraints, ty).map_err(perr)?;
        ports.push(PortInfo {
            name: pname.clone(),
            ty,
            direction,
            default,
            doc: str_of(&d.doc).map_err(perr)?,
            constraints,
        });
    }
    Ok(PrimitiveInfo {
        name,
        doc,
        taxonomy,
        control_mode,
        category,
        ports,
        provider: path.to_path_buf(),
        abi_version: abi,
    })
}
