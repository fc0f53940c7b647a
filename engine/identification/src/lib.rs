//! `payload-identification`: excitation trajectories for identifying the end-effector's inertial
//! parameters at the wrist sensor (paper, Section III-D; issue 14 §2).
//!
//! - [`motion`]: the sensor frame's motion from the joints' (`sensor_motion`), and gravity in
//!   the sensor frame, the inputs of [`force_control::regressor`].

pub mod motion;

pub use motion::{
    GRAVITY_IN_BASE, gravity_in_sensor, sensor_motion, sensor_on_flange_axis, sensor_velocity,
};
