//! Typed blackboard values, their types, and the conversion of file literals into them.
//!
//! Literals from tree files are converted once, at load, into a [`Value`] of the port's declared
//! [`ValueType`]. A mismatch is a load error, never a runtime surprise.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3, Vector6};
use std::fmt;
use std::sync::Arc;

/// The element types a value (or a list element) can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScalarType {
    Bool,
    Int,
    Float,
    String,
    /// A 3-vector `[x, y, z]` (m, or whatever the port documents).
    Vec3,
    /// A rigid-body pose: position (m) and orientation.
    Pose,
    /// A wrench `[fx, fy, fz, tx, ty, tz]` (N, N·m).
    Wrench,
}

/// The declared type of a port or blackboard entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ValueType {
    Scalar(ScalarType),
    List(ScalarType),
    /// Accepts any value; the entry's type is fixed by the first typed use.
    Any,
}

impl ValueType {
    pub const BOOL: ValueType = ValueType::Scalar(ScalarType::Bool);
    pub const INT: ValueType = ValueType::Scalar(ScalarType::Int);
    pub const FLOAT: ValueType = ValueType::Scalar(ScalarType::Float);
    pub const STRING: ValueType = ValueType::Scalar(ScalarType::String);
    pub const VEC3: ValueType = ValueType::Scalar(ScalarType::Vec3);
    pub const POSE: ValueType = ValueType::Scalar(ScalarType::Pose);
    pub const WRENCH: ValueType = ValueType::Scalar(ScalarType::Wrench);

    /// The name used in tree files and schemas: `float`, `list<pose>`, ...
    pub fn name(self) -> String {
        match self {
            ValueType::Scalar(s) => s.name().to_string(),
            ValueType::List(s) => format!("list<{}>", s.name()),
            ValueType::Any => "any".to_string(),
        }
    }

    /// Parses a type name as written in a subtree's port declarations.
    pub fn parse(s: &str) -> Option<ValueType> {
        let s = s.trim();
        if s == "any" {
            return Some(ValueType::Any);
        }
        if let Some(inner) = s.strip_prefix("list<").and_then(|r| r.strip_suffix('>')) {
            return ScalarType::parse(inner).map(ValueType::List);
        }
        ScalarType::parse(s).map(ValueType::Scalar)
    }

    /// Every type name accepted by [`ValueType::parse`], for "did you mean" hints.
    pub fn all_names() -> Vec<String> {
        let mut v: Vec<String> = ScalarType::ALL
            .iter()
            .map(|s| s.name().to_string())
            .collect();
        v.extend(
            ScalarType::ALL
                .iter()
                .map(|s| format!("list<{}>", s.name())),
        );
        v.push("any".into());
        v
    }

    /// Whether a value of type `self` can be stored in an entry of type `other`.
    pub fn compatible_with(self, other: ValueType) -> bool {
        self == other || self == ValueType::Any || other == ValueType::Any
    }
}

impl fmt::Display for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl ScalarType {
    pub const ALL: [ScalarType; 7] = [
        ScalarType::Bool,
        ScalarType::Int,
        ScalarType::Float,
        ScalarType::String,
        ScalarType::Vec3,
        ScalarType::Pose,
        ScalarType::Wrench,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ScalarType::Bool => "bool",
            ScalarType::Int => "int",
            ScalarType::Float => "float",
            ScalarType::String => "string",
            ScalarType::Vec3 => "vec3",
            ScalarType::Pose => "pose",
            ScalarType::Wrench => "wrench",
        }
    }

    pub fn parse(s: &str) -> Option<ScalarType> {
        ScalarType::ALL.into_iter().find(|t| t.name() == s)
    }
}

/// A typed blackboard value. Cloning never allocates: strings and lists are shared.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Float(f64),
    String(Arc<str>),
    Vec3(Vector3<f64>),
    Pose(Isometry3<f64>),
    /// `[fx, fy, fz, tx, ty, tz]`.
    Wrench(Vector6<f64>),
    List(Arc<[Value]>),
}

