//! Loading BehaviorTree.CPP v4 XML: parse with roxmltree, follow `<include>`s, turn elements
//! into the same `NodeDef`s the YAML loader makes, type port text by port type, build, and
//! locate every error at its element or attribute.

use crate::btcpp;
use crate::source::{Field, XmlSources};
use crate::typing;
use bt_core::{
    Literal, NodeDef, PortDefault, PortDirection, PortSpec, Registry, SourceRef, Tree, TreeDef,
    TreeLibrary, Value, ValueType, did_you_mean,
};
use bt_yaml::{
    Diagnostic, MAX_TREE_DEPTH, ReadError, Severity, build_each, build_located, cap, read_text,
};
use roxmltree::{Document, Node, ParsingOptions};
use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A loaded, built tree, and the warnings found on the way.
#[derive(Debug)]
pub struct Loaded {
    pub tree: Tree,
    pub library: TreeLibrary,
    pub sources: XmlSources,
    pub warnings: Vec<Diagnostic>,
}

/// Loads an XML tree file (and its includes) and builds its main tree.
pub fn load_file(path: &Path, registry: &Registry) -> Result<Loaded, Vec<Diagnostic>> {
    load_file_with_main(path, registry, None)
}

/// [`load_file`], building the tree named `main` instead of `main_tree_to_execute`.
pub fn load_file_with_main(
    path: &Path,
    registry: &Registry,
    main: Option<&str>,
) -> Result<Loaded, Vec<Diagnostic>> {
    let mut r = Reader::new(registry);
    r.read_root_file(path);
    r.finish_main(main, true);
    r.build()
}

/// Loads a tree from XML text; `name` is used in diagnostics, includes resolve against `.`.
pub fn load_str(text: &str, name: &str, registry: &Registry) -> Result<Loaded, Vec<Diagnostic>> {
    let mut r = Reader::new(registry);
    r.read_source(
        text.to_string(),
        name,
        PathBuf::from(name),
        Path::new("."),
        None,
    );
    r.finish_main(None, true);
    r.build()
}

/// Checks a file: its main tree, and every tree the file itself defines. Returns each tree
/// built, with its node count.
pub fn validate_file(
    path: &Path,
    registry: &Registry,
) -> Result<Vec<(String, usize)>, Vec<Diagnostic>> {
    let mut r = Reader::new(registry);
    r.read_root_file(path);
    r.finish_main(None, false);
    if r.has_errors() {
        return Err(cap(r.diags));
    }
    let file0 = r.sources.files.first().map(|f| f.path.clone());
    let mut names: Vec<String> = (!r.library.main.is_empty())
        .then(|| r.library.main.clone())
        .into_iter()
        .collect();
    for t in &r.library.trees {
        if r.sources.file_of(t.source) == file0 && !names.contains(&t.name) {
            names.push(t.name.clone());
        }
    }
    build_each(registry, &r.library, names, |e| {
        r.sources.build_diagnostic(e, Severity::Error)
    })
}

/// Reads an XML file and its includes into definitions without building, to convert them: the
/// main tree is `main_tree_to_execute`, or the file's only tree, or none (empty).
pub fn read_library(path: &Path, registry: &Registry) -> Result<TreeLibrary, Vec<Diagnostic>> {
    let mut r = Reader::new(registry);
    r.read_root_file(path);
    r.finish_main(None, false);
    if r.has_errors() {
        return Err(cap(r.diags));
    }
    Ok(r.library)
}

/// A `<SubTree ID>` of a `<TreeNodesModel>`: a tree's declared ports.
struct Model {
    tree: String,
    ports: Vec<PortSpec>,
    at: SourceRef,
}

struct Reader<'r> {
    registry: &'r Registry,
    sources: XmlSources,
    library: TreeLibrary,
    diags: Vec<Diagnostic>,
    /// Every file read, by canonical path: a file included twice is read once.
    seen: HashSet<PathBuf>,
    /// The chain of files being read, for include cycles.
    stack: Vec<PathBuf>,
    /// Where each tree was first defined, for duplicate reports.
    tree_sources: HashMap<String, SourceRef>,
    models: Vec<Model>,
    /// The root file's `main_tree_to_execute`, and where it is written.
    declared_main: Option<(String, SourceRef)>,
    /// The root `<root>` element, for file-level errors.
    root_at: Option<SourceRef>,
    unnamed_trees: usize,
}

