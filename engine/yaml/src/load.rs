//! Loading tree files: parse, follow includes, turn nodes into definitions, build, and locate
//! every error.

use crate::diag::{Diagnostic, Severity, cap};
use crate::format::{PortDecl, TreeFile};
use crate::locate::{PosIndex, Seg};
pub use crate::text::{MAX_TREE_DEPTH, MAX_YAML_DEPTH};
use crate::text::{ReadError, control_character, flow_too_deep, read_text, too_deep};
use bt_core::{
    BuildError, GuardKind, Literal, NodeDef, PortDefault, PortDirection, PortSpec, Registry,
    SourceRef, Tree, TreeDef, TreeLibrary, ValueType, did_you_mean,
};
use petgraph::graph::{DiGraph, NodeIndex};
use serde_yaml_ng::Value as Y;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A file read during a load.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// As the user (or the including file) named it.
    pub display: String,
    pub path: PathBuf,
    pub text: String,
    /// Positions of every node, built on the first diagnostic about this file.
    pub(crate) index: LazyIndex,
}

/// A [`PosIndex`] built on first use (`None` inside if the event parser refused the text).
#[derive(Clone, Default)]
pub(crate) struct LazyIndex(std::sync::OnceLock<Option<PosIndex>>);

impl std::fmt::Debug for LazyIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.get().is_some() {
            "built"
        } else {
            "not built"
        })
    }
}

impl SourceFile {
    fn new(display: &str, path: PathBuf, mut text: String) -> Self {
        // A UTF-8 byte-order mark is not content (serde_yaml_ng reads it as a second document).
        if text.starts_with('\u{feff}') {
            text.drain(..'\u{feff}'.len_utf8());
        }
        Self {
            display: display.to_string(),
            path,
            text,
            index: LazyIndex::default(),
        }
    }

    fn index(&self) -> Option<&PosIndex> {
        self.index
            .0
            .get_or_init(|| PosIndex::new(&self.text))
            .as_ref()
    }

    /// The 1-based line and column of `path` (of its last key, with `key`), and that line.
    fn position(&self, path: &[Seg], key: bool) -> Option<(usize, usize, Option<String>)> {
        match self.index() {
            Some(ix) => {
                let (l, c) = ix.locate(path, key)?;
                Some((l, c, ix.line(&self.text, l).map(str::to_string)))
            }
            None => {
                let (l, c) = crate::locate::locate_by_reparse(&self.text, path)?;
                Some((
                    l,
                    c,
                    self.text
                        .lines()
                        .nth(l.saturating_sub(1))
                        .map(str::to_string),
                ))
            }
        }
    }
}

/// Maps the core's opaque [`SourceRef`]s back to a file and a path in its document.
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    pub files: Vec<SourceFile>,
    /// File, document path, and for a node written `Kind: {...}` its kind (fields live under it).
    refs: Vec<(usize, Vec<Seg>, Option<String>)>,
}

impl SourceMap {
    fn add(&mut self, file: usize, path: Vec<Seg>, kind: Option<String>) -> SourceRef {
        self.refs.push((file, path, kind));
        SourceRef(self.refs.len() as u32 - 1)
    }

    /// The file a definition came from.
    pub fn file_of(&self, src: SourceRef) -> Option<PathBuf> {
        let (file, _, _) = self.refs.get(src.0 as usize)?;
        self.files.get(*file).map(|f| f.path.clone())
    }

    /// Builds a located diagnostic for a source reference (and optionally one of its fields).
    pub fn diagnostic(&self, src: SourceRef, field: Option<&str>, message: String) -> Diagnostic {
        self.located(src, field, false, message)
    }

    /// [`SourceMap::diagnostic`]; with `at_key`, located at the field's key, not its value.
    fn located(
        &self,
        src: SourceRef,
        field: Option<&str>,
        at_key: bool,
        message: String,
    ) -> Diagnostic {
        let Some((file, path, kind)) = self.refs.get(src.0 as usize) else {
            let name = self.files.first().map_or("<input>", |f| f.display.as_str());
            return Diagnostic::error(message, name);
        };
        let f = &self.files[*file];
        let mut path = path.clone();
        if let Some(field) = field {
            // A node's fields live under its kind key.
            if let Some(kind) = kind {
                path.push(Seg::Key(kind.clone()));
            }
            path.push(Seg::Key(field.to_string()));
        }
        let mut d = Diagnostic::error(message, &f.display);
        if let Some((line, col, source_line)) = f.position(&path, at_key && field.is_some()) {
            (d.line, d.col, d.source_line) = (line, col, source_line);
        }
        d
    }

