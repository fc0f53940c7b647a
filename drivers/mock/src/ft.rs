//! Mock force/torque sensor: scripted wrenches, optionally coupled to a mock arm's pose.

use crate::arm::MockArm;
use crate::common::{Faults, Logged, Trigger, lock};
use driver_api::{
    AxisMask, DeviceError, ForceTorqueSensor, ForceTorqueSpec, Pose, SensorStatus, SharedClock,
    Timestamp, Wrench, WrenchReading, clip_to_range, quantize, saturated_axes,
};
use nalgebra::Vector3;
use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The frame a spring's reaction is reported in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WrenchFrame {
    /// The arm's base frame: a surface below pushes back along +z.
    Base,
    /// The tool (sensor) frame, as a wrist sensor reports it: the base-frame reaction rotated by the
    /// inverse of the tool orientation. With the tool pointing down, pressing gives Fz < 0.
    Tool,
}

/// A horizontal surface at `surface_z` (arm base frame) that pushes back like a spring,
/// `F = stiffness · penetration`, when the coupled arm's tool point is below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    pub surface_z: f64,
    /// N/m
    pub stiffness: f64,
    pub frame: WrenchFrame,
    /// `[x_min, x_max, y_min, y_max]` of the surface; outside it there is no contact (an edge).
    /// `None` is an unbounded plane.
    pub extent: Option<[f64; 4]>,
}

impl Spring {
    pub fn new(surface_z: f64, stiffness: f64, frame: WrenchFrame) -> Self {
        Self {
            surface_z,
            stiffness,
            frame,
            extent: None,
        }
    }

    pub fn with_extent(mut self, x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Self {
        self.extent = Some([x_min, x_max, y_min, y_max]);
        self
    }

    /// The reaction on the tool at `tool` (base frame pose).
    pub fn wrench_at(&self, tool: &Pose) -> Wrench {
        let p = tool.translation.vector;
        let inside = self
            .extent
            .is_none_or(|[x0, x1, y0, y1]| p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1);
        let penetration = self.surface_z - p.z;
        if !inside || penetration <= 0.0 {
            return Wrench::ZERO;
        }
        let f_base = Vector3::new(0.0, 0.0, self.stiffness * penetration);
        let force = match self.frame {
            WrenchFrame::Base => f_base,
            WrenchFrame::Tool => tool.rotation.inverse() * f_base,
        };
        Wrench::new(force, Vector3::zeros())
    }
}

/// What a custom wrench script sees.
#[derive(Debug, Clone, Copy)]
pub struct WrenchInput {
    pub now: Timestamp,
    /// 0 for the first `read()`.
    pub read_index: u64,
    /// The coupled arm's true tool pose, if the sensor is coupled.
    pub tool_pose: Option<Pose>,
}

type CustomScript = Box<dyn FnMut(&WrenchInput) -> Wrench + Send>;

/// Where the mock sensor's raw wrench comes from.
pub enum WrenchScript {
    Constant(Wrench),
    /// Piecewise constant in time: the last entry whose time has come; zero before the first.
    Timeline(Vec<(Duration, Wrench)>),
    /// The n-th `read()` returns the n-th wrench; the last one repeats.
    PerRead(Vec<Wrench>),
    /// A surface spring against the coupled arm's tool (zero if the sensor is not coupled).
    Spring(Spring),
    /// Anything else (holes, friction, drops): a function of time, read count and tool pose.
    Custom(CustomScript),
}

impl fmt::Debug for WrenchScript {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Constant(w) => f.debug_tuple("Constant").field(w).finish(),
            Self::Timeline(v) => f.debug_tuple("Timeline").field(&v.len()).finish(),
            Self::PerRead(v) => f.debug_tuple("PerRead").field(&v.len()).finish(),
            Self::Spring(s) => f.debug_tuple("Spring").field(s).finish(),
            Self::Custom(_) => f.write_str("Custom(..)"),
        }
    }
}

