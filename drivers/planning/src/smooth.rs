//! Shortcut smoothing: replace the stretch between two random points of the path by a straight
//! segment when that segment is free (the "partial shortcut" of Geraerts & Overmars, 2007, on
//! points anywhere along the path, not only waypoints).

use arm_kinematics::JointVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::Validity;
use crate::path::edge_free;

/// Cumulative Euclidean lengths along the path (`lengths[0] = 0`).
fn cumulative(path: &[JointVector]) -> Vec<f64> {
    let mut out = Vec::with_capacity(path.len());
    let mut s = 0.0;
    out.push(s);
    for w in path.windows(2) {
        s += (w[1] - w[0]).norm();
        out.push(s);
    }
    out
}

/// The point at arc length `s` and the index of the segment it lies on.
fn point_at(path: &[JointVector], lengths: &[f64], s: f64) -> (usize, JointVector) {
    let i = lengths
        .partition_point(|&l| l <= s)
        .saturating_sub(1)
        .min(path.len() - 2);
    let span = lengths[i + 1] - lengths[i];
    let u = if span > 0.0 {
        ((s - lengths[i]) / span).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (i, path[i].lerp(&path[i + 1], u))
}

/// `path` shortened by `attempts` random shortcuts, each kept only if its new segment is free
/// at `resolution`. The ends stay where they are. Deterministic for a given `seed`.
pub fn shortcut(
    validity: &dyn Validity,
    path: &[JointVector],
    resolution: f64,
    attempts: usize,
    seed: u64,
    checks: &mut usize,
) -> Vec<JointVector> {
    let mut path = path.to_vec();
    // A separate stream from the planner's, so smoothing does not shift the search.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5eed_5eed_5eed);
    for _ in 0..attempts {
        if path.len() < 3 {
            break;
        }
        let lengths = cumulative(&path);
        let total = lengths[lengths.len() - 1];
        if total <= 0.0 {
            break;
        }
        let (mut s1, mut s2) = (rng.random_range(0.0..total), rng.random_range(0.0..total));
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let ((i1, p1), (i2, p2)) = (point_at(&path, &lengths, s1), point_at(&path, &lengths, s2));
        // Both on one segment: already straight.
        if i1 == i2 {
            continue;
        }
        // p1 lies between two checked states of its segment; check it itself too.
        *checks += 1;
        if validity.is_free(&p1) && edge_free(validity, &p1, &p2, resolution, checks) {
            let mut next = Vec::with_capacity(path.len());
            next.extend_from_slice(&path[..=i1]);
            next.push(p1);
            next.push(p2);
            next.extend_from_slice(&path[i2 + 1..]);
            // Drop repeated points (a shortcut from or to a waypoint itself).
            next.dedup_by(|a, b| (*a - *b).amax() < 1e-12);
            path = next;
        }
    }
    path
}