impl Value {
    pub fn value_type(&self) -> ValueType {
        match self {
            Value::Bool(_) => ValueType::BOOL,
            Value::Int(_) => ValueType::INT,
            Value::Float(_) => ValueType::FLOAT,
            Value::String(_) => ValueType::STRING,
            Value::Vec3(_) => ValueType::VEC3,
            Value::Pose(_) => ValueType::POSE,
            Value::Wrench(_) => ValueType::WRENCH,
            Value::List(items) => match items.first().map(Value::value_type) {
                Some(ValueType::Scalar(s)) => ValueType::List(s),
                // An empty list, or a malformed nested list, matches any list.
                _ => ValueType::Any,
            },
        }
    }

    pub fn string(s: &str) -> Value {
        Value::String(Arc::from(s))
    }

    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Value::Bool(b) => Some(*b),
            _ => None,
        }
    }

    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(*i),
            _ => None,
        }
    }

    /// Floats, and integers widened to floats.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Float(f) => Some(*f),
            Value::Int(i) => Some(*i as f64),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_vec3(&self) -> Option<Vector3<f64>> {
        match self {
            Value::Vec3(v) => Some(*v),
            _ => None,
        }
    }

    pub fn as_pose(&self) -> Option<Isometry3<f64>> {
        match self {
            Value::Pose(p) => Some(*p),
            _ => None,
        }
    }

    pub fn as_wrench(&self) -> Option<Vector6<f64>> {
        match self {
            Value::Wrench(w) => Some(*w),
            _ => None,
        }
    }

    pub fn as_list(&self) -> Option<&[Value]> {
        match self {
            Value::List(l) => Some(l),
            _ => None,
        }
    }

    /// Loose equality used by Switch and comparisons: numbers compare by value across int and
    /// float, everything else by type and value.
    pub fn loosely_equals(&self, other: &Value) -> bool {
        match (self.as_f64(), other.as_f64()) {
            (Some(a), Some(b)) => a == b,
            _ => self == other,
        }
    }

    /// Converts a file literal into a value of the given type.
    pub fn from_literal(lit: &Literal, ty: ValueType) -> Result<Value, ConvertError> {
        match ty {
            ValueType::Any => Ok(infer(lit)?),
            ValueType::Scalar(s) => scalar_from_literal(lit, s),
            ValueType::List(s) => match lit {
                Literal::List(items) => {
                    let mut out = Vec::with_capacity(items.len());
                    for (i, item) in items.iter().enumerate() {
                        out.push(scalar_from_literal(item, s).map_err(|e| ConvertError {
                            expected: format!("{} (in element {i})", e.expected),
                            found: e.found,
                        })?);
                    }
                    Ok(Value::List(out.into()))
                }
                other => Err(ConvertError::new(ty.name(), other)),
            },
        }
    }

    /// The value as a file literal, for writing tree files and JSON.
    pub fn to_literal(&self) -> Literal {
        match self {
            Value::Bool(b) => Literal::Bool(*b),
            Value::Int(i) => Literal::Int(*i),
            Value::Float(f) => Literal::Float(*f),
            Value::String(s) => Literal::Str(s.to_string()),
            Value::Vec3(v) => Literal::List(v.iter().map(|x| Literal::Float(*x)).collect()),
            Value::Pose(p) => {
                let t = p.translation.vector;
                let q = p.rotation.quaternion();
                Literal::Map(vec![
                    (
                        "position".into(),
                        Literal::List(t.iter().map(|x| Literal::Float(*x)).collect()),
                    ),
                    (
                        "quat_wxyz".into(),
                        Literal::List(
                            [q.w, q.i, q.j, q.k]
                                .iter()
                                .map(|x| Literal::Float(*x))
                                .collect(),
                        ),
                    ),
                ])
            }
            Value::Wrench(w) => Literal::List(w.iter().map(|x| Literal::Float(*x)).collect()),
            Value::List(items) => Literal::List(items.iter().map(Value::to_literal).collect()),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{x}"),
            Value::String(s) => write!(f, "{s}"),
            Value::Vec3(v) => write!(f, "[{}, {}, {}]", v.x, v.y, v.z),
            Value::Pose(p) => {
                let t = p.translation.vector;
                let (r, pi, y) = p.rotation.euler_angles();
                write!(
                    f,
                    "{{xyz: [{:.4}, {:.4}, {:.4}], rpy: [{:.4}, {:.4}, {:.4}]}}",
                    t.x, t.y, t.z, r, pi, y
                )
            }
            Value::Wrench(w) => write!(
                f,
                "[{}, {}, {}, {}, {}, {}]",
                w[0], w[1], w[2], w[3], w[4], w[5]
            ),
            Value::List(items) => {
                f.write_str("[")?;
                for (i, it) in items.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{it}")?;
                }
                f.write_str("]")
            }
        }
    }
}

