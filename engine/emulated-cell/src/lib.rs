//! The emulated cell (`emulated-cell`): the deterministic simulated bimanual cell
//! (`driver-sim`) run in real time and served over the real devices' protocols on loopback, so
//! the real drivers (`driver-bcap`, `driver-netft`, `driver-robotiq`, `driver-natnet`) can be run
//! against the simulator's physics, noise and contacts.
//!
//! - the arms: an RC8 over b-CAP/TCP per arm ([`driver_bcap::emulator::Rc8Emulator`] with
//!   `set_follow(false)`): each new slave-mode `slvMove` joint target becomes a joint-space
//!   servo target of the simulated arm (`driver_api::Arm::servo_joints`), and the joints
//!   the controller reports are the simulated arm's;
//! - the wrist sensors: a Net F/T per arm over RDT/UDP (with READCALINFO and `netftapi2.xml`):
//!   the simulated sensor's reading (noise, offset, quantisation, contact) streamed at 1 kHz;
//! - the grippers: a 2F-85 per arm over Modbus RTU (over TCP, or a pty): the emulator keeps the
//!   register map and activation, but its fingers are the simulated gripper's
//!   ([`driver_robotiq::emulator::GripperEmulator::set_external_fingers`]): a written action
//!   request drives the simulated gripper (width, speed, force), and gPO/gOBJ report its width
//!   and object detection;
//! - the tracker: Motive over NatNet/UDP (unicast): the simulated tracker's `pin` and `stick`
//!   (with its perception error and 50 Hz sampling), in Motive's y-up frame.
//!
//! One thread ([`EmulatedCell`]) keeps real time: every control period (1 ms) it takes the
//! clients' commands, advances the simulation to the wall clock in whole periods, and publishes
//! the simulation's state to the emulators. Where to serve comes from a [`ServePlan`]: the fixed
//! ports of `trees/cells/paper_emulated.yaml` ([`ServePlan::paper_emulated`]), a cell file's
//! backends ([`plan::read_cell_file`]), or ephemeral ports for tests.
//!
//! ```no_run
//! use emulated_cell::{EmulatedCell, ServePlan};
//! let cell = EmulatedCell::start(driver_sim::SimCell::paper(1), &ServePlan::paper_emulated())?;
//! for e in cell.endpoints() {
//!     println!("{e}");
//! }
//! # Ok::<(), emulated_cell::StartError>(())
//! ```

mod bridge;
pub mod plan;

pub use bridge::{
    BridgeStats, EmulatedCell, Endpoint, EndpointKind, Fault, MAX_CATCH_UP, StartError,
};
pub use plan::ServePlan;
