//! A tree file's text before it is parsed: read as UTF-8 (a bad byte is located), then
//! refused for control characters or flow nesting the parser would choke on.

use crate::diag::Diagnostic;
use std::path::Path;

/// The deepest YAML nesting serde_yaml_ng parses (a fixed limit inside it).
pub const MAX_YAML_DEPTH: usize = 128;
/// Roughly how many nested nodes that is: a node in `children:` is three YAML levels (the list,
/// the `Kind:` mapping, its fields' mapping).
pub const MAX_TREE_DEPTH: usize = MAX_YAML_DEPTH / 3;

/// Why a tree file could not be read.
#[derive(Debug)]
pub enum ReadError {
    Io(std::io::Error),
    /// Not UTF-8: a located diagnostic (its file is filled in by the caller).
    Text(Box<Diagnostic>),
}

/// Reads a tree file; text that is not UTF-8 is refused at its line and column.
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    let bytes = std::fs::read(path).map_err(ReadError::Io)?;
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let bad = e.utf8_error().valid_up_to();
        let line_start = bytes[..bad]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let line = 1 + bytes[..bad].iter().filter(|&&b| b == b'\n').count();
        let col = 1 + String::from_utf8_lossy(&bytes[line_start..bad])
            .chars()
            .count();
        let line_end = bytes[bad..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| bad + i);
        let mut d = Diagnostic::error(
            format!(
                "the file is not UTF-8: byte 0x{:02X} is not valid here",
                bytes[bad]
            ),
            "",
        )
        .help(Some(
            "save the file as UTF-8 (a byte like 0xE9 alone is Latin-1 `é`)".into(),
        ));
        d.line = line;
        d.col = col;
        d.source_line = Some(String::from_utf8_lossy(&bytes[line_start..line_end]).into_owned());
        ReadError::Text(Box::new(d))
    })
}

/// The first character YAML does not allow in a file (NUL and other C0 controls but tab and
/// line breaks, DEL, U+FFFE/U+FFFF), located.
pub(crate) fn control_character(text: &str, display: &str) -> Option<Diagnostic> {
    let (at, c) = text.char_indices().find(|&(_, c)| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r'))
            || c == '\u{7f}'
            || c == '\u{fffe}'
            || c == '\u{ffff}'
    })?;
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = 1 + text[..at].matches('\n').count();
    let col = 1 + text[line_start..at].chars().count();
    let name = if c == '\0' { " (NUL)" } else { "" };
    Some(
        Diagnostic::error(
            format!(
                "the control character U+{:04X}{name} is not allowed in a tree file",
                c as u32
            ),
            display,
        )
        .at(text, line, col)
        .help(Some("remove it; a binary or corrupted file?".into())),
    )
}

/// Flow collections (`{...}`, `[...]`) nested past [`MAX_YAML_DEPTH`], found in one linear scan
/// before parsing: the YAML scanner takes time quadratic in that depth before its own limit
/// trips (100,000 levels took 375 s). Quotes and comments are skipped; being approximate only
/// makes the scan miss a case, which the parser's limit then catches.
pub(crate) fn flow_too_deep(text: &str, display: &str) -> Option<Diagnostic> {
    let (mut depth, mut quote, mut comment, mut prev) = (0usize, None::<char>, false, '\n');
    for (at, c) in text.char_indices() {
        match (quote, comment, c) {
            (_, true, '\n') => comment = false,
            (_, true, _) => {}
            (Some('"'), _, '"') if prev != '\\' => quote = None,
            (Some('\''), _, '\'') => quote = None,
            (Some(_), _, _) => {}
            (None, _, '"' | '\'') => quote = Some(c),
            (None, _, '#') if prev.is_whitespace() => comment = true,
            (None, _, '{' | '[') => {
                depth += 1;
                if depth > MAX_YAML_DEPTH {
                    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
                    let line = 1 + text[..at].matches('\n').count();
                    let col = 1 + text[line_start..at].chars().count();
                    return Some(too_deep(text, display, Some((line, col))));
                }
            }
            (None, _, '}' | ']') => depth = depth.saturating_sub(1),
            _ => {}
        }
        prev = c;
    }
    None
}

/// The diagnostic for a file nested past [`MAX_YAML_DEPTH`], at `at` (line, column) if known.
pub(crate) fn too_deep(text: &str, display: &str, at: Option<(usize, usize)>) -> Diagnostic {
    let mut d = Diagnostic::error(
        format!(
            "the file nests deeper than {MAX_YAML_DEPTH} levels of YAML \
             (about {MAX_TREE_DEPTH} nested nodes)"
        ),
        display,
    );
    if let Some((line, col)) = at {
        d = d.at(text, line, col);
    }
    d.help(Some(
        "move deep branches into trees of their own and use them with `SubTree: {tree: ...}`"
            .into(),
    ))
}
