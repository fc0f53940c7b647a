//! BehaviorTree.CPP v4 XML tree files: read them into the same tree definitions as the YAML
//! front end (`bt_core::TreeLibrary`), with the same located diagnostics, and write them.
//!
//! BT.CPP's built-ins map to ours by name (our registry uses BT.CPP's node and port names);
//! SubTree's `ID` and `_autoremap` become the `tree` and `autoremap` fields, `_skipIf` and the
//! other preconditions become guards and `_onSuccess` and the other post-conditions hooks, in
//! the one script language (in XML a bare name is an entry, as BT.CPP reads it: [`scripts`]),
//! `_description` the description. A BT.CPP node this engine does not have is a located error
//! that names the nearest thing it does have ([`btcpp`]).

pub mod btcpp;
mod read;
pub mod scripts;
mod source;
mod typing;
mod write;

pub use read::{Loaded, load_file, load_file_with_main, load_str, read_library, validate_file};
pub use source::{XmlFile, XmlSources};
pub use typing::{literal_from_text, text_from_literal};
pub use write::library_to_xml;
