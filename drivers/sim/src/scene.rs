//! The true scene of one trial: the configured scene moved by the tolerances of
//! [`TolerancesConfig`], drawn once per seed when the cell is built.
//!
//! Each quantity draws from its own ChaCha8 stream of the trial's seed (stream 0 is the
//! sensors' and the tracker's), and draws every figure whether its bound is 0 or not. So a
//! tolerance set or changed never shifts another quantity's draws, nor the noise and the
//! tracker's errors: a seed's perception is the same in the perfect and the varied scene.

use crate::config::{PoseConfig, SimConfig, TolerancesConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The ChaCha8 stream of each quantity (`set_stream`); 0 is the sensors' and the tracker's.
mod stream {
    pub const HOLES: u64 = 1;
    pub const DIMENSIONS: u64 = 2;
    pub const PIN_PLACEMENT: u64 = 3;
    pub const STICK_PLACEMENT: u64 = 4;
    pub const PIN_GRASP: u64 = 5;
    pub const STICK_GRASP: u64 = 6;
}

/// Where an object lies on the table relative to its configured pose: turned about the
/// vertical through its centre, then shifted in world x and y.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlacementOffset {
    /// m.
    pub dx: f64,
    /// m.
    pub dy: f64,
    /// rad.
    pub yaw: f64,
}

/// How an object sits in the gripper relative to where the square grasp put it, turned about
/// the centre of the pads' contact with it: first about the closing axis (tool x) by `tilt`,
/// then about the approach axis (tool z) by `yaw`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct GraspOffset {
    /// rad.
    pub yaw: f64,
    /// rad (for the stick: its pitch).
    pub tilt: f64,
}

impl GraspOffset {
    pub fn is_zero(&self) -> bool {
        self.yaw == 0.0 && self.tilt == 0.0
    }
}

/// The drawn deviations of one seed's true scene from the configured one (all m or rad). With
/// every tolerance 0 they are all exactly 0 and the true scene is the configured one, bit for
/// bit.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Scene {
    /// Per hole: its shift along (stick x) and across (stick y) the stick.
    pub hole_offsets: Vec<[f64; 2]>,
    /// Added to every hole's diameter.
    pub hole_diameter: f64,
    pub pin_radius: f64,
    pub pin_length: f64,
    /// Added to the stick's size (x, y, z).
    pub stick_size: [f64; 3],
    pub pin_placement: PlacementOffset,
    pub stick_placement: PlacementOffset,
    /// Applied when the pin is first grasped.
    pub pin_grasp: GraspOffset,
    /// Applied when the stick is first grasped.
    pub stick_grasp: GraspOffset,
}

fn stream_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// Uniform in [−bound, bound). The draw is made even for a zero bound, which gives exactly 0.
fn draw(rng: &mut ChaCha8Rng, bound: f64) -> f64 {
    let u = rng.random::<f64>() * 2.0 - 1.0;
    if bound == 0.0 { 0.0 } else { u * bound }
}

