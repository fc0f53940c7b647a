//! Script text between the two notations for an entry. BT.CPP's script language names an entry
//! by a bare identifier (`door_open && n < 3`); ours also writes `{key}`, which BT.CPP's parser
//! refuses. So the writer writes keys bare and the reader reads every bare name that is not an
//! enum as an entry, as BT.CPP does, by giving it back its braces (`{door_open} && {n} < 3`):
//! the definitions then mean in the core what they mean in BT.CPP, whatever else the tree
//! uses, and export to YAML unchanged.

use bt_core::expr::{self, Written};

/// `text` in BT.CPP's notation: every `{key}` bare, and the legacy bare words of our YAML
/// (`{mode} == insert`: a string) quoted. `is_enum` says which names are script enums. A key
/// that a bare name could not stand for is refused: one that is not a BT.CPP identifier
/// (`{arm.pose}`), `true`/`false`, or an enum's name.
pub fn to_btcpp(text: &str, is_enum: &dyn Fn(&str) -> bool) -> Result<String, String> {
    let quoted = expr::quote_legacy_bare_words(text);
    // A text that does not lex did not load either; the reader reports it where it is.
    let Ok(names) = expr::written_names(&quoted) else {
        return Ok(quoted);
    };
    let mut out = quoted.clone();
    for (how, key, span) in names.into_iter().rev() {
        if how != Written::Braced {
            continue;
        }
        let why = if !is_btcpp_identifier(&key) {
            "is not a BT.CPP script identifier (letters, digits and `_`, not starting with a digit)"
        } else if matches!(key.as_str(), "true" | "false") {
            "is a literal in BT.CPP's scripts"
        } else if is_enum(&key) {
            "is also a script enum, which a bare name means first"
        } else {
            out.replace_range(span.range(), &key);
            continue;
        };
        return Err(format!(
            "the key `{key}` in the script `{text}` {why}, so BT.CPP cannot name it; rename the key"
        ));
    }
    Ok(out)
}

/// `text` as the core reads it: every bare name that is not an enum becomes `{name}`. Also the
/// byte offsets in the result of the braces it inserted, so that an error's span in the new
/// text can be located in the attribute (`shift_back`).
pub(crate) fn from_btcpp(text: &str, is_enum: &dyn Fn(&str) -> bool) -> (String, Vec<usize>) {
    // A text that does not lex is left to the build, which locates the error in it.
    let Ok(names) = expr::written_names(text) else {
        return (text.to_string(), Vec::new());
    };
    let mut out = String::with_capacity(text.len() + 8);
    let mut inserted = Vec::new();
    let mut at = 0;
    for (how, name, span) in names {
        if how != Written::Bare || is_enum(&name) {
            continue;
        }
        let r = span.range();
        out.push_str(&text[at..r.start]);
        inserted.push(out.len());
        out.push('{');
        out.push_str(&name);
        inserted.push(out.len());
        out.push('}');
        at = r.end;
    }
    out.push_str(&text[at..]);
    (out, inserted)
}

/// An offset in a text that [`from_btcpp`] rewrote, as an offset in the text it read.
pub(crate) fn shift_back(offset: usize, inserted: &[usize]) -> usize {
    offset - inserted.iter().filter(|&&p| p < offset).count()
}

fn is_btcpp_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    const NO_ENUMS: &dyn Fn(&str) -> bool = &|_| false;

    #[test]
    fn keys_are_written_bare_and_read_back_braced() {
        let cases = [
            ("{x} == 0", "x == 0"),
            ("!{done} && {n} < 3", "!done && n < 3"),
            ("{mode} == insert", "mode == 'insert'"),
            ("{p}.x > 0.5 && @root_n == 1", "p.x > 0.5 && @root_n == 1"),
            (
                "start := pose(-{e}, 0, 0, 0, 0, 0); w := 2 * e",
                "start := pose(-e, 0, 0, 0, 0, 0); w := 2 * e",
            ),
        ];
        for (ours, theirs) in cases {
            assert_eq!(to_btcpp(ours, NO_ENUMS).unwrap(), theirs);
        }
        let (back, inserted) = from_btcpp("!done && n < 3", NO_ENUMS);
        assert_eq!(back, "!{done} && {n} < 3");
        // `n` is at 9 in the text read, at 11 in the rewritten one.
        assert_eq!(shift_back(11, &inserted), 9);
        assert_eq!(shift_back(back.len(), &inserted), "!done && n < 3".len());
        let (back, _) = from_btcpp(
            "p.x > 0.5 && vec3(1, 2, 3) == v && s == 'a b' && true",
            NO_ENUMS,
        );
        assert_eq!(
            back,
            "{p}.x > 0.5 && vec3(1, 2, 3) == {v} && {s} == 'a b' && true"
        );
        assert_eq!(
            from_btcpp("LEFT == arm", &|n| n == "LEFT").0,
            "LEFT == {arm}"
        );
    }

    #[test]
    fn keys_without_a_btcpp_name_are_refused() {
        let e = to_btcpp("{arm.pose} == 1", NO_ENUMS).unwrap_err();
        assert!(
            e.contains("`arm.pose`") && e.contains("not a BT.CPP script identifier"),
            "{e}"
        );
        let e = to_btcpp("{LEFT} == 1", &|n| n == "LEFT").unwrap_err();
        assert!(e.contains("script enum"), "{e}");
    }
}
