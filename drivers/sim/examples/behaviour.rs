//! The paper's behaviour checks, measured: `cargo run --release -p driver-sim --example behaviour`.

use driver_sim::scenario::*;

fn main() {
    println!("plain position-controlled insertion (commanded 10 mm into the hole at 10 mm/s)");
    println!("error_mm dir  tip_vs_top_mm  max|F|_N  saturated  inserted");
    for &e in &[0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.55, 0.6, 0.8, 1.0, 2.0] {
        for (dir, (cx, cy)) in [
            ("x", (1.0, 0.0)),
            (
                "xy",
                (
                    std::f64::consts::FRAC_1_SQRT_2,
                    std::f64::consts::FRAC_1_SQRT_2,
                ),
            ),
        ] {
            let o = plain_insertion(1, e * 1e-3 * cx, e * 1e-3 * cy);
            println!(
                "{e:8.2} {dir:3} {:14.3} {:9.2} {:10} {:9}",
                o.tip_below_top * 1e3,
                o.max_force,
                o.saturated,
                o.inserted()
            );
        }
    }
    slide_report();
}

fn slide_report() {
    let h = hole_drop(3);
    println!(
        "\nslide over hole 1 along the middle axis at 6 mm/s, 3 N: contact z {:.3} mm, drop detected after {:.2} s at x-hole {:.2} mm, final tip z-top {:.3} mm (drop {:.3} mm)",
        h.contact_z * 1e3,
        h.detected_after,
        h.detect_x * 1e3,
        h.final_z * 1e3,
        (h.contact_z - h.final_z) * 1e3
    );
    let e = edge_slide(3);
    println!(
        "slide off the stick's +y long edge at 6 mm/s, 3 N: force before {:.2} N, min force after the edge {:.2} N, tool dropped {:.2} mm, edge found at y-edge {:.2} mm after {:.2} s",
        e.force_before,
        e.min_force_after,
        e.tool_drop * 1e3,
        e.edge_offset * 1e3,
        e.detected_after
    );
}
