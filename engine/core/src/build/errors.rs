//! The build's output, its errors and warnings: the types, "did you mean", and the builder's
//! reporting (capped at [`MAX_ERRORS`], the rest counted).

use super::*;

/// The most errors (and, separately, warnings) a build reports; past it, the rest are counted
/// and summed up in one last message, so a file with 400,000 mistakes is refused quickly.
pub const MAX_ERRORS: usize = 50;

/// A mistake in a tree definition.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildError {
    /// The node (or tree) definition the error is about.
    pub source: SourceRef,
    /// The port or field of that node, when the error is about one.
    pub field: Option<String>,
    /// The error is about the field's name (a misspelt port), not its value: locate its key.
    pub at_key: bool,
    /// The node's path in the tree being built (empty for tree-level errors).
    pub path: String,
    pub message: String,
    /// What would be valid, or "did you mean".
    pub help: Option<String>,
    /// The bytes of the field's text (a script) the error is about, for a precise caret.
    pub text_span: Option<std::ops::Range<usize>>,
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if !self.path.is_empty() {
            write!(f, "{}: ", self.path)?;
        }
        f.write_str(&self.message)?;
        if let Some(h) = &self.help {
            write!(f, " ({h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for BuildError {}

/// A built tree plus the things worth telling the author that are not errors.
#[derive(Debug)]
pub struct BuildOutput {
    pub tree: Tree,
    pub warnings: Vec<BuildError>,
}

/// Suggests the closest candidate for a misspelt name.
pub fn did_you_mean<'c>(
    word: &str,
    candidates: impl IntoIterator<Item = &'c str>,
) -> Option<String> {
    let lower = word.to_ascii_lowercase();
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        if c.to_ascii_lowercase() == lower {
            return Some(c.to_string());
        }
        let score = strsim::normalized_damerau_levenshtein(&lower, &c.to_ascii_lowercase());
        let prefix = c.to_ascii_lowercase().starts_with(&lower) && lower.len() >= 3;
        let score = if prefix { score.max(0.75) } else { score };
        if score >= 0.6 && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

impl Builder<'_> {
    pub(super) fn err(
        &mut self,
        def: &NodeDef,
        path: &str,
        field: Option<&str>,
        message: String,
        help: Option<String>,
    ) {
        self.push_error(BuildError {
            source: def.source,
            field: field.map(str::to_string),
            at_key: false,
            path: path.to_string(),
            message,
            help,
            text_span: None,
        });
    }

    /// An error about a field's name (a misspelt port): located at its key.
    pub(super) fn err_key(
        &mut self,
        def: &NodeDef,
        path: &str,
        field: &str,
        message: String,
        help: String,
    ) {
        self.push_error(BuildError {
            source: def.source,
            field: Some(field.to_string()),
            at_key: true,
            path: path.to_string(),
            message,
            help: Some(help),
            text_span: None,
        });
    }

    /// Whether [`MAX_ERRORS`] errors are already reported (later ones are only counted).
    pub(super) fn errors_full(&self) -> bool {
        self.errors.len() >= MAX_ERRORS
    }

    pub(super) fn push_error(&mut self, e: BuildError) {
        if self.errors_full() {
            self.more_errors.0 += 1;
            self.more_errors.1.get_or_insert(e);
        } else {
            self.errors.push(e);
        }
    }

    pub(super) fn push_warning(&mut self, w: BuildError) {
        if self.warnings.len() >= MAX_ERRORS {
            self.more_warnings.0 += 1;
            self.more_warnings.1.get_or_insert(w);
        } else {
            self.warnings.push(w);
        }
    }

    /// Appends the "N more" summaries, located at the first message left out.
    pub(super) fn summarise_overflow(&mut self) {
        for (list, (n, first), what) in [
            (
                &mut self.errors,
                std::mem::take(&mut self.more_errors),
                "error",
            ),
            (
                &mut self.warnings,
                std::mem::take(&mut self.more_warnings),
                "warning",
            ),
        ] {
            if let Some(first) = first {
                list.push(BuildError {
                    source: first.source,
                    field: first.field,
                    at_key: false,
                    path: first.path,
                    message: format!(
                        "{n} more {what}{} not shown (the first {MAX_ERRORS} are listed; the next one is here)",
                        if n == 1 { "" } else { "s" }
                    ),
                    help: Some(format!("fix these and load again; the first left out was: {}", first.message)),
                    text_span: None,
                });
            }
        }
    }

    pub(super) fn node_err(
        &mut self,
        id: NodeId,
        field: Option<&str>,
        message: String,
        help: Option<String>,
    ) {
        let info = &self.tree.info[id.index()];
        let e = BuildError {
            source: info.source,
            field: field.map(str::to_string),
            at_key: false,
            path: info.path.clone(),
            message,
            help,
            text_span: None,
        };
        self.push_error(e);
    }
}