/// A value as written in a tree file, before it is given a type.
#[derive(Debug, Clone, PartialEq)]
pub enum Literal {
    Null,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    List(Vec<Literal>),
    Map(Vec<(String, Literal)>),
}

impl Literal {
    /// A short description for error messages: `a string "abc"`, `a list of 2 elements`.
    pub fn describe(&self) -> String {
        match self {
            Literal::Null => "null".into(),
            Literal::Bool(b) => format!("a bool `{b}`"),
            Literal::Int(i) => format!("an int `{i}`"),
            Literal::Float(x) => format!("a float `{x}`"),
            Literal::Str(s) => format!("a string \"{s}\""),
            Literal::List(l) => format!("a list of {} elements", l.len()),
            Literal::Map(m) => {
                let keys: Vec<&str> = m.iter().map(|(k, _)| k.as_str()).collect();
                format!("a map with keys [{}]", keys.join(", "))
            }
        }
    }

    fn as_number(&self) -> Option<f64> {
        match self {
            Literal::Int(i) => Some(*i as f64),
            Literal::Float(f) => Some(*f),
            _ => None,
        }
    }

    fn numbers<const N: usize>(&self) -> Option<[f64; N]> {
        let Literal::List(items) = self else {
            return None;
        };
        if items.len() != N {
            return None;
        }
        let mut out = [0.0; N];
        for (o, it) in out.iter_mut().zip(items) {
            *o = it.as_number()?;
        }
        Some(out)
    }

    fn get(&self, key: &str) -> Option<&Literal> {
        match self {
            Literal::Map(m) => m.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
}

/// A literal that does not fit the type it was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expected {expected}, found {found}")]
pub struct ConvertError {
    pub expected: String,
    pub found: String,
}

impl ConvertError {
    fn new(expected: impl Into<String>, found: &Literal) -> Self {
        Self {
            expected: expected.into(),
            found: found.describe(),
        }
    }
}

const POSE_FORMS: &str = "a pose: [x, y, z, roll, pitch, yaw] or {position: [x, y, z], rpy: [r, p, y]} or {position: [x, y, z], quat_wxyz: [w, x, y, z]} or quat_xyzw";

/// The first NaN or infinity inside a vector, wrench or pose literal: where (`index 1`,
/// `position[2]`) and the value.
fn non_finite(lit: &Literal) -> Option<(String, f64)> {
    match lit {
        Literal::Float(x) if !x.is_finite() => Some((String::new(), *x)),
        Literal::List(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, it)| non_finite(it).map(|(at, x)| (format!("[{i}]{at}"), x))),
        Literal::Map(m) => m
            .iter()
            .find_map(|(k, v)| non_finite(v).map(|(at, x)| (format!("{k}{at}"), x))),
        _ => None,
    }
}

fn scalar_from_literal(lit: &Literal, ty: ScalarType) -> Result<Value, ConvertError> {
    let err = |expected: &str| ConvertError::new(expected, lit);
    if matches!(ty, ScalarType::Vec3 | ScalarType::Wrench | ScalarType::Pose)
        && let Some((at, x)) = non_finite(lit)
    {
        let at = match at.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
            Some(i) if i.bytes().all(|b| b.is_ascii_digit()) => format!("index {i}"),
            _ => format!("`{at}`"),
        };
        let what = match ty {
            ScalarType::Vec3 => "a 3-vector [x, y, z]",
            ScalarType::Wrench => "a wrench",
            _ => "a pose",
        };
        return Err(ConvertError {
            expected: format!("{what} of finite numbers"),
            found: format!("the non-finite number `{x}` at {at}"),
        });
    }
    match ty {
        ScalarType::Bool => match lit {
            Literal::Bool(b) => Ok(Value::Bool(*b)),
            _ => Err(err("a bool (true or false)")),
        },
        ScalarType::Int => match lit {
            Literal::Int(i) => Ok(Value::Int(*i)),
            _ => Err(err("an int")),
        },
        ScalarType::Float => match lit.as_number() {
            Some(x) if x.is_finite() => Ok(Value::Float(x)),
            _ => Err(err("a finite float")),
        },
        ScalarType::String => match lit {
            Literal::Str(s) => Ok(Value::string(s)),
            // Plain YAML scalars like `left` are strings already; numbers stay numbers.
            _ => Err(err("a string")),
        },
        ScalarType::Vec3 => lit
            .numbers::<3>()
            .filter(|v| v.iter().all(|x| x.is_finite()))
            .map(|[x, y, z]| Value::Vec3(Vector3::new(x, y, z)))
            .ok_or_else(|| err("a 3-vector [x, y, z]")),
        ScalarType::Wrench => {
            if let Some(v) = lit.numbers::<6>() {
                return Ok(Value::Wrench(Vector6::from_column_slice(&v)));
            }
            let f = lit.get("force").and_then(Literal::numbers::<3>);
            let t = lit.get("torque").and_then(Literal::numbers::<3>);
            match (lit, f, t) {
                (Literal::Map(m), f, t) if f.is_some() || t.is_some() => {
                    if let Some((k, _)) = m.iter().find(|(k, _)| k != "force" && k != "torque") {
                        return Err(ConvertError {
                            expected: "a wrench map with keys force and torque".into(),
                            found: format!("key `{k}`"),
                        });
                    }
                    let f = f.unwrap_or([0.0; 3]);
                    let t = t.unwrap_or([0.0; 3]);
                    Ok(Value::Wrench(Vector6::new(
                        f[0], f[1], f[2], t[0], t[1], t[2],
                    )))
                }
                _ => Err(err(
                    "a wrench: [fx, fy, fz, tx, ty, tz] or {force: [..], torque: [..]}",
                )),
            }
        }
        ScalarType::Pose => pose_from_literal(lit).ok_or_else(|| err(POSE_FORMS)),
    }
}