    fn build_diagnostic(&self, e: &BuildError, severity: Severity) -> Diagnostic {
        let mut d = self
            .located(e.source, e.field.as_deref(), e.at_key, e.message.clone())
            .help(e.help.clone())
            .node(&e.path);
        d.severity = severity;
        if let Some(span) = &e.text_span {
            point_inside_value(&mut d, span.clone());
        }
        d
    }
}

/// Moves the caret from the start of a one-line string value to the part of its text (a
/// script) a diagnostic is about. Block scalars and values with escapes before the part keep
/// the value's position (the message quotes the part either way).
fn point_inside_value(d: &mut Diagnostic, span: std::ops::Range<usize>) {
    let Some(line) = &d.source_line else {
        return;
    };
    let Some((start, _)) = line.char_indices().nth(d.col.saturating_sub(1)) else {
        return;
    };
    let rest = &line[start..];
    let (quote, body) = match rest.chars().next() {
        Some(q @ ('"' | '\'')) => (Some(q), &rest[1..]),
        Some('|' | '>') => return,
        _ => (None, rest),
    };
    let Some(before) = body.get(..span.start) else {
        return;
    };
    if before.contains('\\') || quote.is_some_and(|q| before.contains(q)) {
        return;
    }
    let inside = body.get(span.clone()).map_or(0, |s| s.chars().count());
    d.col += before.chars().count() + usize::from(quote.is_some());
    d.len = inside;
}

/// A loaded, built tree with everything needed to report on it.
#[derive(Debug)]
pub struct Loaded {
    pub tree: Tree,
    pub library: TreeLibrary,
    pub sources: SourceMap,
    pub warnings: Vec<Diagnostic>,
}

/// Loads the tree file at `path` (and its includes) and builds its main tree.
pub fn load_file(path: &Path, registry: &Registry) -> Result<Loaded, Vec<Diagnostic>> {
    load_file_with_main(path, registry, None)
}

/// [`load_file`], building the tree named `main` instead of the file's `main:`.
pub fn load_file_with_main(
    path: &Path,
    registry: &Registry,
    main: Option<&str>,
) -> Result<Loaded, Vec<Diagnostic>> {
    let mut l = Loader::new(registry);
    l.main_override = main.map(str::to_string);
    l.load_root_file(path);
    l.finish()
}

/// Checks a file: its main tree, or, in a library file without `main:`, every tree it defines.
/// Returns each tree built, with its node count.
pub fn validate_file(
    path: &Path,
    registry: &Registry,
) -> Result<Vec<(String, usize)>, Vec<Diagnostic>> {
    let mut l = Loader::new(registry);
    l.main_override = Some(String::new());
    l.load_root_file(path);
    let declared_main = l.declared_main.clone();
    let (library, sources) = (l.library.clone(), l.sources.clone());
    // The main tree (it may come from an include), then every tree of the file itself.
    let file0 = sources.files.first().map(|f| f.path.clone());
    let mut names: Vec<String> = declared_main.into_iter().collect();
    for t in &library.trees {
        if sources.file_of(t.source) == file0 && !names.contains(&t.name) {
            names.push(t.name.clone());
        }
    }
    let mut l2 = l;
    l2.check_include_cycles();
    let cycles = l2.check_subtree_cycles();
    if cycles || l2.diags.iter().any(Diagnostic::is_error) {
        return Err(cap(l2.diags));
    }
    build_each(registry, &library, names, |e| {
        sources.build_diagnostic(e, Severity::Error)
    })
}

/// Builds each of the library's trees `names` as the main tree (checking a file of several
/// trees), locating every error with `locate`. Returns each tree with its node count.
pub fn build_each(
    registry: &Registry,
    library: &TreeLibrary,
    names: Vec<String>,
    locate: impl Fn(&BuildError) -> Diagnostic,
) -> Result<Vec<(String, usize)>, Vec<Diagnostic>> {
    let mut built = Vec::new();
    let mut diags = Vec::new();
    for name in names {
        let lib = TreeLibrary {
            main: name.clone(),
            ..library.clone()
        };
        match bt_core::build(registry, &lib) {
            Ok(out) => built.push((name, out.tree.len())),
            Err(errors) => diags.extend(errors.iter().map(&locate)),
        }
    }
    if diags.is_empty() {
        Ok(built)
    } else {
        Err(diags)
    }
}

/// Loads a tree from text; `name` is used in diagnostics, and includes resolve against `dir`.
pub fn load_str(text: &str, name: &str, registry: &Registry) -> Result<Loaded, Vec<Diagnostic>> {
    let mut l = Loader::new(registry);
    l.load_root_text(text, name, Path::new("."));
    l.finish()
}

