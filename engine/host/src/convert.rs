//! Conversions between the ABI's plain types and nalgebra / bt-core values.

use bt_core::{Value, ValueType};
use bt_plugin_api::PortValue;
use bt_plugin_api::abi::{BtPose, BtQuat, BtVec3, BtWrench};
use driver_api::{Pose, Wrench};
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};

pub fn pose_to_bt(p: &Pose) -> BtPose {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    BtPose {
        position: BtVec3::new(t.x, t.y, t.z),
        orientation: BtQuat {
            w: q.w,
            x: q.i,
            y: q.j,
            z: q.k,
        },
    }
}

/// `None` for a non-finite pose or a zero quaternion; the quaternion is normalised.
pub fn pose_from_bt(p: &BtPose) -> Option<Pose> {
    if !p.is_finite() {
        return None;
    }
    let q = Quaternion::new(
        p.orientation.w,
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
    );
    if q.norm() < 1e-9 {
        return None;
    }
    Some(Pose::from_parts(
        Translation3::new(p.position.x, p.position.y, p.position.z),
        UnitQuaternion::from_quaternion(q),
    ))
}

pub fn vec3_to_bt(v: &Vector3<f64>) -> BtVec3 {
    BtVec3::new(v.x, v.y, v.z)
}

pub fn vec3_from_bt(v: &BtVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub fn wrench_to_bt(w: &Wrench) -> BtWrench {
    BtWrench {
        force: vec3_to_bt(&w.force),
        torque: vec3_to_bt(&w.torque),
    }
}

/// A core value as a plugin port value (`None` for lists, which v1 does not carry).
pub fn value_to_port(v: &Value) -> Option<PortValue> {
    Some(match v {
        Value::Bool(b) => PortValue::Bool(*b),
        Value::Int(i) => PortValue::Int(*i),
        Value::Float(f) => PortValue::Float(*f),
        Value::String(s) => PortValue::String(s.to_string()),
        Value::Vec3(x) => PortValue::Vec3(vec3_to_bt(x)),
        Value::Pose(p) => PortValue::Pose(pose_to_bt(p)),
        Value::Wrench(w) => PortValue::Wrench(wrench_to_bt(&Wrench::from_vector6(w))),
        Value::List(_) => return None,
    })
}

/// A plugin port value as a core value.
pub fn port_to_value(v: &PortValue) -> Option<Value> {
    Some(match v {
        PortValue::Bool(b) => Value::Bool(*b),
        PortValue::Int(i) => Value::Int(*i),
        PortValue::Float(f) => Value::Float(*f),
        PortValue::String(s) => Value::string(s),
        PortValue::Vec3(x) => Value::Vec3(vec3_from_bt(x)),
        PortValue::Pose(p) => Value::Pose(pose_from_bt(p)?),
        PortValue::Wrench(w) => Value::Wrench(nalgebra::Vector6::from_column_slice(&w.to_array())),
    })
}

/// The core type of a plugin port type.
pub fn port_type(t: bt_plugin_api::PortType) -> ValueType {
    use bt_plugin_api::PortType as P;
    match t {
        P::Bool => ValueType::BOOL,
        P::Int => ValueType::INT,
        P::Float => ValueType::FLOAT,
        P::String => ValueType::STRING,
        P::Vec3 => ValueType::VEC3,
        P::Pose => ValueType::POSE,
        P::Wrench => ValueType::WRENCH,
    }
}