impl<'r> Reader<'r> {
    fn new(registry: &'r Registry) -> Self {
        Self {
            registry,
            sources: XmlSources::default(),
            library: TreeLibrary::default(),
            diags: Vec::new(),
            seen: HashSet::new(),
            stack: Vec::new(),
            tree_sources: HashMap::new(),
            models: Vec::new(),
            declared_main: None,
            root_at: None,
            unnamed_trees: 0,
        }
    }

    /// A script as the core reads it: BT.CPP's bare names are entries unless they are enums
    /// (`scripts::from_btcpp`); the last field (the script's) keeps where braces went in.
    fn script_text(&self, text: &str, fields: &mut [Field]) -> String {
        let is_enum = |n: &str| {
            self.registry.enums().contains_key(n) || self.library.enums.iter().any(|(e, _)| e == n)
        };
        let (out, inserted) = crate::scripts::from_btcpp(text, &is_enum);
        if let Some(f) = fields.last_mut() {
            f.inserted = inserted;
        }
        out
    }

    /// Our writer's comment of script enums (`<!-- script enums (...): A = 0, B = 1 -->`):
    /// BT.CPP has no XML form for them, and a bare enum name must not read as an entry.
    fn enum_comment(&mut self, text: &str) {
        let Some(list) = text.trim().strip_prefix(ENUM_COMMENT) else {
            return;
        };
        for item in list.split(',') {
            let Some((name, value)) = item.split_once('=') else {
                continue;
            };
            let (name, Ok(value)) = (name.trim(), value.trim().parse::<i64>()) else {
                continue;
            };
            if bt_core::registry::is_enum_name(name)
                && !self.library.enums.iter().any(|(n, _)| n == name)
            {
                self.library.enums.push((name.to_string(), value));
            }
        }
    }

    fn has_errors(&self) -> bool {
        self.diags.iter().any(Diagnostic::is_error)
    }

    fn read_root_file(&mut self, path: &Path) {
        let display = path.display().to_string();
        match read_text(path) {
            Ok(text) => {
                let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
                let key = path.canonicalize().unwrap_or(path.to_path_buf());
                self.read_source(text, &display, key, &dir, None);
            }
            Err(ReadError::Io(e)) => self.diags.push(Diagnostic::error(
                format!("cannot read tree file: {e}"),
                &display,
            )),
            Err(ReadError::Text(d)) => self.diags.push((*d).in_file(&display)),
        }
    }

    fn error(&mut self, file: usize, range: Range<usize>, message: String, help: Option<String>) {
        let d = self.sources.at_range(file, range, message).help(help);
        self.diags.push(d);
    }

    fn warn(&mut self, file: usize, range: Range<usize>, message: String, help: Option<String>) {
        let d = self
            .sources
            .at_range(file, range, message)
            .help(help)
            .warning();
        self.diags.push(d);
    }

    /// Reads one file: `<root>`, its includes, trees and models. `included_at` is the include
    /// element that named it.
    fn read_source(
        &mut self,
        mut text: String,
        display: &str,
        key: PathBuf,
        dir: &Path,
        included_at: Option<SourceRef>,
    ) {
        if text.starts_with('\u{feff}') {
            text.drain(..'\u{feff}'.len_utf8());
        }
        self.seen.insert(key.clone());
        self.stack.push(key.clone());
        let file = self.sources.add_file(display, key, text.clone());
        let options = ParsingOptions {
            allow_dtd: false,
            nodes_limit: 1_000_000,
            ..ParsingOptions::default()
        };
        match Document::parse_with_options(&text, options) {
            Ok(doc) => self.read_document(file, &doc, dir, included_at.is_none()),
            Err(e) => {
                let pos = e.pos();
                let message = e.to_string().replace(&format!(" at {pos}"), "");
                let d = Diagnostic::error(format!("malformed XML: {message}"), display)
                    .at(&text, pos.row as usize, pos.col as usize)
                    .help(Some(
                        "a BT.CPP tree file is XML: <root BTCPP_format=\"4\"> holding \
                         <BehaviorTree ID=\"...\"> elements"
                            .into(),
                    ));
                self.diags.push(d);
            }
        }
        self.stack.pop();
    }