/// Faults a test can inject into a mock sensor.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorFault {
    /// The stream stops: every read repeats the last reading (same stamp) with status `Stale`.
    Stale,
    /// The stream stops silently: the last reading repeats with its old stamp and its old status.
    /// Only a consumer that checks the stamp notices.
    Frozen,
    /// These axes read at full scale (sign kept) and the status says `Saturated`.
    Saturated(AxisMask),
    /// `read()` and `bias()` fail with this error (e.g. `NotConnected`, `Protocol`).
    Error(DeviceError),
}

/// A command as the mock sensor received it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FtCommand {
    Bias,
    ClearBias,
}

struct FtInner {
    clock: SharedClock,
    spec: ForceTorqueSpec,
    script: WrenchScript,
    arm: Option<MockArm>,
    raw_offset: Wrench,
    bias: Wrench,
    quantize: bool,
    reads: u64,
    last: Option<WrenchReading>,
    frozen: Option<WrenchReading>,
    faults: Faults<SensorFault>,
    log: Vec<Logged<FtCommand>>,
    last_sync: Duration,
}

/// A scriptable mock [`ForceTorqueSensor`]; clones share the same sensor.
///
/// A reading is: script + raw offset, clipped to the declared range (status `Saturated` on the
/// axes at or beyond it), minus the software bias, optionally quantized to the resolution.
#[derive(Clone)]
pub struct MockForceTorque {
    inner: Arc<Mutex<FtInner>>,
}

impl fmt::Debug for MockForceTorque {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = lock(&self.inner);
        f.debug_struct("MockForceTorque")
            .field("script", &i.script)
            .field("reads", &i.reads)
            .finish()
    }
}

impl MockForceTorque {
    /// A sensor reading zero.
    pub fn new(clock: SharedClock, spec: ForceTorqueSpec) -> Self {
        let now = clock.now();
        Self {
            inner: Arc::new(Mutex::new(FtInner {
                clock,
                spec,
                script: WrenchScript::Constant(Wrench::ZERO),
                arm: None,
                raw_offset: Wrench::ZERO,
                bias: Wrench::ZERO,
                quantize: false,
                reads: 0,
                last: None,
                frozen: None,
                faults: Faults::default(),
                log: Vec::new(),
                last_sync: now,
            })),
        }
    }

    pub fn set_script(&self, script: WrenchScript) {
        lock(&self.inner).script = script;
    }

    pub fn set_constant(&self, w: Wrench) {
        self.set_script(WrenchScript::Constant(w));
    }

    pub fn set_spring(&self, spring: Spring) {
        self.set_script(WrenchScript::Spring(spring));
    }

    /// Couples the sensor to an arm, whose tool pose feeds `Spring` and `Custom` scripts.
    pub fn couple_to_arm(&self, arm: MockArm) {
        lock(&self.inner).arm = Some(arm);
    }

    /// A constant offset in the raw signal (zero drift, tool weight) that `bias()` removes.
    pub fn set_raw_offset(&self, w: Wrench) {
        lock(&self.inner).raw_offset = w;
    }

    /// Rounds readings to the declared resolution (off by default, so tests can compare exactly).
    pub fn set_quantize(&self, on: bool) {
        lock(&self.inner).quantize = on;
    }

    pub fn inject(&self, trigger: Trigger, fault: SensorFault) {
        let mut i = lock(&self.inner);
        i.faults.push(trigger, fault);
        let now = i.clock.now();
        i.activate_time(now);
    }

    pub fn clear_faults(&self) {
        let mut i = lock(&self.inner);
        i.faults.clear();
        i.frozen = None;
    }

    /// Number of `read()` calls so far.
    pub fn read_count(&self) -> u64 {
        lock(&self.inner).reads
    }

    /// The software bias now in effect.
    pub fn current_bias(&self) -> Wrench {
        lock(&self.inner).bias
    }

    /// `bias()` and `clear_bias()` calls.
    pub fn commands(&self) -> Vec<Logged<FtCommand>> {
        lock(&self.inner).log.clone()
    }
}

impl FtInner {
    fn activate_time(&mut self, now: Duration) {
        let now = now.max(self.last_sync);
        let _ = self.faults.due_by_time(self.last_sync, now);
        self.last_sync = now;
    }

