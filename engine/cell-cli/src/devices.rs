//! The devices of a cell file, each with its path in the file and its backend's settings.

use cell_assembly::backends::{
    bcap::BcapSettings, natnet::NatNetSettings, netft::NetFtSettings, robotiq::RobotiqSettings,
};
use cell_assembly::{ArmBackend, ArmDevices, CellFile, FtBackend, GripperBackend, TrackerBackend};

/// One device's backend, with the settings of a real one.
#[derive(Debug, Clone, Copy)]
pub enum Backend<'a> {
    Sim,
    Mock,
    Netft(&'a NetFtSettings),
    Robotiq(&'a RobotiqSettings),
    Bcap(&'a BcapSettings),
    Natnet(&'a NatNetSettings),
}

/// A device: its path in the file (`devices.left.ft`), its role (`left`, or `tracker`) and
/// backend.
#[derive(Debug, Clone, Copy)]
pub struct Device<'a> {
    pub role: &'static str,
    pub kind: &'static str,
    pub backend: Backend<'a>,
    /// The arm's devices, for what the emulator plays (the tool's weight).
    pub arm: Option<&'a ArmDevices>,
}

impl Device<'_> {
    pub fn path(&self) -> String {
        if self.kind.is_empty() {
            format!("devices.{}", self.role)
        } else {
            format!("devices.{}.{}", self.role, self.kind)
        }
    }
}

/// Every device of the cell, in the file's order: per arm the arm, the sensor, the gripper;
/// then the tracker.
pub fn devices(cell: &CellFile) -> Vec<Device<'_>> {
    let mut v = Vec::new();
    for (role, a) in [("left", &cell.devices.left), ("right", &cell.devices.right)] {
        let arm = match &a.arm {
            ArmBackend::Sim => Backend::Sim,
            ArmBackend::Mock => Backend::Mock,
            ArmBackend::Bcap(s) => Backend::Bcap(s),
        };
        let ft = match &a.ft {
            FtBackend::Sim => Backend::Sim,
            FtBackend::Mock => Backend::Mock,
            FtBackend::Netft(s) => Backend::Netft(s),
        };
        let gripper = match &a.gripper {
            GripperBackend::Sim => Backend::Sim,
            GripperBackend::Mock => Backend::Mock,
            GripperBackend::Robotiq(s) => Backend::Robotiq(s),
        };
        for (kind, backend) in [("arm", arm), ("ft", ft), ("gripper", gripper)] {
            v.push(Device {
                role,
                kind,
                backend,
                arm: Some(a),
            });
        }
    }
    let tracker = match &cell.devices.tracker {
        TrackerBackend::Sim => Backend::Sim,
        TrackerBackend::Mock => Backend::Mock,
        TrackerBackend::Natnet(s) => Backend::Natnet(s),
    };
    v.push(Device {
        role: "tracker",
        kind: "",
        backend: tracker,
        arm: None,
    });
    v
}
