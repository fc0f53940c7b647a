//! Diagnostics: what went wrong, where (file:line:col and node path), and what would be valid.

use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    Error,
    Warning,
}

/// One message about a tree file, rendered like a compiler's.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub message: String,
    /// The file as the user named it (relative paths stay relative).
    pub file: String,
    /// 1-based; 0 when unknown.
    pub line: usize,
    pub col: usize,
    /// The node's path in the tree, when the diagnostic is about a node.
    pub node_path: Option<String>,
    pub help: Option<String>,
    /// The text of the offending line, for the excerpt.
    pub source_line: Option<String>,
    /// How many characters the caret underlines; 0: the word that starts at the column.
    pub len: usize,
}

impl Diagnostic {
    pub fn error(message: impl Into<String>, file: &str) -> Self {
        Self {
            severity: Severity::Error,
            message: message.into(),
            file: file.to_string(),
            line: 0,
            col: 0,
            node_path: None,
            help: None,
            source_line: None,
            len: 0,
        }
    }

    pub fn at(mut self, text: &str, line: usize, col: usize) -> Self {
        self.line = line;
        self.col = col;
        self.source_line = text.lines().nth(line.saturating_sub(1)).map(str::to_string);
        self
    }

    /// Underlines `len` characters from the column (instead of the word there).
    pub fn span(mut self, len: usize) -> Self {
        self.len = len;
        self
    }

    pub fn warning(mut self) -> Self {
        self.severity = Severity::Warning;
        self
    }

    /// The same diagnostic about file `file`.
    pub fn in_file(mut self, file: &str) -> Self {
        self.file = file.to_string();
        self
    }

    pub fn help(mut self, help: Option<String>) -> Self {
        self.help = help;
        self
    }

    pub fn node(mut self, path: &str) -> Self {
        if !path.is_empty() {
            self.node_path = Some(path.to_string());
        }
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// `file:line:col`, or as much of it as is known.
    pub fn location(&self) -> String {
        if self.line == 0 {
            self.file.clone()
        } else {
            format!("{}:{}:{}", self.file, self.line, self.col)
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let label = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        writeln!(f, "{label}: {}", self.message)?;
        writeln!(f, "  --> {}", self.location())?;
        if let Some(src) = &self.source_line {
            let num = self.line.to_string();
            let pad = " ".repeat(num.len());
            writeln!(f, "{pad} |")?;
            writeln!(f, "{num} | {src}")?;
            // Underline the word that starts at the column.
            let start = self.col.saturating_sub(1);
            let rest: String = src.chars().skip(start).collect();
            let word = || {
                rest.find(|c: char| c.is_whitespace() || c == ':' || c == ',' || c == '}')
                    .unwrap_or(rest.len())
            };
            let len = match self.len {
                0 => word(),
                n => n.min(rest.chars().count()),
            }
            .max(1);
            writeln!(f, "{pad} | {}{}", " ".repeat(start), "^".repeat(len))?;
        }
        if let Some(p) = &self.node_path {
            writeln!(f, "  = node: {p}")?;
        }
        if let Some(h) = &self.help {
            writeln!(f, "  = help: {h}")?;
        }
        Ok(())
    }
}

/// Renders a list of diagnostics, with a closing count.
pub fn render(diags: &[Diagnostic]) -> String {
    let mut out = String::new();
    for d in diags {
        out.push_str(&d.to_string());
        out.push('\n');
    }
    let errors = diags.iter().filter(|d| d.is_error()).count();
    if errors > 0 {
        out.push_str(&format!(
            "{errors} error{} found\n",
            if errors == 1 { "" } else { "s" }
        ));
    }
    out
}

/// Keeps the first [`bt_core::build::MAX_ERRORS`] errors, then one "N more" located at the
/// first left out (the build caps its own errors the same way).
pub fn cap(mut diags: Vec<Diagnostic>) -> Vec<Diagnostic> {
    let max = bt_core::build::MAX_ERRORS;
    let Some(cut) = diags
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_error())
        .nth(max)
        .map(|(i, _)| i)
    else {
        return diags;
    };
    let rest = diags.split_off(cut);
    let more = rest.iter().filter(|d| d.is_error()).count();
    let first = &rest[0];
    let mut d = first.clone();
    d.message = format!(
        "{more} more error{} not shown (the first {max} are listed; the next one is here)",
        if more == 1 { "" } else { "s" }
    );
    d.help = Some(format!(
        "fix these and load again; the first left out was: {}",
        first.message
    ));
    diags.push(d);
    diags
}