/// Parses a tree file and its includes into definitions, without building.
pub fn parse_library(
    path: &Path,
    registry: &Registry,
) -> Result<(TreeLibrary, SourceMap), Vec<Diagnostic>> {
    let mut l = Loader::new(registry);
    l.load_root_file(path);
    if l.diags.iter().any(Diagnostic::is_error) {
        return Err(cap(l.diags));
    }
    Ok((l.library, l.sources))
}

/// Reads a tree file and its includes into definitions, without building, to convert them:
/// the library's main tree is the file's `main:`, or its only tree, or none (empty) for a file
/// of several trees without `main:`.
pub fn read_library(path: &Path, registry: &Registry) -> Result<TreeLibrary, Vec<Diagnostic>> {
    let mut l = Loader::new(registry);
    l.main_override = Some(String::new());
    l.load_root_file(path);
    l.check_include_cycles();
    if l.diags.iter().any(Diagnostic::is_error) {
        return Err(cap(l.diags));
    }
    let file0 = l.sources.files.first().map(|f| f.path.clone());
    let own: Vec<&str> = l
        .library
        .trees
        .iter()
        .filter(|t| l.sources.file_of(t.source) == file0)
        .map(|t| t.name.as_str())
        .collect();
    l.library.main = match (&l.declared_main, own.as_slice()) {
        (Some(m), _) => m.clone(),
        (None, [only]) => only.to_string(),
        (None, _) => String::new(),
    };
    Ok(l.library)
}

struct Loader<'r> {
    registry: &'r Registry,
    sources: SourceMap,
    library: TreeLibrary,
    diags: Vec<Diagnostic>,
    /// Files and their includes, for cycle detection.
    files: DiGraph<usize, SourceRef>,
    file_index: HashMap<PathBuf, NodeIndex>,
    /// Where each tree was first defined, for duplicate reports.
    tree_sources: HashMap<String, SourceRef>,
    /// The tree to build instead of the file's `main:` (empty: none, for validating a library).
    main_override: Option<String>,
    /// The root file's `main:`, if it has one.
    declared_main: Option<String>,
}

impl<'r> Loader<'r> {
    fn new(registry: &'r Registry) -> Self {
        Self {
            registry,
            sources: SourceMap::default(),
            library: TreeLibrary::default(),
            diags: Vec::new(),
            files: DiGraph::new(),
            file_index: HashMap::new(),
            tree_sources: HashMap::new(),
            main_override: None,
            declared_main: None,
        }
    }

    fn load_root_file(&mut self, path: &Path) {
        match read_text(path) {
            Ok(text) => {
                let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
                let key = path.canonicalize().unwrap_or(path.to_path_buf());
                self.load_text(text, &path.display().to_string(), key, &dir, true);
            }
            Err(ReadError::Io(e)) => self.diags.push(Diagnostic::error(
                format!("cannot read tree file: {e}"),
                &path.display().to_string(),
            )),
            Err(ReadError::Text(d)) => self.diags.push((*d).in_file(&path.display().to_string())),
        }
    }

    fn load_root_text(&mut self, text: &str, name: &str, dir: &Path) {
        self.load_text(text.to_string(), name, PathBuf::from(name), dir, true);
    }