fn pose_from_literal(lit: &Literal) -> Option<Value> {
    let iso = |p: [f64; 3], q: UnitQuaternion<f64>| {
        Value::Pose(Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            q,
        ))
    };
    if let Some([x, y, z, r, p, yaw]) = lit.numbers::<6>() {
        return Some(iso([x, y, z], UnitQuaternion::from_euler_angles(r, p, yaw)));
    }
    let Literal::Map(m) = lit else {
        return None;
    };
    let known = ["position", "rpy", "quat_wxyz", "quat_xyzw"];
    if m.iter().any(|(k, _)| !known.contains(&k.as_str())) {
        return None;
    }
    let pos = match lit.get("position") {
        Some(p) => p.numbers::<3>()?,
        None => [0.0; 3],
    };
    let orientations = ["rpy", "quat_wxyz", "quat_xyzw"]
        .iter()
        .filter(|k| lit.get(k).is_some())
        .count();
    if orientations > 1 {
        return None;
    }
    let rot = if let Some(rpy) = lit.get("rpy") {
        let [r, p, y] = rpy.numbers::<3>()?;
        UnitQuaternion::from_euler_angles(r, p, y)
    } else if let Some(q) = lit.get("quat_wxyz") {
        let [w, x, y, z] = q.numbers::<4>()?;
        unit_quat(w, x, y, z)?
    } else if let Some(q) = lit.get("quat_xyzw") {
        let [x, y, z, w] = q.numbers::<4>()?;
        unit_quat(w, x, y, z)?
    } else {
        UnitQuaternion::identity()
    };
    if !pos.iter().all(|x| x.is_finite()) {
        return None;
    }
    Some(iso(pos, rot))
}

fn unit_quat(w: f64, x: f64, y: f64, z: f64) -> Option<UnitQuaternion<f64>> {
    let q = Quaternion::new(w, x, y, z);
    let n = q.norm();
    // A quaternion far from unit length is a typo, not something to normalise silently.
    if !n.is_finite() || (n - 1.0).abs() > 1e-3 {
        return None;
    }
    Some(UnitQuaternion::new_normalize(q))
}

