//! The 2F-85's register model: the action request it is written, the status it reports, and the
//! calibration between its 0–255 units and SI.

use driver_api::{DeviceError, GripperFault, GripperLimits, ObjectDetection};

/// The three output registers at 0x03E8: what the gripper is asked to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActionRequest {
    /// rACT: activate (0 resets the gripper and clears the faults that need a rising edge).
    pub activate: bool,
    /// rGTO: go to the requested position (0 stops the fingers).
    pub go_to: bool,
    /// rATR: emergency auto-release.
    pub auto_release: bool,
    /// rARD: auto-release direction (true = open).
    pub auto_release_open: bool,
    /// rPR: position request, 0 = open, 255 = closed.
    pub position: u8,
    /// rSP: speed, 0 = slowest, 255 = fastest.
    pub speed: u8,
    /// rFR: force, 0 = weakest, 255 = strongest.
    pub force: u8,
}

impl ActionRequest {
    /// rACT = 0: the first step of activation (and a reset).
    pub const fn clear() -> Self {
        Self {
            activate: false,
            go_to: false,
            auto_release: false,
            auto_release_open: false,
            position: 0,
            speed: 0,
            force: 0,
        }
    }

    /// rACT = 1, nothing else: the second step of activation.
    pub const fn activate() -> Self {
        Self {
            activate: true,
            ..Self::clear()
        }
    }

    /// rACT = 1, rGTO = 1 (action byte 0x09): move to `position` at `speed` with `force`.
    pub const fn go_to(position: u8, speed: u8, force: u8) -> Self {
        Self {
            activate: true,
            go_to: true,
            auto_release: false,
            auto_release_open: false,
            position,
            speed,
            force,
        }
    }

    /// rACT = 1, rGTO = 0: stop where the fingers are, keep the last request's bytes.
    pub const fn stopped(self) -> Self {
        Self {
            go_to: false,
            ..self
        }
    }

    /// The action byte (high byte of 0x03E8).
    pub fn action_byte(&self) -> u8 {
        u8::from(self.activate)
            | u8::from(self.go_to) << 3
            | u8::from(self.auto_release) << 4
            | u8::from(self.auto_release_open) << 5
    }

    /// The three register values (gripper options and options 2 are written as 0).
    pub fn to_registers(&self) -> [u16; 3] {
        [
            u16::from(self.action_byte()) << 8,
            u16::from(self.position),
            u16::from(self.speed) << 8 | u16::from(self.force),
        ]
    }

    /// Parses the three register values; other bits are ignored, as the gripper does.
    pub fn from_registers(r: [u16; 3]) -> Self {
        let action = (r[0] >> 8) as u8;
        Self {
            activate: action & 0x01 != 0,
            go_to: action & 0x08 != 0,
            auto_release: action & 0x10 != 0,
            auto_release_open: action & 0x20 != 0,
            position: r[1] as u8,
            speed: (r[2] >> 8) as u8,
            force: r[2] as u8,
        }
    }
}

/// gSTA: where activation is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ActivationStatus {
    /// 0: in reset or auto-release.
    Reset,
    /// 1: activation in progress.
    Activating,
    /// 2: not used by the 2F-85.
    Unused,
    /// 3: activation complete.
    Activated,
}

impl ActivationStatus {
    pub fn from_bits(b: u8) -> Self {
        match b & 0x03 {
            0 => Self::Reset,
            1 => Self::Activating,
            2 => Self::Unused,
            _ => Self::Activated,
        }
    }

    pub fn to_bits(self) -> u8 {
        match self {
            Self::Reset => 0,
            Self::Activating => 1,
            Self::Unused => 2,
            Self::Activated => 3,
        }
    }
}

/// The three input registers at 0x07D0: what the gripper reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GripperStatus {
    /// gACT: echo of rACT.
    pub activated: bool,
    /// gGTO: echo of rGTO.
    pub go_to: bool,
    /// gSTA.
    pub activation: ActivationStatus,
    /// gOBJ.
    pub object: ObjectDetection,
    /// gFLT (low nibble of the fault byte).
    pub fault: u8,
    /// kFLT (high nibble: the controller's own fault).
    pub controller_fault: u8,
    /// gPR: echo of the position request.
    pub position_echo: u8,
    /// gPO: measured position, 0–255 (about 3 open to 230 closed on a 2F-85).
    pub position: u8,
    /// gCU: motor current, about 10 mA per count.
    pub current: u8,
}