impl Scene {
    /// The scene `seed` draws for `config` (its tolerances and its number of holes).
    pub fn draw(config: &SimConfig, seed: u64) -> Self {
        let t: &TolerancesConfig = &config.tolerances;
        let mut rng = stream_rng(seed, stream::HOLES);
        let hole_offsets = config
            .stick
            .holes
            .iter()
            .map(|_| {
                let along = draw(&mut rng, t.holes.along);
                [along, draw(&mut rng, t.holes.across)]
            })
            .collect();
        let mut rng = stream_rng(seed, stream::DIMENSIONS);
        let pin_radius = draw(&mut rng, t.pin.radius);
        let pin_length = draw(&mut rng, t.pin.length);
        let sx = draw(&mut rng, t.stick.size);
        let sy = draw(&mut rng, t.stick.size);
        let sz = draw(&mut rng, t.stick.size);
        let hole_diameter = draw(&mut rng, t.holes.diameter);
        let placement = |stream, position, yaw| {
            let mut rng = stream_rng(seed, stream);
            let dx = draw(&mut rng, position);
            let dy = draw(&mut rng, position);
            PlacementOffset {
                dx,
                dy,
                yaw: draw(&mut rng, yaw),
            }
        };
        let grasp = |stream, yaw, tilt| {
            let mut rng = stream_rng(seed, stream);
            let yaw = draw(&mut rng, yaw);
            GraspOffset {
                yaw,
                tilt: draw(&mut rng, tilt),
            }
        };
        Self {
            hole_offsets,
            hole_diameter,
            pin_radius,
            pin_length,
            stick_size: [sx, sy, sz],
            pin_placement: placement(
                stream::PIN_PLACEMENT,
                t.pin.placement_position,
                t.pin.placement_yaw,
            ),
            stick_placement: placement(
                stream::STICK_PLACEMENT,
                t.stick.placement_position,
                t.stick.placement_yaw,
            ),
            pin_grasp: grasp(stream::PIN_GRASP, t.pin.grasp_yaw, t.pin.grasp_tilt),
            stick_grasp: grasp(stream::STICK_GRASP, t.stick.grasp_yaw, t.stick.grasp_pitch),
        }
    }

    /// The configuration of the true scene: `nominal` with the dimensions, the holes and the
    /// placement on the table moved (the grasp offsets act when an object is grasped), and no
    /// tolerances left. A figure drawn as 0 is not touched, so a zero scene of a configuration
    /// without tolerances returns it bit for bit. An object that rested on the table keeps
    /// resting on it when its size changes.
    pub fn apply(&self, nominal: &SimConfig) -> SimConfig {
        let mut c = nominal.clone();
        c.tolerances = TolerancesConfig::none();
        let top = nominal.table.top_z;
        for (h, d) in c.stick.holes.iter_mut().zip(&self.hole_offsets) {
            add(&mut h.x, d[0]);
            add(&mut h.y, d[1]);
        }
        add(&mut c.stick.hole_diameter, self.hole_diameter);
        for (v, d) in c.stick.size.iter_mut().zip(self.stick_size) {
            add(v, d);
        }
        add(&mut c.pin.radius, self.pin_radius);
        add(&mut c.pin.length, self.pin_length);

        let pin_low = |p: &crate::config::PinConfig| {
            let pose = p.pose.pose();
            let axis = pose.rotation * nalgebra::Vector3::z();
            let centre = pose * nalgebra::Point3::new(0.0, 0.0, p.length / 2.0);
            centre.z
                - p.length / 2.0 * axis.z.abs()
                - p.radius * (1.0 - axis.z.powi(2)).max(0.0).sqrt()
        };
        let stick_low = |s: &crate::config::StickConfig| {
            let pose = s.pose.pose();
            let r = pose.rotation.to_rotation_matrix();
            let m = r.matrix();
            pose.translation.z
                - (0..3)
                    .map(|i| s.size[i] / 2.0 * m[(2, i)].abs())
                    .sum::<f64>()
        };
        let resting = |low: f64| (low - top).abs() < 1e-6;
        if self.pin_radius != 0.0 || self.pin_length != 0.0 {
            let before = pin_low(&nominal.pin);
            if resting(before) {
                c.pin.pose.xyz[2] += before - pin_low(&c.pin);
            }
        }
        if self.stick_size != [0.0; 3] {
            let before = stick_low(&nominal.stick);
            if resting(before) {
                c.stick.pose.xyz[2] += before - stick_low(&c.stick);
            }
        }
        let pin_centre = {
            let p = c.pin.pose.pose() * nalgebra::Point3::new(0.0, 0.0, c.pin.length / 2.0);
            [p.x, p.y]
        };
        place(&mut c.pin.pose, pin_centre, &self.pin_placement);
        let stick_centre = [c.stick.pose.xyz[0], c.stick.pose.xyz[1]];
        place(&mut c.stick.pose, stick_centre, &self.stick_placement);
        c
    }
}

