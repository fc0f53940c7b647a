//! The simulator's ground truth at the end of a run: where the pin really is, whatever the tree
//! concluded. Written to `--events` and `--trials-out` files, and read back by `bt-run merge`.

use driver_sim::{ObjectId, SimCell};
use serde::{Deserialize, Serialize};

/// The pin's final state as the simulator knows it. Holes are numbered from 0 in the order of
/// the cell's `stick.holes`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// The hole the pin is inserted in (tip inside its diameter, deep enough, released), if any:
    /// `SimCell::pin_inserted`.
    pub inserted: Option<usize>,
    /// The hole whose axis is nearest the pin's tip: the one `depth_m` and `lateral_m` refer to.
    pub hole: Option<usize>,
    /// How far the tip is below that hole's mouth, in metres (negative: above it).
    pub depth_m: Option<f64>,
    /// How far the tip is from that hole's axis, in metres.
    pub lateral_m: Option<f64>,
    /// No gripper holds the pin.
    pub released: bool,
}

impl Truth {
    pub fn of(sim: &SimCell) -> Truth {
        let tip = sim.pin_tip();
        // (hole, its mouth's height, the tip's distance from its axis)
        let nearest = (0..)
            .map_while(|i| sim.hole_position(i).map(|h| (i, h)))
            .map(|(i, h)| (i, h.z, (tip.x - h.x).hypot(tip.y - h.y)))
            .min_by(|a, b| a.2.total_cmp(&b.2));
        Truth {
            inserted: sim.pin_inserted(),
            hole: nearest.map(|(i, _, _)| i),
            depth_m: nearest.map(|(_, mouth_z, _)| mouth_z - tip.z),
            lateral_m: nearest.map(|(_, _, lateral)| lateral),
            released: sim.holder(ObjectId::Pin).is_none(),
        }
    }

    /// The simulator judges the task done: the pin inserted in a hole and released.
    pub fn succeeded(&self) -> bool {
        self.inserted.is_some()
    }

    /// For people: "the pin is inserted in hole 1 and released".
    pub fn verdict(&self) -> String {
        match (self.inserted, self.released) {
            (Some(h), _) => format!("the pin is inserted in hole {h} and released"),
            (None, true) => "the pin is not inserted in a hole".to_string(),
            (None, false) => "the pin is not inserted in a hole (a gripper still holds it)".into(),
        }
    }

    /// For people: "tip 12.00 mm below its mouth, 0.20 mm off its axis".
    pub fn whereabouts(&self) -> Option<String> {
        let (h, d, l) = (self.hole?, self.depth_m?, self.lateral_m?);
        let side = if d >= 0.0 { "below" } else { "above" };
        let whose = if self.inserted == Some(h) {
            "its".to_string()
        } else {
            format!("hole {h}'s")
        };
        Some(format!(
            "tip {:.2} mm {side} {whose} mouth, {:.2} mm off its axis",
            d.abs() * 1e3,
            l * 1e3
        ))
    }

    /// [`Truth::verdict`], then `: ` and [`Truth::whereabouts`] when known; `source` goes
    /// between them, e.g. " (simulator)".
    pub fn describe(&self, source: &str) -> String {
        match self.whereabouts() {
            Some(w) => format!("{}{source}: {w}", self.verdict()),
            None => format!("{}{source}", self.verdict()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describes_depth_above_or_below_and_the_hole_it_refers_to() {
        let mut t = Truth {
            inserted: Some(1),
            hole: Some(1),
            depth_m: Some(0.012),
            lateral_m: Some(0.0002),
            released: true,
        };
        assert_eq!(
            t.describe(" (simulator)"),
            "the pin is inserted in hole 1 and released (simulator): tip 12.00 mm below its mouth, 0.20 mm off its axis"
        );
        t.inserted = None;
        t.released = false;
        t.depth_m = Some(-0.03);
        assert_eq!(
            t.describe(""),
            "the pin is not inserted in a hole (a gripper still holds it): tip 30.00 mm above hole 1's mouth, 0.20 mm off its axis"
        );
        t.hole = None;
        assert_eq!(t.describe(""), t.verdict());
    }
}
