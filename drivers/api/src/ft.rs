//! Six-axis force/torque sensor.

use crate::error::DeviceError;
use crate::values::{Timestamp, Wrench};
use nalgebra::{Vector3, Vector6};
use std::fmt;
use std::time::Duration;

/// A set of wrench axes, in the order `fx fy fz tx ty tz` (bit 0 = fx).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct AxisMask(pub u8);

impl AxisMask {
    pub const NONE: AxisMask = AxisMask(0);
    pub const FX: AxisMask = AxisMask(1);
    pub const FY: AxisMask = AxisMask(1 << 1);
    pub const FZ: AxisMask = AxisMask(1 << 2);
    pub const TX: AxisMask = AxisMask(1 << 3);
    pub const TY: AxisMask = AxisMask(1 << 4);
    pub const TZ: AxisMask = AxisMask(1 << 5);
    pub const ALL: AxisMask = AxisMask(0b11_1111);
    const NAMES: [&'static str; 6] = ["fx", "fy", "fz", "tx", "ty", "tz"];

    /// The mask of axis `i` (0 = fx .. 5 = tz).
    pub const fn axis(i: usize) -> AxisMask {
        AxisMask(1 << i)
    }

    pub const fn contains(self, other: AxisMask) -> bool {
        self.0 & other.0 == other.0
    }

    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    pub const fn union(self, other: AxisMask) -> AxisMask {
        AxisMask(self.0 | other.0)
    }
}

impl std::ops::BitOr for AxisMask {
    type Output = AxisMask;
    fn bitor(self, rhs: AxisMask) -> AxisMask {
        self.union(rhs)
    }
}

impl fmt::Display for AxisMask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return f.write_str("none");
        }
        let mut first = true;
        for (i, name) in Self::NAMES.iter().enumerate() {
            if self.contains(Self::axis(i)) {
                if !first {
                    f.write_str(",")?;
                }
                f.write_str(name)?;
                first = false;
            }
        }
        Ok(())
    }
}

/// Health of one reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SensorStatus {
    #[default]
    Ok,
    /// These axes are at or beyond range; their values are clipped.
    Saturated(AxisMask),
    /// The sensor has stopped producing new samples; the reading repeats the last one.
    Stale,
}

/// One timestamped, biased wrench in the sensor frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchReading {
    pub wrench: Wrench,
    /// Sample time on the injected clock.
    pub stamp: Timestamp,
    pub status: SensorStatus,
}

impl WrenchReading {
    /// Age of the sample at `now`.
    pub fn age(&self, now: Timestamp) -> Duration {
        now.saturating_sub(self.stamp)
    }

    /// The wrench if the reading is healthy and no older than `max_age`, else the typed error.
    ///
    /// Consumers use this so that a frozen stream is caught by its stamp even when the driver
    /// still says `Ok`.
    pub fn checked(&self, now: Timestamp, max_age: Duration) -> Result<Wrench, DeviceError> {
        match self.status {
            SensorStatus::Saturated(axes) => return Err(DeviceError::Saturated { axes }),
            SensorStatus::Stale => {
                return Err(DeviceError::StaleData { age: self.age(now) });
            }
            SensorStatus::Ok => {}
        }
        let age = self.age(now);
        if age > max_age {
            return Err(DeviceError::StaleData { age });
        }
        Ok(self.wrench)
    }
}

/// The axes of `w` at or beyond `range` (per-axis absolute limits).
pub fn saturated_axes(w: &Wrench, range: &Wrench) -> AxisMask {
    let (v, r) = (w.to_vector6(), range.to_vector6());
    let mut mask = AxisMask::NONE;
    for i in 0..6 {
        if v[i].abs() >= r[i] || v[i].is_nan() {
            mask = mask | AxisMask::axis(i);
        }
    }
    mask
}

/// `w` clipped into `±range` on every axis, as a saturated gauge reports it.
pub fn clip_to_range(w: &Wrench, range: &Wrench) -> Wrench {
    let (v, r) = (w.to_vector6(), range.to_vector6());
    Wrench::from_vector6(&Vector6::from_fn(|i, _| v[i].clamp(-r[i], r[i])))
}

/// `w` rounded to the nearest multiple of `resolution` on every axis (zero resolution = exact).
pub fn quantize(w: &Wrench, resolution: &Wrench) -> Wrench {
    let (v, r) = (w.to_vector6(), resolution.to_vector6());
    Wrench::from_vector6(&Vector6::from_fn(|i, _| {
        if r[i] > 0.0 {
            (v[i] / r[i]).round() * r[i]
        } else {
            v[i]
        }
    }))
}