    /// Parses one file's text, registers its trees, and follows its includes.
    fn load_text(
        &mut self,
        text: String,
        display: &str,
        key: PathBuf,
        dir: &Path,
        is_root: bool,
    ) -> NodeIndex {
        let file = self.sources.files.len();
        self.sources
            .files
            .push(SourceFile::new(display, key.clone(), text));
        let gidx = self.files.add_node(file);
        self.file_index.insert(key, gidx);
        let text = self.sources.files[file].text.clone();
        if let Some(d) = control_character(&text, display) {
            self.diags.push(d);
            return gidx;
        }
        if let Some(d) = flow_too_deep(&text, display) {
            self.diags.push(d);
            return gidx;
        }

        let parsed: TreeFile = match serde_yaml_ng::from_str(&text) {
            Ok(f) => f,
            Err(e) if e.to_string().starts_with("recursion limit exceeded") => {
                let at = e.location().map(|l| (l.line(), l.column()));
                self.diags.push(too_deep(&text, display, at));
                return gidx;
            }
            Err(e) => {
                let mut d = Diagnostic::error(clean_serde_message(&e.to_string()), display);
                if let Some(loc) = e.location() {
                    d = d.at(&text, loc.line(), loc.column());
                }
                self.diags.push(d.help(Some(
                    "a tree file has `trees:` (name -> {root: node}), and optionally `main:` and `include:`"
                        .into(),
                )));
                return gidx;
            }
        };
        if parsed.trees.is_empty() && is_root {
            let src = self.sources_ref(file, vec![]);
            let d = self
                .sources
                .diagnostic(src, None, "the file defines no trees".into());
            self.diags
                .push(d.help(Some("add `trees: {Main: {root: ...}}`".into())));
        }
        if is_root {
            self.declared_main = parsed.main.clone();
        }
        if is_root && let Some(m) = &self.main_override {
            self.library.main = m.clone();
        } else if is_root {
            // Distinct names: a name written twice is its own error below, not a second tree.
            let mut names: Vec<String> = parsed.trees.keys().cloned().collect();
            names.sort();
            names.dedup();
            self.library.main = match (&parsed.main, names.len()) {
                (Some(m), _) => m.clone(),
                (None, 1) => names[0].clone(),
                (None, n) => {
                    if n > 1 {
                        let src = self.sources_ref(file, vec![Seg::Key("trees".into())]);
                        let d = self
                            .sources
                            .diagnostic(
                                src,
                                None,
                                format!("the file defines {n} trees; say which one runs"),
                            )
                            .help(Some(format!(
                                "add `main: <name>` with one of: {}",
                                names.join(", ")
                            )));
                        self.diags.push(d);
                    }
                    String::new()
                }
            };
            if let Some(m) = &parsed.main
                && !parsed.trees.contains_key(m)
            {
                // It may come from an include: checked after all files are loaded.
                let src = self.sources_ref(file, vec![Seg::Key("main".into())]);
                self.tree_sources.entry("\0main".into()).or_insert(src);
            }
        }

        for (i, (name, entry)) in parsed.trees.0.iter().enumerate() {
            let tpath = vec![Seg::Key("trees".into()), Seg::Key(name.clone())];
            let tsrc = self.sources_ref(file, tpath.clone());
            let again = parsed.trees.0[..i]
                .iter()
                .filter(|(k, _)| k == name)
                .count();
            if again > 0 {
                // Written twice in this file: serde would keep the last silently.
                self.duplicate_key(file, &tpath[..1], name, again, "tree");
                continue;
            }
            if let Some(first) = self.tree_sources.get(name).copied() {
                let other = self.sources.diagnostic(first, None, String::new());
                self.diags.push(
                    self.sources
                        .diagnostic(tsrc, None, format!("tree `{name}` is defined twice"))
                        .help(Some(format!(
                            "it is also defined at {}; rename one",
                            other.location()
                        ))),
                );
                continue;
            }
            self.tree_sources.insert(name.clone(), tsrc);
            let ports = entry
                .ports
                .as_ref()
                .map(|ps| self.port_decls(file, &tpath, ps));
            let mut rpath = tpath.clone();
            rpath.push(Seg::Key("root".into()));
            let Some(root) = self.node(file, &entry.root.0, &mut rpath) else {
                continue;
            };
            self.library.trees.push(TreeDef {
                name: name.clone(),
                ports,
                root,
                source: tsrc,
            });
        }

        for (name, v) in &parsed.enums.0 {
            let epath = vec![Seg::Key("enums".into()), Seg::Key(name.clone())];
            let esrc = self.sources_ref(file, epath);
            let problem = if !bt_core::registry::is_enum_name(name) {
                Some((
                    format!("`{name}` cannot be an enum name"),
                    "use letters, digits and `_`, starting with a letter".to_string(),
                ))
            } else {
                match self.library.enums.iter().find(|(n, _)| n == name) {
                    Some((_, old)) if old != v => Some((
                        format!("enum `{name}` is declared as {old} and as {v}"),
                        "give each enum name one value".to_string(),
                    )),
                    _ => None,
                }
            };
            match problem {
                Some((m, h)) => self
                    .diags
                    .push(self.sources.diagnostic(esrc, None, m).help(Some(h))),
                None => self.library.enums.push((name.clone(), *v)),
            }
        }

        for (i, inc) in parsed.include.iter().enumerate() {
            let isrc = self.sources_ref(file, vec![Seg::Key("include".into()), Seg::Index(i)]);
            let p = dir.join(inc);
            let key = p.canonicalize().unwrap_or(p.clone());
            if let Some(&existing) = self.file_index.get(&key) {
                self.files.add_edge(gidx, existing, isrc);
                continue;
            }
            match read_text(&p) {
                Err(ReadError::Text(d)) => self.diags.push((*d).in_file(&p.display().to_string())),
                Ok(t) => {
                    let idir = p.parent().unwrap_or(Path::new(".")).to_path_buf();
                    let child = self.load_text(t, &p.display().to_string(), key, &idir, false);
                    self.files.add_edge(gidx, child, isrc);
                }
                Err(ReadError::Io(e)) => self.diags.push(
                    self.sources
                        .diagnostic(
                            isrc,
                            None,
                            format!("cannot read included file `{}`: {e}", p.display()),
                        )
                        .help(Some(
                            "include paths are relative to the including file".into(),
                        )),
                ),
            }
        }
        gidx
    }