fn add(v: &mut f64, d: f64) {
    if d != 0.0 {
        *v += d;
    }
}

/// Turns `pose` by `p.yaw` about the vertical through `centre` (x, y), then shifts it. A
/// fixed-axis yaw is the last rotation of roll-pitch-yaw, so turning about the world vertical
/// adds to it exactly.
fn place(pose: &mut PoseConfig, centre: [f64; 2], p: &PlacementOffset) {
    if p.yaw != 0.0 {
        let (s, c) = p.yaw.sin_cos();
        let (rx, ry) = (pose.xyz[0] - centre[0], pose.xyz[1] - centre[1]);
        pose.xyz[0] = centre[0] + c * rx - s * ry;
        pose.xyz[1] = centre[1] + s * rx + c * ry;
        pose.rpy[2] += p.yaw;
    }
    add(&mut pose.xyz[0], p.dx);
    add(&mut pose.xyz[1], p.dy);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_scene_is_the_configuration_bit_for_bit() {
        let c = SimConfig::paper();
        let s = Scene::draw(&c, 3);
        assert_eq!(
            s,
            Scene {
                hole_offsets: vec![[0.0; 2]; 3],
                ..Scene::default()
            }
        );
        assert_eq!(s.apply(&c), c);
    }

    #[test]
    fn draws_stay_in_their_bounds_and_streams_are_independent() {
        let c = SimConfig::paper_varied();
        let t = c.tolerances;
        for seed in 0..200 {
            let s = Scene::draw(&c, seed);
            for h in &s.hole_offsets {
                assert!(h[0].abs() <= t.holes.along && h[1].abs() <= t.holes.across);
            }
            assert!(s.pin_radius.abs() <= t.pin.radius);
            assert!(s.stick_size.iter().all(|v| v.abs() <= t.stick.size));
            assert!(s.pin_grasp.tilt.abs() <= t.pin.grasp_tilt);
            assert!(s.stick_placement.yaw.abs() <= t.stick.placement_yaw);
            // Zeroing every other tolerance leaves the pin's grasp as drawn.
            let mut only = SimConfig::paper();
            only.tolerances.pin.grasp_tilt = t.pin.grasp_tilt;
            let o = Scene::draw(&only, seed);
            assert_eq!(o.pin_grasp.tilt, s.pin_grasp.tilt);
            assert_eq!(o.pin_grasp.yaw, 0.0);
            assert_eq!(o.hole_offsets, vec![[0.0; 2]; 3]);
        }
    }

    #[test]
    fn a_thicker_stick_still_rests_on_the_table_and_a_yaw_turns_about_the_centre() {
        let mut c = SimConfig::paper();
        let s = Scene {
            hole_offsets: vec![[0.0; 2]; 3],
            stick_size: [0.0, 0.0, 0.0001],
            pin_radius: 0.00002,
            pin_placement: PlacementOffset {
                dx: 0.0,
                dy: 0.0,
                yaw: 0.1,
            },
            ..Scene::default()
        };
        c.tolerances = TolerancesConfig::none();
        let t = s.apply(&c);
        assert!((t.stick.pose.xyz[2] - 0.01005).abs() < 1e-12);
        assert!((t.pin.pose.xyz[2] - 0.00402).abs() < 1e-12);
        let centre = |p: &crate::config::PinConfig| {
            p.pose.pose() * nalgebra::Point3::new(0.0, 0.0, p.length / 2.0)
        };
        let (a, b) = (centre(&c.pin), centre(&t.pin));
        assert!((a.x - b.x).abs() < 1e-12 && (a.y - b.y).abs() < 1e-12);
        let axis = t.pin.pose.pose().rotation * nalgebra::Vector3::z();
        assert!((axis.y.atan2(axis.x) - 0.1).abs() < 1e-12, "{axis:?}");
    }
}