impl GripperStatus {
    /// Parses the three register values (fewer is a protocol error).
    pub fn from_registers(r: &[u16]) -> Result<Self, DeviceError> {
        let &[r0, r1, r2] = r else {
            return Err(DeviceError::Protocol(format!(
                "gripper status needs 3 registers, got {}",
                r.len()
            )));
        };
        let status = (r0 >> 8) as u8;
        let faults = (r1 >> 8) as u8;
        Ok(Self {
            activated: status & 0x01 != 0,
            go_to: status & 0x08 != 0,
            activation: ActivationStatus::from_bits(status >> 4),
            object: ObjectDetection::from_robotiq_gobj(status >> 6)?,
            fault: faults & 0x0F,
            controller_fault: faults >> 4,
            position_echo: r1 as u8,
            position: (r2 >> 8) as u8,
            current: r2 as u8,
        })
    }

    /// The status byte (high byte of 0x07D0).
    pub fn status_byte(&self) -> u8 {
        u8::from(self.activated)
            | u8::from(self.go_to) << 3
            | self.activation.to_bits() << 4
            | self.object.to_robotiq_gobj() << 6
    }

    pub fn to_registers(&self) -> [u16; 3] {
        [
            u16::from(self.status_byte()) << 8,
            u16::from((self.controller_fault & 0x0F) << 4 | (self.fault & 0x0F)) << 8
                | u16::from(self.position_echo),
            u16::from(self.position) << 8 | u16::from(self.current),
        ]
    }

    /// gFLT as the API's fault (`None` for 0). kFLT is not mapped (see `controller_fault`).
    pub fn gripper_fault(&self) -> Option<GripperFault> {
        GripperFault::from_robotiq_gflt(self.fault)
    }

    /// Activation is complete.
    pub fn is_activated(&self) -> bool {
        self.activated && self.activation == ActivationStatus::Activated
    }

    /// gCU in amperes (≈ 10 mA per count).
    pub fn current_amps(&self) -> f64 {
        f64::from(self.current) * 0.010
    }
}

/// Conversion between the gripper's 0–255 units and SI. Explicit data: one place, one default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Finger gap when fully open, m (the declared stroke).
    pub stroke_m: f64,
    /// gPO when fully open (width = stroke).
    pub open_count: u8,
    /// gPO when fully closed (width = 0).
    pub closed_count: u8,
    /// Speed at rSP = 0 and rSP = 255, m/s.
    pub speed_range: (f64, f64),
    /// Force at rFR = 0 and rFR = 255, N.
    pub force_range: (f64, f64),
}

impl Default for Calibration {
    /// The 2F-85: 85 mm stroke over counts 3 (open) to 230 (closed), as hardware-facts.md gives
    /// the usable encoder range after activation; speed and force span the declared limits.
    fn default() -> Self {
        Self::from_limits(&GripperLimits::robotiq_2f85(), 3, 230)
    }
}

impl Calibration {
    /// Width over `[open_count, closed_count]`, speed and force over the limits' ranges.
    pub fn from_limits(limits: &GripperLimits, open_count: u8, closed_count: u8) -> Self {
        Self {
            stroke_m: limits.max_width,
            open_count,
            closed_count,
            speed_range: (limits.min_speed, limits.max_speed),
            force_range: (limits.min_force, limits.max_force),
        }
    }

    fn span(&self) -> f64 {
        f64::from(self.closed_count) - f64::from(self.open_count)
    }

    /// One count of position, m.
    pub fn metres_per_count(&self) -> f64 {
        self.stroke_m / self.span()
    }

    /// The position count for a finger gap (rounded, clamped to the calibrated counts).
    pub fn width_to_count(&self, width_m: f64) -> u8 {
        let frac = (width_m / self.stroke_m).clamp(0.0, 1.0);
        (f64::from(self.closed_count) - frac * self.span()).round() as u8
    }

    /// The finger gap of a position count; counts outside the calibrated range read as fully
    /// open or closed.
    pub fn count_to_width(&self, count: u8) -> f64 {
        let frac = (f64::from(self.closed_count) - f64::from(count)) / self.span();
        frac.clamp(0.0, 1.0) * self.stroke_m
    }

    /// rSP for a speed (linear over `speed_range`, rounded, clamped to 0–255).
    pub fn speed_to_byte(&self, speed_m_s: f64) -> u8 {
        to_byte(speed_m_s, self.speed_range)
    }

    pub fn byte_to_speed(&self, b: u8) -> f64 {
        from_byte(b, self.speed_range)
    }

    /// rFR for a force (linear over `force_range`, rounded, clamped to 0–255).
    pub fn force_to_byte(&self, force_n: f64) -> u8 {
        to_byte(force_n, self.force_range)
    }

