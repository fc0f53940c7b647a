//! Deserialising a configuration *over* a default: the fields a document names replace the
//! default's, the others keep it, at every level. A `sim:` section of a cell file is read this
//! way over [`SimConfig::paper`](crate::SimConfig::paper).
//!
//! This reads straight from the document (a `DeserializeSeed` per field), not through a
//! buffered value, so a parser that knows positions (serde_yaml_ng) reports a misspelt or
//! mistyped field at its own line and column. Unknown fields are refused with the valid names
//! and, for a near miss, a did-you-mean.

use serde::de::{self, DeserializeSeed, Deserializer, Visitor};
use std::fmt;

/// A value a document can be read over.
pub(crate) trait Overlay {
    fn overlay<'de, D: Deserializer<'de>>(&mut self, d: D) -> Result<(), D::Error>;
}

/// The seed that reads one field over its current value.
pub(crate) struct Over<'a, T>(pub &'a mut T);

impl<'de, T: Overlay> DeserializeSeed<'de> for Over<'_, T> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        self.0.overlay(d)
    }
}

/// Values a document replaces whole: numbers, flags, fixed arrays, lists (a list has no
/// default element to merge into).
macro_rules! overlay_by_replacing {
    ($($ty:ty),* $(,)?) => {
        $(impl $crate::overlay::Overlay for $ty {
            fn overlay<'de, D: serde::de::Deserializer<'de>>(
                &mut self,
                d: D,
            ) -> Result<(), D::Error> {
                *self = <$ty as serde::Deserialize>::deserialize(d)?;
                Ok(())
            }
        })*
    };
}
pub(crate) use overlay_by_replacing;

/// A struct read field by field over its current value. `null` (an empty section) changes
/// nothing.
macro_rules! overlay_struct {
    ($ty:ty, $what:literal { $($field:ident),* $(,)? }) => {
        impl $crate::overlay::Overlay for $ty {
            fn overlay<'de, D: serde::de::Deserializer<'de>>(
                &mut self,
                d: D,
            ) -> Result<(), D::Error> {
                const FIELDS: &[&str] = &[$(stringify!($field)),*];
                struct V<'a>(&'a mut $ty);
                impl<'de> serde::de::Visitor<'de> for V<'_> {
                    type Value = ();
                    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                        write!(f, "{} (a map of {})", $what, FIELDS.join(", "))
                    }
                    fn visit_unit<E: serde::de::Error>(self) -> Result<(), E> {
                        Ok(())
                    }
                    fn visit_none<E: serde::de::Error>(self) -> Result<(), E> {
                        Ok(())
                    }
                    fn visit_map<A: serde::de::MapAccess<'de>>(
                        self,
                        mut map: A,
                    ) -> Result<(), A::Error> {
                        let mut seen = [false; FIELDS.len()];
                        while let Some(key) = map.next_key::<$crate::overlay::Key>()? {
                            let index = $crate::overlay::field_index(&key.0, FIELDS)?;
                            if std::mem::replace(&mut seen[index], true) {
                                return Err(serde::de::Error::duplicate_field(FIELDS[index]));
                            }
                            match FIELDS[index] {
                                $(stringify!($field) => map.next_value_seed(
                                    $crate::overlay::Over(&mut self.0.$field),
                                )?,)*
                                _ => unreachable!("field_index returns an index into FIELDS"),
                            }
                        }
                        Ok(())
                    }
                }
                // `any`, not `map`: a null (an empty section) reaches `visit_unit`.
                d.deserialize_any(V(self))
            }
        }
    };
}
pub(crate) use overlay_struct;

/// A map key as text (YAML keys may be numbers or flags; a field name is text).
pub(crate) struct Key(pub String);

impl<'de> serde::Deserialize<'de> for Key {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct K;
        impl Visitor<'_> for K {
            type Value = Key;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a field name")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Key, E> {
                Ok(Key(v.to_string()))
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Key, E> {
                Ok(Key(v.to_string()))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Key, E> {
                Ok(Key(v.to_string()))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Key, E> {
                Ok(Key(v.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Key, E> {
                Ok(Key(v.to_string()))
            }
            fn visit_unit<E: de::Error>(self) -> Result<Key, E> {
                Ok(Key("null".into()))
            }
        }
        d.deserialize_any(K)
    }
}

/// Where `key` is in `fields`, or the error a derived `deny_unknown_fields` struct gives, with
/// a did-you-mean for a name one or two edits away.
pub(crate) fn field_index<E: de::Error>(
    key: &str,
    fields: &'static [&'static str],
) -> Result<usize, E> {
    if let Some(i) = fields.iter().position(|f| *f == key) {
        return Ok(i);
    }
    let near = fields
        .iter()
        .map(|f| (edit_distance(key, f), *f))
        .filter(|(d, f)| *d <= 2 && *d < f.len())
        .min();
    Err(match near {
        Some((_, f)) => E::custom(format!(
            "unknown field `{key}` (did you mean `{f}`?), expected one of {}",
            list(fields)
        )),
        None => E::unknown_field(key, fields),
    })
}

fn list(fields: &[&str]) -> String {
    fields
        .iter()
        .map(|f| format!("`{f}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Levenshtein distance over chars (field names are short).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (diag + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// `base` with a document read over it: a whole configuration from a partial document.
pub(crate) fn over<'de, T: Overlay, D: Deserializer<'de>>(
    mut base: T,
    d: D,
) -> Result<T, D::Error> {
    base.overlay(d)?;
    Ok(base)
}

#[cfg(test)]
mod tests {
    use super::edit_distance;

    #[test]
    fn edit_distance_counts_single_edits() {
        assert_eq!(edit_distance("grasp_tilt", "grasp_tilt"), 0);
        assert_eq!(edit_distance("grasp_tlit", "grasp_tilt"), 2);
        assert_eq!(edit_distance("control_perod", "control_period"), 1);
        assert_eq!(edit_distance("", "ab"), 2);
    }
}
