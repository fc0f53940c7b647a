//! The paper's observations as tests. Slow in debug: `cargo test --release -p driver-sim -- --ignored`.

use driver_sim::scenario::*;

#[test]
#[ignore = "slow in debug; run with --release -- --ignored"]
fn plain_insertion_fails_above_half_a_millimetre() {
    for (ex, ey) in [
        (0.0008, 0.0),
        (0.0, -0.0008),
        (0.0006, 0.0006),
        (0.001, 0.0),
    ] {
        let o = plain_insertion(1, ex, ey);
        assert!(!o.inserted(), "{ex} {ey}: {o:?}");
        assert!(
            o.tip_below_top > -0.001,
            "the tip stays on the top face: {o:?}"
        );
        assert!(o.max_force > 20.0, "the force rises: {o:?}");
    }
}

#[test]
#[ignore = "slow in debug; run with --release -- --ignored"]
fn plain_insertion_succeeds_at_two_tenths() {
    for (ex, ey) in [
        (0.0002, 0.0),
        (0.0, 0.0002),
        (-0.00014, 0.00014),
        (0.0, 0.0),
    ] {
        let o = plain_insertion(1, ex, ey);
        assert!(o.inserted(), "{ex} {ey}: {o:?}");
        assert!(o.tip_below_top < -0.009, "{o:?}");
        assert!(o.max_force < 10.0, "{o:?}");
    }
}

#[test]
#[ignore = "slow in debug; run with --release -- --ignored"]
fn sliding_finds_the_edge() {
    let e = edge_slide(3);
    assert!((e.force_before - 3.0).abs() < 0.3, "{e:?}");
    assert!(e.min_force_after < 0.5, "the normal force drops: {e:?}");
    assert!(e.tool_drop > 0.002, "the tool drops: {e:?}");
    assert!(e.edge_offset > 0.0 && e.edge_offset < 0.006, "{e:?}");
}

#[test]
#[ignore = "slow in debug; run with --release -- --ignored"]
fn the_pin_drops_into_a_hole_it_passes_over() {
    let h = hole_drop(3);
    assert!(h.contact_z.abs() < 5e-5, "{h:?}");
    assert!(h.detect_x.abs() < 0.0006, "{h:?}");
    assert!(h.contact_z - h.final_z > 0.002, "{h:?}");
}
