//! The node kinds `bt-run` knows: the built-ins, the standard primitives linked into the binary,
//! and plugin libraries found on the search path.
//!
//! The standard primitives are linked in through the same C ABI adapter as a dlopen'd plugin
//! (`PluginSet::add_static`), so `cargo run -p bt-run` works from a fresh clone. Precedence:
//! 1. libraries asked for (`--plugin-path`, `BT_PLUGIN_PATH`, `--plugin`): one that provides a
//!    primitive of a standard name replaces the linked-in one (so an integrator can ship a fixed
//!    `Insert` without rebuilding `bt-run`); two of them with one name are an error naming both;
//! 2. the linked-in standard primitives;
//! 3. libraries beside the `bt-run` executable, for primitives not already known. They never
//!    replace a linked-in one: in a cargo target directory those files may be stale builds.

use crate::Cli;
use anyhow::Context;
use bt_core::Registry;
use bt_host::{LoadError, PluginSearch, PluginSet, SharedCell, is_library};

/// Loads plugins and returns the registry (with every kind) and the plugin set.
pub fn registry(cli: &Cli, cell: Option<SharedCell>) -> anyhow::Result<(Registry, PluginSet)> {
    let mut search = if cli.no_plugin_discovery {
        PluginSearch::only(&cli.plugin_path)
    } else {
        PluginSearch::standard(&cli.plugin_path)
    };
    let exe_dir = search.exe_dir.take();
    for f in &cli.plugin {
        search = search.file(f);
    }
    let mut set = search.load().map_err(explain)?;
    if !cli.no_standard_primitives {
        for (table, name) in primitives_standard::tables() {
            match set.add_static(table, name) {
                // A library the user asked for already provides it: that one wins.
                Ok(()) | Err(LoadError::DuplicatePrimitive { .. }) => {}
                Err(e) => return Err(explain(e)),
            }
        }
    }
    if let Some(dir) = exe_dir {
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .map(|rd| {
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| is_library(p))
                    .collect()
            })
            .unwrap_or_default();
        files.sort();
        for f in files {
            match set.load_file(&f) {
                Ok(()) | Err(LoadError::MissingSymbol { .. }) => {}
                Err(LoadError::DuplicatePrimitive { name, .. }) => {
                    tracing::debug!(
                        "{}: `{name}` is already loaded; this copy is not used",
                        f.display()
                    );
                }
                Err(e) => return Err(explain(e)),
            }
        }
    }
    let mut registry = Registry::with_builtins();
    set.register_into(&mut registry, cell)
        .map_err(explain)
        .context("registering primitives")?;
    Ok((registry, set))
}

fn explain(e: LoadError) -> anyhow::Error {
    anyhow::anyhow!("{e}").context(
        "loading plugins (search: --plugin-path, BT_PLUGIN_PATH, then the bt-run directory)",
    )
}

pub fn print_primitives(set: &PluginSet) {
    let list = set.list_primitives();
    if list.is_empty() {
        out!("no primitives loaded");
        return;
    }
    for p in list {
        let nums: Vec<String> = p.taxonomy.iter().map(u32::to_string).collect();
        out!(
            "{}  taxonomy {}  {} mode  ({})",
            p.name,
            if nums.is_empty() {
                "-".into()
            } else {
                nums.join(",")
            },
            p.control_mode.unwrap_or("-"),
            p.provider.display()
        );
        if !p.doc.is_empty() {
            out!("    {}", p.doc);
        }
        for port in &p.ports {
            // What the port accepts beyond its type: the same constraints the loader checks.
            let accepts = port.constraints.describe();
            out!(
                "    {:<18} {:<6} {:<8} {:<22} {}{}",
                port.name,
                format!("{:?}", port.direction).to_lowercase(),
                format!("{:?}", port.ty).to_lowercase(),
                bt_host::PrimitiveInfo::default_text(port),
                port.doc,
                if accepts.is_empty() {
                    String::new()
                } else {
                    format!(" [{accepts}]")
                }
            );
        }
    }
}
