//! Where each definition came from in an XML file, so that every error is located at the
//! element or the attribute it is about (`file:line:col`), rendered like the YAML loader's.

use bt_core::{BuildError, SourceRef};
use bt_yaml::{Diagnostic, Severity};
use std::ops::Range;
use std::path::PathBuf;

/// A file read during a load.
#[derive(Debug, Clone)]
pub struct XmlFile {
    /// As the user (or the including file) named it.
    pub display: String,
    pub path: PathBuf,
    pub text: String,
}

/// One attribute of an element, under the field name the core uses for it (`tree` for a
/// SubTree's `ID`, `skip_if` for `_skipIf`, a port's own name).
#[derive(Debug, Clone)]
pub(crate) struct Field {
    pub name: String,
    pub key: Range<usize>,
    pub value: Range<usize>,
    /// Where the reader inserted braces into a script's text (`scripts::from_btcpp`).
    pub inserted: Vec<usize>,
}

#[derive(Debug, Clone)]
struct Place {
    file: usize,
    /// The element's name, just after its `<`.
    at: Range<usize>,
    fields: Vec<Field>,
}

/// Maps the core's opaque [`SourceRef`]s back to elements and attributes.
#[derive(Debug, Clone, Default)]
pub struct XmlSources {
    pub files: Vec<XmlFile>,
    places: Vec<Place>,
}

impl XmlSources {
    pub(crate) fn add_file(&mut self, display: &str, path: PathBuf, text: String) -> usize {
        self.files.push(XmlFile {
            display: display.to_string(),
            path,
            text,
        });
        self.files.len() - 1
    }

    pub(crate) fn add(&mut self, file: usize, at: Range<usize>, fields: Vec<Field>) -> SourceRef {
        self.places.push(Place { file, at, fields });
        SourceRef(self.places.len() as u32 - 1)
    }

    /// The file a definition came from.
    pub fn file_of(&self, src: SourceRef) -> Option<PathBuf> {
        let p = self.places.get(src.0 as usize)?;
        self.files.get(p.file).map(|f| f.path.clone())
    }

    /// An error at a byte range of a file.
    pub(crate) fn at_range(&self, file: usize, range: Range<usize>, message: String) -> Diagnostic {
        let f = &self.files[file];
        let (line, col) = line_col(&f.text, range.start);
        let len = f.text.get(range.clone()).map_or(0, |s| {
            // The caret stays on the first line of a value that spans lines.
            s.lines().next().unwrap_or("").chars().count()
        });
        Diagnostic::error(message, &f.display)
            .at(&f.text, line, col)
            .span(len)
    }

    /// An error about a definition: at its field's value (or name, with `at_key`), or at the
    /// element when the field is not written (a required port left out).
    pub(crate) fn located(
        &self,
        src: SourceRef,
        field: Option<&str>,
        at_key: bool,
        message: String,
    ) -> Diagnostic {
        let Some(p) = self.places.get(src.0 as usize) else {
            let name = self.files.first().map_or("<input>", |f| f.display.as_str());
            return Diagnostic::error(message, name);
        };
        let range = field
            .and_then(|name| p.fields.iter().find(|f| f.name == name))
            .map(|f| {
                // An empty value (`x=""`) is located at its key.
                if at_key || f.value.is_empty() {
                    f.key.clone()
                } else {
                    f.value.clone()
                }
            })
            .unwrap_or_else(|| p.at.clone());
        self.at_range(p.file, range, message)
    }

    pub(crate) fn build_diagnostic(&self, e: &BuildError, severity: Severity) -> Diagnostic {
        let inside = e
            .text_span
            .as_ref()
            .and_then(|span| self.inside_value(e, span));
        let d = match inside {
            Some((file, range)) => self.at_range(file, range, e.message.clone()),
            None => self.located(e.source, e.field.as_deref(), e.at_key, e.message.clone()),
        };
        let mut d = d.help(e.help.clone()).node(&e.path);
        d.severity = severity;
        d
    }
}

impl XmlSources {
    /// The bytes of an attribute value that a script error's span covers, when the value's
    /// text before it has no entity or line break (which would shift the offsets).
    fn inside_value(&self, e: &BuildError, span: &Range<usize>) -> Option<(usize, Range<usize>)> {
        let p = self.places.get(e.source.0 as usize)?;
        let field = p
            .fields
            .iter()
            .find(|f| Some(f.name.as_str()) == e.field.as_deref())?;
        let raw = self.files[p.file].text.get(field.value.clone())?;
        let shift = |o| crate::scripts::shift_back(o, &field.inserted);
        let span = &(shift(span.start)..shift(span.end));
        let before = raw.get(..span.start)?;
        if before.contains(['&', '\n', '\r', '\t']) || span.end > raw.len() {
            return None;
        }
        let start = field.value.start + span.start;
        Some((p.file, start..field.value.start + span.end))
    }
}

/// The 1-based line and column (in characters) of a byte offset.
pub(crate) fn line_col(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (
        1 + before.matches('\n').count(),
        1 + before[line_start..].chars().count(),
    )
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn columns_count_characters_from_one() {
        let t = "ab\n<é x='1'/>";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 3), (2, 1));
        // After the two-byte é.
        assert_eq!(line_col(t, 6), (2, 3));
        assert_eq!(line_col(t, 999), (2, 11));
    }
}
