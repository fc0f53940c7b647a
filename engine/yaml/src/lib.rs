//! YAML tree files: serde types, located diagnostics, subtree includes, and schema generation.
//!
//! A node is written `Kind: {name: ..., <port>: ..., children: [...]}` or just `Kind`.
//! Every error names file:line:col and the node path, and says what would be valid.

pub mod diag;
pub mod dot;
pub mod format;
pub mod load;
mod locate;
pub mod schema;
mod text;
pub mod write;

pub use diag::{Diagnostic, Severity, cap, render};
pub use load::{
    Loaded, SourceFile, SourceMap, build_each, build_located, literal, literal_from_str, load_file,
    load_file_with_main, load_str, parse_library, read_library, validate_file,
};
pub use locate::{Seg, locate};
pub use text::{MAX_TREE_DEPTH, ReadError, read_text};
pub use write::library_to_yaml;