    pub fn byte_to_force(&self, b: u8) -> f64 {
        from_byte(b, self.force_range)
    }

    /// Fingers' speed in counts per second for rSP `b`.
    pub fn counts_per_second(&self, b: u8) -> f64 {
        self.byte_to_speed(b) / self.metres_per_count()
    }
}

fn to_byte(v: f64, (lo, hi): (f64, f64)) -> u8 {
    ((v - lo) / (hi - lo) * 255.0).round().clamp(0.0, 255.0) as u8
}

fn from_byte(b: u8, (lo, hi): (f64, f64)) -> f64 {
    lo + f64::from(b) / 255.0 * (hi - lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_request_registers_match_the_manual() {
        assert_eq!(ActionRequest::clear().to_registers(), [0, 0, 0]);
        assert_eq!(ActionRequest::activate().to_registers(), [0x0100, 0, 0]);
        let close = ActionRequest::go_to(255, 255, 255);
        assert_eq!(close.action_byte(), 0x09);
        assert_eq!(close.to_registers(), [0x0900, 0x00FF, 0xFFFF]);
        assert_eq!(ActionRequest::from_registers(close.to_registers()), close);
        assert_eq!(close.stopped().action_byte(), 0x01);
        let ar = ActionRequest {
            auto_release: true,
            auto_release_open: true,
            ..ActionRequest::activate()
        };
        assert_eq!(ar.action_byte(), 0x31);
    }

    #[test]
    fn status_registers_match_the_manual() {
        // "reply, activating", "activated", "grip done", "open done".
        let activating = GripperStatus::from_registers(&[0x1100]);
        assert!(activating.is_err(), "one register is not a full status");
        let s = GripperStatus::from_registers(&[0x3100, 0, 0]).unwrap();
        assert!(s.is_activated() && !s.go_to && s.object == ObjectDetection::Moving);
        let s = GripperStatus::from_registers(&[0x1100, 0, 0]).unwrap();
        assert_eq!(s.activation, ActivationStatus::Activating);
        assert!(!s.is_activated());

        let grip = GripperStatus::from_registers(&[0xB900, 0x00FF, 0xBD00]).unwrap();
        assert!(grip.is_activated() && grip.go_to);
        assert_eq!(grip.object, ObjectDetection::ContactWhileClosing);
        assert_eq!(
            (grip.position_echo, grip.position, grip.current),
            (0xFF, 0xBD, 0)
        );
        assert_eq!(grip.gripper_fault(), None);
        assert_eq!(grip.to_registers(), [0xB900, 0x00FF, 0xBD00]);

        let open = GripperStatus::from_registers(&[0xF900, 0x0000, 0x0D00]).unwrap();
        assert_eq!(open.object, ObjectDetection::AtTargetNoObject);
        assert_eq!(open.position, 0x0D);

        let fault = GripperStatus::from_registers(&[0x3100, 0x2E00, 0x0000]).unwrap();
        assert_eq!(fault.fault, 0x0E);
        assert_eq!(fault.controller_fault, 0x02);
        assert_eq!(fault.gripper_fault(), Some(GripperFault::Overcurrent));
        assert_eq!(fault.to_registers(), [0x3100, 0x2E00, 0x0000]);
    }

    #[test]
    fn calibration_maps_the_stroke_onto_3_to_230() {
        let c = Calibration::default();
        assert_eq!(c.width_to_count(0.085), 3);
        assert_eq!(c.width_to_count(0.0), 230);
        assert_eq!(c.count_to_width(3), 0.085);
        assert_eq!(c.count_to_width(230), 0.0);
        assert_eq!(c.count_to_width(0), 0.085, "beyond open reads open");
        assert_eq!(c.count_to_width(255), 0.0, "beyond closed reads closed");
        // Round trip within half a count (85/227 mm).
        for mm in 0..=85 {
            let w = f64::from(mm) * 1e-3;
            let back = c.count_to_width(c.width_to_count(w));
            assert!(
                (back - w).abs() <= c.metres_per_count() / 2.0 + 1e-12,
                "{mm} mm"
            );
        }
        assert!(c.metres_per_count() < GripperLimits::robotiq_2f85().width_resolution);
        assert_eq!(c.speed_to_byte(0.02), 0);
        assert_eq!(c.speed_to_byte(0.15), 255);
        assert_eq!(c.force_to_byte(20.0), 0);
        assert_eq!(c.force_to_byte(235.0), 255);
        assert!((c.byte_to_force(c.force_to_byte(100.0)) - 100.0).abs() < 0.5);
        assert!((c.byte_to_speed(c.speed_to_byte(0.05)) - 0.05).abs() < 3e-4);
    }
}
