//! Device traits and value types shared by every driver (mock, sim, real).
//!
//! Units are SI throughout: metres, radians, newtons, newton-metres, seconds.
//! nalgebra is the math of every public type here.

mod values;

pub use values::*;