/// What a force/torque sensor declares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceTorqueSpec {
    /// Per-axis absolute measuring range.
    pub range: Wrench,
    /// Per-axis resolution (one count).
    pub resolution: Wrench,
    /// Sensor mass, kg (seen by the gravity compensation of what is mounted after it).
    pub mass: f64,
}

impl ForceTorqueSpec {
    /// ATI Gamma SI-32-2.5 (vendor; the paper's calibration): ±32/±32/±100 N, ±2.5 N·m;
    /// resolution 1/160, 1/160, 1/80 N and 1/2000, 1/2000, 1/4000 N·m; 0.215 kg.
    pub const fn ati_gamma_si_32_2_5() -> Self {
        Self {
            range: Wrench {
                force: Vector3::new(32.0, 32.0, 100.0),
                torque: Vector3::new(2.5, 2.5, 2.5),
            },
            resolution: Wrench {
                force: Vector3::new(1.0 / 160.0, 1.0 / 160.0, 1.0 / 80.0),
                torque: Vector3::new(1.0 / 2000.0, 1.0 / 2000.0, 1.0 / 4000.0),
            },
            mass: 0.215,
        }
    }
}

/// A six-axis force/torque sensor. Readings are in the sensor frame, with the software bias removed.
pub trait ForceTorqueSensor: Send {
    /// Declared range and resolution.
    fn spec(&self) -> ForceTorqueSpec;
    /// Per-axis absolute range; a reading at or beyond it is `Saturated`.
    fn range(&self) -> Wrench {
        self.spec().range
    }
    fn resolution(&self) -> Wrench {
        self.spec().resolution
    }
    /// The newest sample.
    fn read(&self) -> Result<WrenchReading, DeviceError>;
    /// Sets the software bias to the current raw reading, so that it reads zero now.
    fn bias(&mut self) -> Result<(), DeviceError>;
    /// Removes the software bias.
    fn clear_bias(&mut self) -> Result<(), DeviceError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(f: [f64; 3], t: [f64; 3]) -> Wrench {
        Wrench::new(Vector3::from(f), Vector3::from(t))
    }

    #[test]
    fn saturation_is_per_axis_and_absolute() {
        let range = ForceTorqueSpec::ati_gamma_si_32_2_5().range;
        assert_eq!(
            saturated_axes(&w([31.9, -31.9, 99.0], [2.4, -2.4, 0.0]), &range),
            AxisMask::NONE
        );
        let m = saturated_axes(&w([0.0, -32.0, 120.0], [0.0, 0.0, -3.0]), &range);
        assert_eq!(m, AxisMask::FY | AxisMask::FZ | AxisMask::TZ);
        assert_eq!(m.to_string(), "fy,fz,tz");
        assert!(saturated_axes(&w([f64::NAN, 0.0, 0.0], [0.0; 3]), &range).contains(AxisMask::FX));
    }

    #[test]
    fn clipping_and_quantization() {
        let spec = ForceTorqueSpec::ati_gamma_si_32_2_5();
        let c = clip_to_range(&w([50.0, -50.0, 10.0], [0.0, 0.0, -9.0]), &spec.range);
        assert_eq!(c, w([32.0, -32.0, 10.0], [0.0, 0.0, -2.5]));
        let q = quantize(&w([0.004, 0.0, 0.02], [0.0, 0.0, 0.0003]), &spec.resolution);
        assert_eq!(q.force.x, 1.0 / 160.0);
        assert_eq!(q.force.z, 2.0 / 80.0);
        assert_eq!(q.torque.z, 1.0 / 4000.0);
    }

    #[test]
    fn checked_reading_catches_stale_and_saturated() {
        let ok = WrenchReading {
            wrench: Wrench::ZERO,
            stamp: Duration::from_millis(10),
            status: SensorStatus::Ok,
        };
        let max_age = Duration::from_millis(5);
        assert!(ok.checked(Duration::from_millis(12), max_age).is_ok());
        assert_eq!(
            ok.checked(Duration::from_millis(20), max_age),
            Err(DeviceError::StaleData {
                age: Duration::from_millis(10)
            })
        );
        let sat = WrenchReading {
            status: SensorStatus::Saturated(AxisMask::FZ),
            ..ok
        };
        assert_eq!(
            sat.checked(Duration::from_millis(10), max_age),
            Err(DeviceError::Saturated { axes: AxisMask::FZ })
        );
    }
}