    fn error(&self) -> Option<DeviceError> {
        self.faults.active().find_map(|f| match f {
            SensorFault::Error(e) => Some(e.clone()),
            _ => None,
        })
    }

    /// Script + offset, clipped; and the saturated axes.
    fn raw(&mut self, now: Duration, read_index: u64) -> (Wrench, AxisMask) {
        let tool_pose = self.arm.as_ref().map(|a| a.current_pose());
        let scripted = match &mut self.script {
            WrenchScript::Constant(w) => *w,
            WrenchScript::Timeline(v) => v
                .iter()
                .rev()
                .find(|(t, _)| *t <= now)
                .map_or(Wrench::ZERO, |(_, w)| *w),
            WrenchScript::PerRead(v) => {
                let k = (read_index as usize).min(v.len().saturating_sub(1));
                v.get(k).copied().unwrap_or(Wrench::ZERO)
            }
            WrenchScript::Spring(s) => tool_pose.map_or(Wrench::ZERO, |p| s.wrench_at(&p)),
            WrenchScript::Custom(f) => f(&WrenchInput {
                now,
                read_index,
                tool_pose,
            }),
        };
        let raw = scripted + self.raw_offset;
        let range = self.spec.range;
        let forced = self.faults.active().fold(AxisMask::NONE, |m, f| match f {
            SensorFault::Saturated(axes) => m | *axes,
            _ => m,
        });
        let mask = saturated_axes(&raw, &range) | forced;
        let mut v = clip_to_range(&raw, &range).to_vector6();
        let r = range.to_vector6();
        for k in 0..6 {
            if forced.contains(AxisMask::axis(k)) {
                v[k] = if v[k] < 0.0 { -r[k] } else { r[k] };
            }
        }
        (Wrench::from_vector6(&v), mask)
    }
}

impl ForceTorqueSensor for MockForceTorque {
    fn spec(&self) -> ForceTorqueSpec {
        lock(&self.inner).spec
    }

    fn read(&self) -> Result<WrenchReading, DeviceError> {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.activate_time(now);
        i.reads += 1;
        let read_index = i.reads - 1;
        let call = i.reads;
        let _ = i.faults.due_by_call(call);
        if let Some(e) = i.error() {
            return Err(e);
        }
        let stop = i.faults.active().find_map(|f| match f {
            SensorFault::Stale => Some(true),
            SensorFault::Frozen => Some(false),
            _ => None,
        });
        let (raw, mask) = i.raw(now, read_index);
        let mut wrench = raw - i.bias;
        if i.quantize {
            wrench = quantize(&wrench, &i.spec.resolution);
        }
        let status = if mask.is_empty() {
            SensorStatus::Ok
        } else {
            SensorStatus::Saturated(mask)
        };
        let fresh = WrenchReading {
            wrench,
            stamp: now,
            status,
        };
        if let Some(report_stale) = stop {
            let last = i.last.unwrap_or(fresh);
            let base = *i.frozen.get_or_insert(last);
            return Ok(if report_stale {
                WrenchReading {
                    status: SensorStatus::Stale,
                    ..base
                }
            } else {
                base
            });
        }
        i.last = Some(fresh);
        Ok(fresh)
    }

    fn bias(&mut self) -> Result<(), DeviceError> {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.activate_time(now);
        let r = match i.error() {
            Some(e) => Err(e),
            None => {
                let idx = i.reads.saturating_sub(1);
                i.bias = i.raw(now, idx).0;
                Ok(())
            }
        };
        i.log.push(Logged {
            at: now,
            command: FtCommand::Bias,
            id: None,
            refused: r.as_ref().err().cloned(),
        });
        r
    }

    fn clear_bias(&mut self) -> Result<(), DeviceError> {
        let mut i = lock(&self.inner);
        let now = i.clock.now();
        i.bias = Wrench::ZERO;
        i.log.push(Logged {
            at: now,
            command: FtCommand::ClearBias,
            id: None,
            refused: None,
        });
        Ok(())
    }
}