    fn sources_ref(&mut self, file: usize, path: Vec<Seg>) -> SourceRef {
        self.sources.add(file, path, None)
    }

    fn port_decls(
        &mut self,
        file: usize,
        tpath: &[Seg],
        ps: &crate::format::Entries<PortDecl>,
    ) -> Vec<PortSpec> {
        let mut out = Vec::new();
        for (i, (name, d)) in ps.0.iter().enumerate() {
            let again = ps.0[..i].iter().filter(|(k, _)| k == name).count();
            if again > 0 {
                let mut at = tpath.to_vec();
                at.push(Seg::Key("ports".into()));
                self.duplicate_key(file, &at, name, again, "port");
                continue;
            }
            let mut p = tpath.to_vec();
            p.extend([Seg::Key("ports".into()), Seg::Key(name.clone())]);
            let src = self.sources_ref(file, p.clone());
            let Some(ty) = ValueType::parse(&d.ty) else {
                let names = ValueType::all_names();
                let help = did_you_mean(&d.ty, names.iter().map(String::as_str))
                    .map(|s| format!("did you mean `{s}`?"))
                    .unwrap_or_else(|| format!("types: {}", names.join(", ")));
                self.diags.push(
                    self.sources
                        .diagnostic(
                            src,
                            Some("type"),
                            format!("port `{name}`: unknown type `{}`", d.ty),
                        )
                        .help(Some(help)),
                );
                continue;
            };
            let direction = match d.direction.as_deref() {
                None => PortDirection::Input,
                Some(s) => match PortDirection::parse(s) {
                    Some(dir) => dir,
                    None => {
                        self.diags.push(
                            self.sources
                                .diagnostic(
                                    src,
                                    Some("direction"),
                                    format!("port `{name}`: unknown direction `{s}`"),
                                )
                                .help(Some("use in, out or inout".into())),
                        );
                        PortDirection::Input
                    }
                },
            };
            let default = match &d.default {
                None if direction == PortDirection::Input => PortDefault::Required,
                None => PortDefault::Optional,
                Some(v) => match literal(v) {
                    Ok(Literal::Str(s)) if bt_core::ports::parse_key_ref(&s).is_some() => {
                        PortDefault::Key(
                            bt_core::ports::parse_key_ref(&s)
                                .unwrap_or_default()
                                .to_string(),
                        )
                    }
                    Ok(l) => {
                        if let Err(e) = bt_core::Value::from_literal(&l, ty) {
                            self.diags.push(self.sources.diagnostic(
                                src,
                                Some("default"),
                                format!("port `{name}`: the default is not {ty}: {e}"),
                            ));
                        }
                        PortDefault::Literal(l)
                    }
                    Err(m) => {
                        self.diags
                            .push(self.sources.diagnostic(src, Some("default"), m));
                        PortDefault::Optional
                    }
                },
            };
            out.push(PortSpec {
                name: name.clone(),
                ty,
                direction,
                default,
                doc: d.doc.clone().unwrap_or_default(),
                literal_only: false,
                constraints: Default::default(),
            });
        }
        out
    }

    /// A key written more than once in one mapping (`what` `name`, its `again`-th repeat):
    /// located at the repeat, naming the first.
    fn duplicate_key(&mut self, file: usize, map: &[Seg], name: &str, again: usize, what: &str) {
        let f = &self.sources.files[file];
        let at = f
            .index()
            .map(|ix| ix.key_positions(map, name))
            .unwrap_or_default();
        let mut d = Diagnostic::error(format!("{what} `{name}` is defined twice"), &f.display);
        if let Some(&(line, col)) = at.get(again) {
            d = d.at(&f.text, line, col);
        }
        let first = match at.first() {
            Some((l, c)) => format!("{}:{l}:{c}", f.display),
            None => f.display.clone(),
        };
        self.diags.push(d.help(Some(format!(
            "it is also defined at {first}; rename one (a YAML mapping keeps only one of them)"
        ))));
    }

    fn error_at(&mut self, file: usize, path: &[Seg], message: String, help: Option<String>) {
        let src = self.sources_ref(file, path.to_vec());
        self.diags
            .push(self.sources.diagnostic(src, None, message).help(help));
    }