/// Infers a value from an untyped literal (for `any` ports and `--set` on new keys).
fn infer(lit: &Literal) -> Result<Value, ConvertError> {
    match lit {
        Literal::Bool(b) => Ok(Value::Bool(*b)),
        Literal::Int(i) => Ok(Value::Int(*i)),
        Literal::Float(f) => Ok(Value::Float(*f)),
        Literal::Str(s) => Ok(Value::string(s)),
        Literal::List(items) => {
            let vals = items.iter().map(infer).collect::<Result<Vec<_>, _>>()?;
            if let Some(first) = vals.first() {
                let t = first.value_type();
                if vals.iter().any(|v| v.value_type() != t) {
                    return Err(ConvertError::new(
                        "a list whose elements share one type",
                        lit,
                    ));
                }
            }
            Ok(Value::List(vals.into()))
        }
        Literal::Map(_) => pose_from_literal(lit)
            .or_else(|| scalar_from_literal(lit, ScalarType::Wrench).ok())
            .ok_or_else(|| ConvertError::new("a value of a known type", lit)),
        Literal::Null => Err(ConvertError::new("a value", lit)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_in_a_vector_pose_or_wrench_is_named_with_its_index() {
        let f = Literal::Float;
        let v = Literal::List(vec![Literal::Int(1), f(f64::NAN), Literal::Int(0)]);
        let e = Value::from_literal(&v, ValueType::VEC3)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`NaN` at index 1"), "{e}");
        let p = Literal::List(vec![
            f(0.0),
            f(0.0),
            f(0.0),
            f(0.0),
            f(f64::INFINITY),
            f(0.0),
        ]);
        let e = Value::from_literal(&p, ValueType::POSE)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`inf` at index 4"), "{e}");
        // These were accepted: a NaN orientation and a NaN wrench.
        let m = Literal::Map(vec![
            ("position".into(), Literal::List(vec![f(0.0); 3])),
            (
                "rpy".into(),
                Literal::List(vec![f(0.0), f(f64::NAN), f(0.0)]),
            ),
        ]);
        let e = Value::from_literal(&m, ValueType::POSE)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at `rpy[1]`"), "{e}");
        let w = Literal::List(vec![f(0.0), f(0.0), f(f64::NAN), f(0.0), f(0.0), f(0.0)]);
        let e = Value::from_literal(&w, ValueType::WRENCH)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at index 2"), "{e}");
    }

    #[test]
    fn floats_accept_ints_but_not_strings() {
        assert_eq!(
            Value::from_literal(&Literal::Int(5), ValueType::FLOAT),
            Ok(Value::Float(5.0))
        );
        let e = Value::from_literal(&Literal::Str("5".into()), ValueType::FLOAT).unwrap_err();
        assert!(e.to_string().contains("found a string \"5\""), "{e}");
    }

    #[test]
    fn pose_forms_agree() {
        let list = Literal::List(
            [0.1, 0.2, 0.3, 0.0, 0.0, std::f64::consts::FRAC_PI_2]
                .map(Literal::Float)
                .to_vec(),
        );
        let map = Literal::Map(vec![
            (
                "position".into(),
                Literal::List([0.1, 0.2, 0.3].map(Literal::Float).to_vec()),
            ),
            (
                "quat_xyzw".into(),
                Literal::List(
                    [
                        0.0,
                        0.0,
                        std::f64::consts::FRAC_1_SQRT_2,
                        std::f64::consts::FRAC_1_SQRT_2,
                    ]
                    .map(Literal::Float)
                    .to_vec(),
                ),
            ),
        ]);
        let a = Value::from_literal(&list, ValueType::POSE)
            .unwrap()
            .as_pose()
            .unwrap();
        let b = Value::from_literal(&map, ValueType::POSE)
            .unwrap()
            .as_pose()
            .unwrap();
        assert!((a.rotation.angle_to(&b.rotation)).abs() < 1e-9);
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
    }

    #[test]
    fn non_unit_quaternion_is_rejected() {
        let map = Literal::Map(vec![(
            "quat_wxyz".into(),
            Literal::List([1.0, 1.0, 0.0, 0.0].map(Literal::Float).to_vec()),
        )]);
        assert!(Value::from_literal(&map, ValueType::POSE).is_err());
    }

    #[test]
    fn list_element_errors_name_the_element() {
        let lit = Literal::List(vec![Literal::Int(1), Literal::Str("x".into())]);
        let e = Value::from_literal(&lit, ValueType::List(ScalarType::Int)).unwrap_err();
        assert!(e.expected.contains("element 1"), "{e}");
    }

    #[test]
    fn type_names_round_trip() {
        for name in ValueType::all_names() {
            assert_eq!(ValueType::parse(&name).unwrap().name(), name);
        }
    }
}
