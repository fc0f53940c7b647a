//! Tree files in either format: YAML (ours) or BehaviorTree.CPP v4 XML, chosen by the file's
//! extension (`.xml`; anything else is YAML), and `--export` from one to the other.

use crate::Cli;
use anyhow::Context;
use bt_core::{Registry, Tree, TreeLibrary};
use bt_yaml::Diagnostic;
use clap::ValueEnum;
use std::path::Path;
use std::process::ExitCode;

/// The formats `--export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// This engine's tree files (docs/authoring-trees.md).
    Yaml,
    /// BehaviorTree.CPP v4 XML, with a TreeNodesModel of our kinds for BT.CPP and Groot2.
    Xml,
}

impl Format {
    /// The format of a tree file, by its extension.
    pub fn of(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("xml") => Format::Xml,
            _ => Format::Yaml,
        }
    }
}

/// A loaded, built tree, whichever format it came from.
pub struct Loaded {
    pub tree: Tree,
    pub library: TreeLibrary,
    pub warnings: Vec<Diagnostic>,
}

/// Loads and builds a tree file; `main` replaces the file's main tree.
pub fn load(
    path: &Path,
    registry: &Registry,
    main: Option<&str>,
) -> Result<Loaded, Vec<Diagnostic>> {
    Ok(match Format::of(path) {
        Format::Yaml => {
            let l = bt_yaml::load_file_with_main(path, registry, main)?;
            Loaded {
                tree: l.tree,
                library: l.library,
                warnings: l.warnings,
            }
        }
        Format::Xml => {
            let l = bt_xml::load_file_with_main(path, registry, main)?;
            Loaded {
                tree: l.tree,
                library: l.library,
                warnings: l.warnings,
            }
        }
    })
}

/// Checks every tree of a file (see `--validate`): the trees built, with their node counts.
pub fn validate(path: &Path, registry: &Registry) -> Result<Vec<(String, usize)>, Vec<Diagnostic>> {
    match Format::of(path) {
        Format::Yaml => bt_yaml::validate_file(path, registry),
        Format::Xml => bt_xml::validate_file(path, registry),
    }
}

/// `--export FORMAT TREE -o FILE`: the file's trees (its includes inlined) in the other format
/// (or the same). The file must validate first; `--main` sets the main tree written.
pub fn export(cli: &Cli, path: &Path, to: Format, registry: &Registry) -> anyhow::Result<ExitCode> {
    let output = cli.output.as_ref().context("--export needs -o FILE")?;
    let checked = match &cli.main {
        Some(m) => load(path, registry, Some(m)).map(|_| ()),
        None => validate(path, registry).map(|_| ()),
    };
    let library = checked.and_then(|()| match Format::of(path) {
        Format::Yaml => bt_yaml::read_library(path, registry),
        Format::Xml => bt_xml::read_library(path, registry),
    });
    let mut library = match library {
        Ok(l) => l,
        Err(diags) => {
            eprint!("{}", bt_yaml::render(&diags));
            return Ok(ExitCode::from(2));
        }
    };
    if let Some(m) = &cli.main {
        library.main = m.clone();
    }
    let origin = format!(
        "Exported by bt-run from {}, with every tree it uses.",
        path.display()
    );
    let text = match to {
        Format::Yaml => bt_yaml::library_to_yaml(&library, registry, &origin),
        Format::Xml => match bt_xml::library_to_xml(&library, registry, &origin) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: {}: cannot write it as XML: {e}", path.display());
                return Ok(ExitCode::from(2));
            }
        },
    };
    if output.as_os_str() == "-" {
        outp!("{text}");
    } else {
        std::fs::write(output, text)
            .with_context(|| format!("cannot write {}", output.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