    /// Turns a YAML node into a definition; `path` is its document path (restored on return).
    fn node(&mut self, file: usize, v: &Y, path: &mut Vec<Seg>) -> Option<NodeDef> {
        let (kind, fields) = match v {
            Y::String(s) => (s.clone(), None),
            Y::Mapping(m) if m.len() == 1 => {
                let (k, f) = m.iter().next()?;
                let Some(k) = k.as_str() else {
                    self.error_at(file, path, "a node kind must be a name".into(), None);
                    return None;
                };
                match f {
                    Y::Null => (k.to_string(), None),
                    Y::Mapping(fm) => (k.to_string(), Some(fm)),
                    other => {
                        path.push(Seg::Key(k.to_string()));
                        self.error_at(
                            file,
                            path,
                            format!(
                                "the fields of `{k}` must be a mapping, found {}",
                                describe(other)
                            ),
                            Some(format!(
                                "write `{k}: {{name: ..., <port>: ...}}`, or just `{k}`"
                            )),
                        );
                        path.pop();
                        return None;
                    }
                }
            }
            Y::Mapping(m) => {
                let keys: Vec<String> = m
                    .keys()
                    .filter_map(|k| k.as_str().map(str::to_string))
                    .collect();
                let known: Vec<&String> = keys
                    .iter()
                    .filter(|k| self.registry.get(k).is_some())
                    .collect();
                let help = match known.as_slice() {
                    [k] => format!("`{k}` is the kind; indent its fields under it: `{k}: {{...}}`"),
                    _ => "a node is `Kind: {fields}`, with one key".into(),
                };
                self.error_at(
                    file,
                    path,
                    format!(
                        "a node must have exactly one key, its kind; found {} keys ({})",
                        m.len(),
                        keys.join(", ")
                    ),
                    Some(help),
                );
                return None;
            }
            other => {
                self.error_at(
                    file,
                    path,
                    format!("expected a node, found {}", describe(other)),
                    Some("a node is `Kind: {fields}` or a bare `Kind`".into()),
                );
                return None;
            }
        };
        let mut def = NodeDef::new(&kind);
        let written_as_map = fields.is_some() || matches!(v, Y::Mapping(_));
        def.source = self
            .sources
            .add(file, path.clone(), written_as_map.then(|| kind.clone()));
        let Some(fields) = fields else {
            return Some(def);
        };
        path.push(Seg::Key(kind.clone()));
        let mut has_child = false;
        let mut has_children = false;
        for (k, fv) in fields {
            let Some(k) = k.as_str() else {
                self.error_at(file, path, "field names must be strings".into(), None);
                continue;
            };
            path.push(Seg::Key(k.to_string()));
            match k {
                "name" | "description" => match fv {
                    Y::String(s) => {
                        if k == "name" {
                            if s.is_empty() || s.contains('/') {
                                self.error_at(
                                    file,
                                    path,
                                    format!("node name `{s}` is not valid"),
                                    Some("a name is non-empty and has no `/`".into()),
                                );
                            }
                            def.name = Some(s.clone());
                        } else {
                            def.description = Some(s.clone());
                        }
                    }
                    other => self.error_at(
                        file,
                        path,
                        format!("`{k}` must be a string, found {}", describe(other)),
                        None,
                    ),
                },
                "taxonomy" => match fv {
                    Y::Number(n) if n.as_u64().is_some() => {
                        def.taxonomy = Some(vec![n.as_u64().unwrap_or(0) as u32])
                    }
                    Y::Sequence(items) if items.iter().all(|i| i.as_u64().is_some()) => {
                        def.taxonomy =
                            Some(items.iter().filter_map(Y::as_u64).map(|n| n as u32).collect());
                    }
                    other => self.error_at(
                        file,
                        path,
                        format!(
                            "`taxonomy` must be a number or a list of numbers, found {}",
                            describe(other)
                        ),
                        Some("the paper's primitive numbers, e.g. `taxonomy: 16`; `taxonomy: []` for none".into()),
                    ),
                },
                "children" => {
                    has_children = true;
                    match fv {
                        Y::Sequence(items) => {
                            for (i, item) in items.iter().enumerate() {
                                path.push(Seg::Index(i));
                                if let Some(c) = self.node(file, item, path) {
                                    def.children.push(c);
                                }
                                path.pop();
                            }
                        }
                        Y::Null => {}
                        other => self.error_at(
                            file,
                            path,
                            format!(
                                "`children` must be a list of nodes, found {}",
                                describe(other)
                            ),
                            Some("write `children:` followed by `- Kind: {...}` items".into()),
                        ),
                    }
                }
                "child" => {
                    has_child = true;
                    if let Y::Sequence(_) = fv {
                        self.error_at(
                            file,
                            path,
                            "`child` takes one node, not a list".into(),
                            Some("use `children:` for a list".into()),
                        );
                    } else if let Some(c) = self.node(file, fv, path) {
                        def.children.push(c);
                    }
                }
                _ => {
                    let guard = GuardKind::ALL.into_iter().find(|g| g.field() == k);
                    match (guard, fv) {
                        (Some(g), Y::String(s)) => def.guards.push((g, s.clone())),
                        (Some(g), Y::Bool(b)) => def.guards.push((g, b.to_string())),
                        (Some(_), other) => self.error_at(
                            file,
                            path,
                            format!("`{k}` takes a condition string, found {}", describe(other)),
                            Some("for example `\"{done} == true\"`".into()),
                        ),
                        (None, _) => match literal(fv) {
                            Ok(l) => def.ports.push((k.to_string(), l)),
                            Err(m) => self.error_at(file, path, m, None),
                        },
                    }
                }
            }
            path.pop();
        }
        if has_child && has_children {
            self.error_at(
                file,
                path,
                "a node has `child` or `children`, not both".into(),
                None,
            );
        }
        path.pop();
        Some(def)
    }

