//! The JSON encoding of port values in a node's configuration.
//!
//! bool, int, float and string are themselves; vec3 is `[x, y, z]`; wrench is
//! `[fx, fy, fz, tx, ty, tz]`; pose is `{"position": [x, y, z], "quat_wxyz": [w, x, y, z]}`.

use crate::math::{Pose, Quat, Vec3, Wrench};
use crate::primitive::{PortType, PortValue};
use serde_json::{Value as J, json};

fn nums<const N: usize>(v: &J) -> Option<[f64; N]> {
    let a = v.as_array()?;
    if a.len() != N {
        return None;
    }
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64()?;
    }
    Some(out)
}

/// Decodes a value of type `ty`.
pub fn value_from_json(v: &J, ty: PortType) -> Option<PortValue> {
    Some(match ty {
        PortType::Bool => PortValue::Bool(v.as_bool()?),
        PortType::Int => PortValue::Int(v.as_i64()?),
        PortType::Float => PortValue::Float(v.as_f64()?),
        PortType::String => PortValue::String(v.as_str()?.to_string()),
        PortType::Vec3 => {
            let [x, y, z] = nums::<3>(v)?;
            PortValue::Vec3(Vec3::new(x, y, z))
        }
        PortType::Wrench => PortValue::Wrench(Wrench::from_array(nums::<6>(v)?)),
        PortType::Pose => {
            let [x, y, z] = nums::<3>(v.get("position")?)?;
            let [w, qx, qy, qz] = nums::<4>(v.get("quat_wxyz")?)?;
            PortValue::Pose(Pose::new(
                Vec3::new(x, y, z),
                Quat {
                    w,
                    x: qx,
                    y: qy,
                    z: qz,
                },
            ))
        }
    })
}

/// Encodes a value.
pub fn value_to_json(v: &PortValue) -> J {
    match v {
        PortValue::Bool(b) => json!(b),
        PortValue::Int(i) => json!(i),
        PortValue::Float(f) => json!(f),
        PortValue::String(s) => json!(s),
        PortValue::Vec3(x) => json!(x.to_array()),
        PortValue::Wrench(w) => json!(w.to_array()),
        PortValue::Pose(p) => json!({
            "position": p.position.to_array(),
            "quat_wxyz": [p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let vals = [
            PortValue::Bool(true),
            PortValue::Int(-3),
            PortValue::Float(0.25),
            PortValue::String("left".into()),
            PortValue::Vec3(Vec3::new(1.0, 2.0, 3.0)),
            PortValue::Wrench(Wrench::from_array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])),
            PortValue::Pose(Pose::from_xyz_rpy([0.1, 0.2, 0.3], [0.0, 0.0, 1.0])),
        ];
        for v in vals {
            assert_eq!(value_from_json(&value_to_json(&v), v.port_type()), Some(v));
        }
        assert_eq!(value_from_json(&json!("x"), PortType::Float), None);
    }
}