    fn read_document(&mut self, file: usize, doc: &Document, dir: &Path, is_root: bool) {
        let root = doc.root_element();
        let root_range = name_range(&self.sources.files[file].text, root);
        if root.tag_name().name() != "root" {
            self.error(
                file,
                root_range,
                format!(
                    "the document element is <{}>; a BT.CPP tree file starts with <root>",
                    root.tag_name().name()
                ),
                Some("write <root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">".into()),
            );
            return;
        }
        let root_src = self.sources.add(file, root_range.clone(), Vec::new());
        if is_root {
            self.root_at = Some(root_src);
        }
        match root.attribute_node("BTCPP_format") {
            None => self.warn(
                file,
                root_range.clone(),
                "<root> has no BTCPP_format; reading it as BT.CPP v4".into(),
                Some("add BTCPP_format=\"4\"".into()),
            ),
            Some(a) if a.value().trim() == "4" => {}
            Some(a) => self.error(
                file,
                a.range_value(),
                format!("BTCPP_format `{}` is not supported; only 4 is", a.value()),
                Some("BT.CPP v3 files: convert them with BT.CPP 4's migration notes (or Groot2) first".into()),
            ),
        }
        if is_root && let Some(a) = root.attribute_node("main_tree_to_execute") {
            let at = self.sources.add(
                file,
                a.range_value(),
                vec![Field {
                    name: "main".into(),
                    key: a.range_qname(),
                    value: a.range_value(),
                    inserted: Vec::new(),
                }],
            );
            self.declared_main = Some((a.value().to_string(), at));
        }
        for c in root.children().filter(Node::is_comment) {
            self.enum_comment(c.text().unwrap_or_default());
        }
        for el in root.children().filter(Node::is_element) {
            let range = name_range(&self.sources.files[file].text, el);
            match el.tag_name().name() {
                "include" => self.include(file, el, range, dir),
                "BehaviorTree" => self.tree(file, el, range),
                "TreeNodesModel" => self.models(file, el),
                other => {
                    let msg = format!("<{other}> is not expected in <root>");
                    let help = "a BT.CPP file holds <include path=\"...\"/>, <BehaviorTree ID=\"...\"> and <TreeNodesModel>";
                    self.error(file, range, msg, Some(help.into()));
                }
            }
        }
    }

    fn include(&mut self, file: usize, el: Node, range: Range<usize>, dir: &Path) {
        if let Some(a) = el.attribute_node("ros_pkg") {
            self.error(
                file,
                a.range_qname(),
                "<include ros_pkg> is not supported: there is no ROS package index here".into(),
                Some("give the path relative to this file".into()),
            );
            return;
        }
        let Some(a) = el.attribute_node("path") else {
            self.error(
                file,
                range,
                "<include> needs a `path` attribute".into(),
                Some("<include path=\"subtrees/grasp.xml\"/>, relative to this file".into()),
            );
            return;
        };
        let at = self.sources.add(file, a.range_value(), Vec::new());
        let p = dir.join(a.value());
        let key = p.canonicalize().unwrap_or(p.clone());
        if let Some(pos) = self.stack.iter().position(|k| *k == key) {
            let chain: Vec<String> = self.stack[pos..]
                .iter()
                .chain(std::iter::once(&key))
                .map(|k| {
                    self.sources
                        .files
                        .iter()
                        .find(|f| f.path == *k)
                        .map_or_else(|| k.display().to_string(), |f| f.display.clone())
                })
                .collect();
            let d = self
                .sources
                .located(
                    at,
                    None,
                    false,
                    format!("include cycle: {}", chain.join(" -> ")),
                )
                .help(Some(
                    "a file cannot include itself, directly or through others".into(),
                ));
            self.diags.push(d);
            return;
        }
        if self.seen.contains(&key) {
            return;
        }
        let display = p.display().to_string();
        match read_text(&p) {
            Ok(text) => {
                let idir = p.parent().unwrap_or(Path::new(".")).to_path_buf();
                self.read_source(text, &display, key, &idir, Some(at));
            }
            Err(ReadError::Text(d)) => self.diags.push((*d).in_file(&display)),
            Err(ReadError::Io(e)) => {
                let d = self
                    .sources
                    .located(
                        at,
                        None,
                        false,
                        format!("cannot read included file `{display}`: {e}"),
                    )
                    .help(Some(
                        "include paths are relative to the including file".into(),
                    ));
                self.diags.push(d);
            }
        }
    }

    fn tree(&mut self, file: usize, el: Node, range: Range<usize>) {
        let name = match el.attribute("ID") {
            Some(id) => id.to_string(),
            None => {
                let n = format!("BehaviorTree_{}", self.unnamed_trees);
                self.unnamed_trees += 1;
                n
            }
        };
        for a in el.attributes() {
            if !matches!(a.name(), "ID" | "_description" | "_fullpath") {
                self.warn(
                    file,
                    a.range_qname(),
                    format!("<BehaviorTree> attribute `{}` is ignored", a.name()),
                    None,
                );
            }
        }
        let id_range = el
            .attribute_node("ID")
            .map_or(range.clone(), |a| a.range_value());
        let src = self.sources.add(file, id_range, Vec::new());
        let roots: Vec<Node> = el.children().filter(Node::is_element).collect();
        let [root] = roots.as_slice() else {
            self.error(
                file,
                range,
                format!(
                    "<BehaviorTree ID=\"{name}\"> must hold exactly one root node, found {}",
                    roots.len()
                ),
                Some("wrap several nodes in a <Sequence>".into()),
            );
            return;
        };
        if let Some(first) = self.tree_sources.get(&name).copied() {
            let other = self.sources.located(first, None, false, String::new());
            let d = self
                .sources
                .located(src, None, false, format!("tree `{name}` is defined twice"))
                .help(Some(format!(
                    "it is also defined at {}; rename one",
                    other.location()
                )));
            self.diags.push(d);
            return;
        }
        self.tree_sources.insert(name.clone(), src);
        self.text_inside(file, el);
        if let Some(root) = self.node(file, *root, 1) {
            self.library.trees.push(TreeDef {
                name,
                ports: None,
                root,
                source: src,
            });
        }
    }

    /// Text between elements is not a node: BT.CPP ignores it, so a warning, not an error.
    fn text_inside(&mut self, file: usize, el: Node) {
        for t in el.children().filter(Node::is_text) {
            if t.text().is_some_and(|s| !s.trim().is_empty()) {
                let r = t.range();
                self.warn(
                    file,
                    r,
                    format!("text inside <{}> is ignored", el.tag_name().name()),
                    Some("nodes are elements, like <AlwaysSuccess/>".into()),
                );
            }
        }
    }

    /// Turns an element into a definition; `depth` counts nodes from the tree's root.
    fn node(&mut self, file: usize, el: Node, depth: usize) -> Option<NodeDef> {
        let text = &self.sources.files[file].text;
        let range = name_range(text, el);
        if depth > MAX_TREE_DEPTH {
            self.error(
                file,
                range,
                format!("the tree nests deeper than {MAX_TREE_DEPTH} nodes"),
                Some(
                    "move deep branches into trees of their own and use them with <SubTree ID=\"...\"/>"
                        .into(),
                ),
            );
            return None;
        }
        let tag = el.tag_name().name();
        let generic = matches!(tag, "Action" | "Condition" | "Control" | "Decorator");
        let (kind, kind_range) = if generic {
            match el.attribute_node("ID") {
                Some(a) => (a.value().to_string(), a.range_value()),
                None => {
                    self.error(
                        file,
                        range,
                        format!("<{tag}> needs an `ID`: the kind of the node"),
                        Some(format!("<{tag} ID=\"AlwaysSuccess\"/>, or write the kind as the element: <AlwaysSuccess/>")),
                    );
                    return None;
                }
            }
        } else {
            (tag.to_string(), range.clone())
        };
        // BT.CPP's SwitchN (N = 2..6, cases `case_1`..`case_N`) is our Switch with a list of
        // cases.
        let switch_cases = kind
            .strip_prefix("Switch")
            .and_then(|n| n.parse::<usize>().ok())
            .filter(|n| (2..=6).contains(n));
        let kind = if switch_cases.is_some() {
            "Switch".to_string()
        } else {
            kind
        };
        if let Some(m) = btcpp::missing_node(&kind) {
            self.error(
                file,
                kind_range,
                format!("BT.CPP node `{kind}` is {}", m.status),
                Some(format!("the nearest here: {}", m.nearest)),
            );
            return None;
        }
        let subtree = kind == "SubTree";
        if subtree && el.attribute("ID").is_none() {
            self.error(
                file,
                range.clone(),
                "<SubTree> needs an `ID`: the tree to instantiate".into(),
                Some("<SubTree ID=\"Grasp\" port=\"{key}\"/>".into()),
            );
        }
        let mut def = NodeDef::new(&kind);
        let mut fields = Vec::new();
        for a in el.attributes() {
            let name = a.name();
            let value = a.value();
            let (key, vrange) = (a.range_qname(), a.range_value());
            if a.namespace().is_some() {
                continue; // xsi:noNamespaceSchemaLocation and the like: about the file.
            }
            let mut field = |n: &str| {
                fields.push(Field {
                    name: n.to_string(),
                    key: key.clone(),
                    value: vrange.clone(),
                    inserted: Vec::new(),
                })
            };
            match name {
                "ID" if generic => {}
                "ID" if subtree => {
                    field("tree");
                    def.ports.push(("tree".into(), Literal::Str(value.into())));
                }
                "ID" => self.error(
                    file,
                    key,
                    format!("`ID` is not an attribute of <{tag}>"),
                    Some(format!(
                        "the element names the kind: <{tag}>; `ID` is for <SubTree ID> and the generic <Action ID>, <Condition ID>, <Control ID>, <Decorator ID>"
                    )),
                ),
                "name" => {
                    field("name");
                    if value.is_empty() || value.contains('/') {
                        self.error(
                            file,
                            vrange,
                            format!("node name `{value}` is not valid"),
                            Some("a name is non-empty and has no `/`".into()),
                        );
                    }
                    def.name = Some(value.to_string());
                }
                "_description" => {
                    field("description");
                    def.description = Some(value.to_string());
                }
                "_taxonomy" => {
                    field("taxonomy");
                    match parse_taxonomy(value) {
                        Some(t) => def.taxonomy = Some(t),
                        None => self.error(
                            file,
                            vrange,
                            format!("`_taxonomy` must be numbers separated by commas, found `{value}`"),
                            Some("the paper's primitive numbers: `_taxonomy=\"16\"`, `\"9,11\"`, or `\"\"` for none".into()),
                        ),
                    }
                }
                "_autoremap" if subtree => {
                    field("autoremap");
                    def.ports.push(("autoremap".into(), Literal::Str(value.into())));
                }
                "_autoremap" => self.error(
                    file,
                    key,
                    format!("`_autoremap` applies to <SubTree>, not <{tag}>"),
                    None,
                ),
                "_uid" | "_fullpath" => {} // BT.CPP's WriteTreeToXML metadata.
                "tree" | "autoremap" if subtree => self.error(
                    file,
                    key,
                    format!("a SubTree port cannot be called `{name}` here: the YAML form uses that field for the SubTree itself"),
                    Some(if name == "tree" { "the tree is `ID`".into() } else { "write `_autoremap`".into() }),
                ),
                _ => {
                    if let Some(g) = btcpp::guard_of(name) {
                        field(g.field());
                        match check_guard(value) {
                            Ok(()) => {
                                let text = self.script_text(value, &mut fields);
                                def.guards.push((g, text));
                            }
                            Err((message, help)) => self.error(
                                file,
                                vrange,
                                format!("`{name}`: {message}"),
                                Some(help),
                            ),
                        }
                    } else if let Some(xml) = yaml_field_in_xml(name) {
                        self.error(
                            file,
                            key,
                            format!("`{name}` is the YAML spelling; in XML it is {xml}"),
                            None,
                        );
                    } else if name.starts_with('_') {
                        self.warn(
                            file,
                            key,
                            format!("attribute `{name}` is ignored"),
                            Some("BT.CPP keeps other `_` attributes as metadata; so does this loader, by dropping them".into()),
                        );
                    } else {
                        field(name);
                        // A script means here what it means in BT.CPP, as a guard does.
                        if is_script_port(&def.kind, name)
                            && let Err((message, help)) = check_guard(value)
                        {
                            self.error(file, vrange, format!("`{name}`: {message}"), Some(help));
                            continue;
                        }
                        if is_script_port(&def.kind, name) {
                            let text = self.script_text(value, &mut fields);
                            def.ports.push((name.to_string(), Literal::Str(text)));
                            continue;
                        }
                        // BT.CPP writes statuses in capitals (`FAILURE`); ours are lower case.
                        let value = if btcpp::is_status_port(&def.kind, name) {
                            value.to_ascii_lowercase()
                        } else {
                            value.to_string()
                        };
                        def.ports.push((name.to_string(), Literal::Str(value)));
                    }
                }
            }
        }
        if let Some(n) = switch_cases {
            let mut cases: Vec<Option<String>> = vec![None; n];
            def.ports.retain(|(name, value)| {
                match name
                    .strip_prefix("case_")
                    .and_then(|k| k.parse::<usize>().ok())
                {
                    Some(k) if (1..=n).contains(&k) => {
                        if let Literal::Str(text) = value {
                            cases[k - 1] = Some(text.clone());
                        }
                        false
                    }
                    _ => true,
                }
            });
            if let Some(k) = cases.iter().position(Option::is_none) {
                self.error(
                    file,
                    range.clone(),
                    format!("<{tag}> needs `case_1` to `case_{n}`; `case_{}` is missing", k + 1),
                    Some(format!(
                        "<{tag} variable=\"{{mode}}\" case_1=\"a\" ...>, with {} children: one per case, then the default",
                        n + 1
                    )),
                );
            }
            // Typed as written when they agree (`1`, `2`: ints), else all strings: our Switch
            // takes cases of one type, and BT.CPP compares them as text anyway.
            let texts: Vec<String> = cases.into_iter().flatten().collect();
            let typed: Vec<Literal> = texts
                .iter()
                .map(|t| typing::literal_from_text(t, None))
                .collect();
            let one_type = typed
                .windows(2)
                .all(|w| std::mem::discriminant(&w[0]) == std::mem::discriminant(&w[1]));
            let list = if one_type {
                typed
            } else {
                texts.into_iter().map(Literal::Str).collect()
            };
            fields.push(Field {
                name: "cases".into(),
                key: range.clone(),
                value: range.clone(),
                inserted: Vec::new(),
            });
            def.ports.push(("cases".into(), Literal::List(list)));
        }
        self.text_inside(file, el);
        for c in el.children().filter(Node::is_element) {
            if let Some(child) = self.node(file, c, depth + 1) {
                def.children.push(child);
            }
        }
        def.source = self.sources.add(file, range, fields);
        Some(def)
    }

    fn models(&mut self, file: usize, el: Node) {
        for m in el.children().filter(Node::is_element) {
            let range = name_range(&self.sources.files[file].text, m);
            match m.tag_name().name() {
                "SubTree" => {
                    let Some(id) = m.attribute("ID") else {
                        self.error(
                            file,
                            range,
                            "a <SubTree> model needs an `ID`: the tree it describes".into(),
                            None,
                        );
                        continue;
                    };
                    let at = self.sources.add(file, range, Vec::new());
                    let ports = self.model_ports(file, m);
                    if let Some(prev) = self.models.iter().find(|x| x.tree == id) {
                        let other = self.sources.located(prev.at, None, false, String::new());
                        let d = self
                            .sources
                            .located(
                                at,
                                None,
                                false,
                                format!("the model of SubTree `{id}` is written twice"),
                            )
                            .help(Some(format!("the other is at {}", other.location())));
                        self.diags.push(d);
                        continue;
                    }
                    self.models.push(Model {
                        tree: id.to_string(),
                        ports,
                        at,
                    });
                }
                // The registry is the model of every other kind (see docs/authoring-trees.md).
                "Action" | "Condition" | "Control" | "Decorator" => {}
                other => self.warn(
                    file,
                    range,
                    format!("<{other}> in <TreeNodesModel> is ignored"),
                    Some(
                        "models are <SubTree>, <Action>, <Condition>, <Control> and <Decorator>"
                            .into(),
                    ),
                ),
            }
        }
    }

    /// A SubTree model's `<input_port>`, `<output_port>` and `<inout_port>`s.
    fn model_ports(&mut self, file: usize, model: Node) -> Vec<PortSpec> {
        let mut out: Vec<PortSpec> = Vec::new();
        for p in model.children().filter(Node::is_element) {
            let range = name_range(&self.sources.files[file].text, p);
            let direction = match p.tag_name().name() {
                "input_port" => PortDirection::Input,
                "output_port" => PortDirection::Output,
                "inout_port" => PortDirection::InOut,
                "MetadataFields" => continue,
                other => {
                    self.warn(
                        file,
                        range,
                        format!("<{other}> in a model is ignored"),
                        Some("ports are <input_port>, <output_port> and <inout_port>".into()),
                    );
                    continue;
                }
            };
            let Some(name) = p.attribute("name") else {
                self.error(file, range, "a port needs a `name`".into(), None);
                continue;
            };
            if out.iter().any(|q| q.name == name) {
                self.error(
                    file,
                    range,
                    format!("port `{name}` is declared twice"),
                    None,
                );
                continue;
            }
            let ty = match p.attribute_node("type") {
                None => ValueType::Any,
                Some(a) => match btcpp::port_type(a.value()) {
                    Some(t) => t,
                    None => {
                        let names = ValueType::all_names();
                        let help = did_you_mean(a.value(), names.iter().map(String::as_str))
                            .map(|s| format!("did you mean `{s}`? "))
                            .unwrap_or_default();
                        self.warn(
                            file,
                            a.range_value(),
                            format!("port `{name}`: type `{}` is not one of ours; the port takes any value", a.value()),
                            Some(format!("{help}types: {}", names.join(", "))),
                        );
                        ValueType::Any
                    }
                },
            };
            let default = match p.attribute_node("default") {
                None if direction == PortDirection::Input => PortDefault::Required,
                None => PortDefault::Optional,
                Some(a) if typing::is_key_ref(a.value()) => PortDefault::Key(
                    bt_core::ports::parse_key_ref(a.value())
                        .unwrap_or_default()
                        .to_string(),
                ),
                Some(a) => {
                    let lit = typing::literal_from_text(a.value(), Some(ty));
                    if let Err(e) = Value::from_literal(&lit, ty) {
                        self.error(
                            file,
                            a.range_value(),
                            format!("port `{name}`: the default is not {ty}: {e}"),
                            None,
                        );
                    }
                    PortDefault::Literal(lit)
                }
            };
            let doc = p
                .attribute("description")
                .map(str::to_string)
                .unwrap_or_else(|| p.text().unwrap_or("").trim().to_string());
            out.push(PortSpec {
                name: name.to_string(),
                ty,
                direction,
                default,
                doc,
                literal_only: false,
                constraints: Default::default(),
            });
        }
        out
    }

    /// Attaches the SubTree models, types every port's text, and settles the main tree:
    /// `main` if given, else `main_tree_to_execute`, else the root file's only tree. With
    /// `required`, a file of several trees without one is an error; else main is left empty.
    fn finish_main(&mut self, main: Option<&str>, required: bool) {
        let models = std::mem::take(&mut self.models);
        for m in models {
            match self.library.trees.iter_mut().find(|t| t.name == m.tree) {
                Some(t) => t.ports = Some(m.ports),
                None => {
                    let d = self
                        .sources
                        .located(
                            m.at,
                            None,
                            false,
                            format!(
                                "<TreeNodesModel> describes SubTree `{}`, which no file defines",
                                m.tree
                            ),
                        )
                        .warning();
                    self.diags.push(d);
                }
            }
        }
        let interfaces = typing::interfaces(&self.library);
        for t in &mut self.library.trees {
            type_ports(&mut t.root, self.registry, &interfaces);
        }
        let file0 = self.sources.files.first().map(|f| f.path.clone());
        let own: Vec<String> = self
            .library
            .trees
            .iter()
            .filter(|t| self.sources.file_of(t.source) == file0)
            .map(|t| t.name.clone())
            .collect();
        self.library.main = match (main, &self.declared_main, own.as_slice()) {
            (Some(m), _, _) => m.to_string(),
            (None, Some((m, at)), _) => {
                if self.library.get(m).is_none() {
                    let names: Vec<&str> =
                        self.library.trees.iter().map(|t| t.name.as_str()).collect();
                    let help = did_you_mean(m, names.iter().copied())
                        .map(|s| format!("did you mean `{s}`?"))
                        .unwrap_or_else(|| format!("trees: {}", names.join(", ")));
                    let d = self
                        .sources
                        .located(
                            *at,
                            Some("main"),
                            false,
                            format!("main_tree_to_execute names tree `{m}`, which is not defined"),
                        )
                        .help(Some(help));
                    self.diags.push(d);
                }
                m.clone()
            }
            (None, None, [only]) => only.clone(),
            (None, None, many) => {
                if required
                    && many.len() > 1
                    && let Some(at) = self.root_at
                {
                    let d = self
                        .sources
                        .located(
                            at,
                            None,
                            false,
                            format!("the file defines {} trees; say which one runs", many.len()),
                        )
                        .help(Some(format!(
                            "add main_tree_to_execute=\"...\" to <root>, with one of: {}",
                            many.join(", ")
                        )));
                    self.diags.push(d);
                }
                String::new()
            }
        };
        if required && self.library.trees.is_empty() && !self.has_errors() {
            let d = match self.root_at {
                Some(at) => {
                    self.sources
                        .located(at, None, false, "the file defines no trees".into())
                }
                None => Diagnostic::error(
                    "the file defines no trees",
                    self.sources
                        .files
                        .first()
                        .map_or("<input>", |f| f.display.as_str()),
                ),
            };
            self.diags.push(d.help(Some(
                "add <BehaviorTree ID=\"Main\"> with one root node".into(),
            )));
        }
    }

    fn build(self) -> Result<Loaded, Vec<Diagnostic>> {
        let sources = self.sources;
        let (tree, warnings) = build_located(self.registry, &self.library, self.diags, |e, s| {
            sources.build_diagnostic(e, s)
        })?;
        Ok(Loaded {
            tree,
            library: self.library,
            sources,
            warnings,
        })
    }
}

/// Gives each port's text the literal shape of its port's type, in every node.
fn type_ports(def: &mut NodeDef, registry: &Registry, interfaces: &typing::Interfaces) {
    let types = typing::port_types(def, registry, interfaces);
    for ((name, value), ty) in def.ports.iter_mut().zip(types) {
        if let Literal::Str(text) = value {
            // BT.CPP names SetBlackboard's entry bare (`output_key="done"`); here it is `{done}`.
            if btcpp::is_bare_key_port(&def.kind, name) && bt_core::ports::is_valid_key(text.trim())
            {
                *value = Literal::Str(format!("{{{}}}", text.trim()));
                continue;
            }
            *value = typing::literal_from_text(text, ty);
        }
    }
    for c in &mut def.children {
        type_ports(c, registry, interfaces);
    }
}

/// The range of an element's name, just after its `<`.
fn name_range(text: &str, el: Node) -> Range<usize> {
    let start = (el.range().start + 1).min(text.len());
    let len = text[start..]
        .find(|c: char| c.is_whitespace() || c == '/' || c == '>')
        .unwrap_or(0);
    start..start + len
}

fn parse_taxonomy(text: &str) -> Option<Vec<u32>> {
    if text.trim().is_empty() {
        return Some(Vec::new());
    }
    text.split(',').map(|n| n.trim().parse().ok()).collect()
}

/// For a YAML field written as an XML attribute, its XML spelling.
fn yaml_field_in_xml(name: &str) -> Option<String> {
    Some(match name {
        "description" => "`_description`".into(),
        "taxonomy" => "`_taxonomy`".into(),
        "children" | "child" => "the child elements".into(),
        other => {
            let g = bt_core::GuardKind::ALL
                .into_iter()
                .find(|g| g.field() == other)?;
            format!("`{}`", btcpp::guard_attribute(g))
        }
    })
}

/// How the writer's comment of script enums starts (`write.rs`).
pub(crate) const ENUM_COMMENT: &str = "script enums (register them with registerScriptingEnum):";

/// Whether a node's attribute holds a script (guards are attributes of every node).
pub(crate) fn is_script_port(kind: &str, port: &str) -> bool {
    matches!(
        (kind, port),
        ("Check", "expr") | ("Script" | "ScriptCondition", "code") | ("Precondition", "if")
    )
}

/// A guard as BT.CPP writes it must mean the same here. Syntax and names are checked by the
/// build (located); this refuses the one form whose meaning differs: a bare word compared with
/// a `{key}` (`{mode} == insert`), which this engine's older conditions read as a string and
/// BT.CPP as an entry.
fn check_guard(text: &str) -> Result<(), (String, String)> {
    let bare = bt_core::expr::legacy_bare_words(text);
    let Some((first, _)) = bare.first() else {
        return Ok(());
    };
    let mut fixed = text.to_string();
    let mut spans: Vec<_> = bare.iter().collect();
    spans.sort_by_key(|(_, s)| std::cmp::Reverse(s.start));
    for (w, span) in spans {
        fixed.replace_range(span.range(), &format!("{{{w}}}"));
    }
    Err((
        format!(
            "`{first}` is a bare word compared with a key: BT.CPP reads it as a blackboard entry, this engine's YAML conditions as a string"
        ),
        format!("write `{fixed}` for the entry, or quote the word (`'{first}'`) for the string"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guards_in_our_syntax_pass_and_bare_words_against_keys_are_refused_with_a_rewrite() {
        assert!(check_guard("{force} >= 5.0").is_ok());
        assert!(check_guard("!{done}").is_ok());
        assert!(check_guard("{arm} == 'left'").is_ok());
        // BT.CPP's own form: bare names are entries, resolved by the build.
        assert!(check_guard("battery_ok && x == 0").is_ok());
        let (m, h) = check_guard("{mode} == insert").unwrap_err();
        assert!(m.contains("`insert` is a bare word"), "{m}");
        assert!(h.contains("`{mode} == {insert}`"), "{h}");
    }

    #[test]
    fn taxonomy_is_a_comma_list() {
        assert_eq!(parse_taxonomy(""), Some(vec![]));
        assert_eq!(parse_taxonomy("9, 11"), Some(vec![9, 11]));
        assert_eq!(parse_taxonomy("x"), None);
    }
}