    /// Checks tree-level references with petgraph, then builds.
    fn finish(mut self) -> Result<Loaded, Vec<Diagnostic>> {
        self.check_include_cycles();
        if let Some(src) = self.tree_sources.get("\0main").copied()
            && self.library.get(&self.library.main).is_none()
        {
            let names: Vec<&str> = self.library.trees.iter().map(|t| t.name.as_str()).collect();
            let help = did_you_mean(&self.library.main, names.iter().copied())
                .map(|s| format!("did you mean `{s}`?"))
                .unwrap_or_else(|| format!("trees: {}", names.join(", ")));
            self.diags.push(
                self.sources
                    .diagnostic(
                        src,
                        None,
                        format!(
                            "`main` names tree `{}`, which is not defined",
                            self.library.main
                        ),
                    )
                    .help(Some(help)),
            );
        }
        let cycles = self.check_subtree_cycles();
        if cycles || self.diags.iter().any(Diagnostic::is_error) {
            return Err(cap(self.diags));
        }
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

    fn check_include_cycles(&mut self) {
        for scc in petgraph::algo::tarjan_scc(&self.files) {
            let cyclic = scc.len() > 1 || self.files.contains_edge(scc[0], scc[0]);
            if !cyclic {
                continue;
            }
            let names: Vec<String> = scc
                .iter()
                .rev()
                .map(|n| self.sources.files[self.files[*n]].display.clone())
                .collect();
            // Point at an include entry inside the cycle.
            let edge = self
                .files
                .edge_indices()
                .find(|e| {
                    let (a, b) = self.files.edge_endpoints(*e).unwrap_or((scc[0], scc[0]));
                    scc.contains(&a) && scc.contains(&b)
                })
                .map(|e| self.files[e]);
            let msg = format!("include cycle: {} -> {}", names.join(" -> "), names[0]);
            let d = match edge {
                Some(src) => self.sources.diagnostic(src, None, msg),
                None => Diagnostic::error(msg, &names[0]),
            };
            self.diags.push(d.help(Some(
                "a file cannot include itself, directly or through others".into(),
            )));
        }
    }

    /// Finds subtree cycles (A uses B uses A) with petgraph, before the build would recurse.
    fn check_subtree_cycles(&mut self) -> bool {
        let mut g: DiGraph<&str, SourceRef> = DiGraph::new();
        let idx: HashMap<&str, NodeIndex> = self
            .library
            .trees
            .iter()
            .map(|t| (t.name.as_str(), g.add_node(t.name.as_str())))
            .collect();
        for t in &self.library.trees {
            let mut refs = Vec::new();
            subtree_refs(&t.root, &mut refs);
            for (name, src) in refs {
                if let Some(&to) = idx.get(name.as_str()) {
                    g.add_edge(idx[t.name.as_str()], to, src);
                }
            }
        }
        let mut found = false;
        for scc in petgraph::algo::tarjan_scc(&g) {
            if scc.len() == 1 && !g.contains_edge(scc[0], scc[0]) {
                continue;
            }
            found = true;
            let names: Vec<&str> = scc.iter().rev().map(|n| g[*n]).collect();
            let src = g
                .edge_indices()
                .find(|e| {
                    g.edge_endpoints(*e)
                        .is_some_and(|(a, b)| scc.contains(&a) && scc.contains(&b))
                })
                .map(|e| g[e]);
            let msg = format!("subtree cycle: {} -> {}", names.join(" -> "), names[0]);
            let d = match src {
                Some(s) => self.sources.diagnostic(s, Some("tree"), msg),
                None => Diagnostic::error(msg, "<trees>"),
            };
            self.diags.push(d.help(Some(
                "a tree cannot contain itself, directly or through other trees".into(),
            )));
        }
        found
    }
}

/// Builds a library's main tree once its front end is done: `diags` are the front end's
/// diagnostics (any error among them stops here, capped), and `locate` turns each build error
/// or warning into a located diagnostic. Returns the tree and every warning, the front end's
/// first. Shared by every front end (YAML, XML).
pub fn build_located(
    registry: &Registry,
    library: &TreeLibrary,
    diags: Vec<Diagnostic>,
    locate: impl Fn(&BuildError, Severity) -> Diagnostic,
) -> Result<(Tree, Vec<Diagnostic>), Vec<Diagnostic>> {
    if diags.iter().any(Diagnostic::is_error) {
        return Err(cap(diags));
    }
    let mut out = diags;
    match bt_core::build(registry, library) {
        Ok(built) => {
            out.extend(built.warnings.iter().map(|w| locate(w, Severity::Warning)));
            // A tree the main tree never instantiates is checked too, as BT.CPP checks every
            // tree of a file: a misspelt port there is an error now, not when it is first used.
            let unreachable = unreachable_trees(library);
            let mut errors = Vec::new();
            for name in unreachable {
                let lib = TreeLibrary {
                    main: name,
                    ..library.clone()
                };
                if let Err(e) = bt_core::build(registry, &lib) {
                    errors.extend(e.iter().map(|e| locate(e, Severity::Error)));
                }
            }
            if !errors.is_empty() {
                out.extend(errors);
                return Err(cap(out));
            }
            Ok((built.tree, out))
        }
        Err(errors) => {
            // The build caps its own errors.
            out.extend(errors.iter().map(|e| locate(e, Severity::Error)));
            Err(out)
        }
    }
}

/// The trees of `library` that its main tree does not reach through SubTree nodes.
fn unreachable_trees(library: &TreeLibrary) -> Vec<String> {
    let mut reached = std::collections::BTreeSet::new();
    let mut todo = vec![library.main.clone()];
    while let Some(name) = todo.pop() {
        if !reached.insert(name.clone()) {
            continue;
        }
        if let Some(t) = library.get(&name) {
            let mut refs = Vec::new();
            subtree_refs(&t.root, &mut refs);
            todo.extend(refs.into_iter().map(|(n, _)| n));
        }
    }
    library
        .trees
        .iter()
        .map(|t| t.name.clone())
        .filter(|n| !reached.contains(n))
        .collect()
}

fn subtree_refs(n: &NodeDef, out: &mut Vec<(String, SourceRef)>) {
    if n.kind == "SubTree"
        && let Some((_, Literal::Str(t))) = n.ports.iter().find(|(k, _)| k == "tree")
    {
        out.push((t.clone(), n.source));
    }
    for c in &n.children {
        subtree_refs(c, out);
    }
}

fn describe(v: &Y) -> String {
    match v {
        Y::Null => "nothing".into(),
        Y::Bool(b) => format!("the bool `{b}`"),
        Y::Number(n) => format!("the number `{n}`"),
        Y::String(s) => format!("the string \"{s}\""),
        Y::Sequence(s) => format!("a list of {} items", s.len()),
        Y::Mapping(_) => "a mapping".into(),
        Y::Tagged(t) => format!("a value tagged `{}`", t.tag),
    }
}

/// Converts a YAML value into a core literal.
pub fn literal(v: &Y) -> Result<Literal, String> {
    Ok(match v {
        Y::Null => Literal::Null,
        Y::Bool(b) => Literal::Bool(*b),
        Y::Number(n) => {
            if let Some(i) = n.as_i64() {
                Literal::Int(i)
            } else if let Some(f) = n.as_f64() {
                Literal::Float(f)
            } else {
                return Err(format!("the number `{n}` is out of range"));
            }
        }
        Y::String(s) => Literal::Str(s.clone()),
        Y::Sequence(items) => Literal::List(items.iter().map(literal).collect::<Result<_, _>>()?),
        Y::Mapping(m) => {
            let mut out = Vec::with_capacity(m.len());
            for (k, v) in m {
                let k = k.as_str().ok_or("mapping keys must be strings")?;
                out.push((k.to_string(), literal(v)?));
            }
            Literal::Map(out)
        }
        Y::Tagged(t) => return Err(format!("YAML tags like `{}` are not supported", t.tag)),
    })
}

/// Parses a command-line value (`--set key=value`) as YAML: `5`, `true`, `[1, 2, 3]`, `left`.
pub fn literal_from_str(text: &str) -> Result<Literal, String> {
    let v: Y =
        serde_yaml_ng::from_str(text).map_err(|e| format!("`{text}` is not a valid value: {e}"))?;
    literal(&v)
}

/// Makes serde's messages read as tree-file messages.
fn clean_serde_message(m: &str) -> String {
    // serde_yaml_ng appends " at line L column C"; the diagnostic shows the location itself.
    match m.rfind(" at line ") {
        Some(i) => m[..i].to_string(),
        None => m.to_string(),
    }
}
