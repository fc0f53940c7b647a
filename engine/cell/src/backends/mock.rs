//! The `mock` backend: `driver-mock`'s devices, unscripted (for dry runs and bench tests).

use bt_host::{Cell, Workspace};
use driver_mock::{MockCell, Side};

/// The paper's bimanual cell on a [`MockCell`]: roles `left` and `right`, every device a mock.
pub fn cell_from_mock(mock: &MockCell) -> Cell {
    let mut c = Cell::new(mock.shared_clock());
    for (role, side) in [("left", Side::Left), ("right", Side::Right)] {
        c.add_ft(role, mock.boxed_ft(side));
        c.add_arm(
            role,
            mock.boxed_arm(side),
            MockCell::base_pose(side),
            Workspace::vs060_default(),
        );
        c.add_gripper(role, mock.boxed_gripper(side));
    }
    c.set_tracker(mock.boxed_tracker());
    c
}

/// The mock side of a role.
pub(crate) fn side(role: &str) -> Side {
    if role == "left" {
        Side::Left
    } else {
        Side::Right
    }
}
