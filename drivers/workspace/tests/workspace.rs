use arm_kinematics::{
    ArmModel, JointVector, Pose, ToolStack, Vs060Limits, dubey_penalty, pose_error,
};
use workspace_analysis::{
    ArmField, DEFAULT_SMOOTHING, GridSpec, Orientations, TwoArms, best_solution,
};

fn lab_arm() -> ArmModel {
    ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default())
}

/// `|det J|` with J from central differences of the tool pose (position and rotation vector).
fn finite_difference_manipulability(model: &ArmModel, q: &JointVector) -> f64 {
    let h = 1e-6;
    let mut j = nalgebra::Matrix6::zeros();
    for i in 0..6 {
        let mut up = *q;
        let mut down = *q;
        up[i] += h;
        down[i] -= h;
        let col = pose_error(&model.tool_pose(&up), &model.tool_pose(&down)) / (2.0 * h);
        j.set_column(i, &col);
    }
    j.determinant().abs()
}

#[test]
fn the_best_solutions_w_matches_finite_differences_and_beats_the_source_configuration() {
    let model = lab_arm();
    let q0 = JointVector::new(0.3, 0.4, 1.3, -0.5, 0.8, 0.2);
    let best = best_solution(&model, &model.tool_pose(&q0))
        .unwrap()
        .unwrap();
    let fd = finite_difference_manipulability(&model, &best.q);
    assert!(
        (fd - best.manipulability).abs() < 1e-6 * best.manipulability.max(1e-3),
        "w {} vs finite differences {fd}",
        best.manipulability
    );
    assert!(best.manipulability > 1e-3, "{}", best.manipulability);
    let source = model.manipulability(&q0) / dubey_penalty(&q0, model.limits());
    assert!(
        best.quality() >= source * (1.0 - 1e-9),
        "{} < {source}",
        best.quality()
    );
    assert!(model.check_position(&best.q).is_ok());
}

#[test]
fn the_penalty_is_n_at_the_midpoints_and_larger_elsewhere() {
    let model = lab_arm();
    let mid = model.mid_configuration();
    assert!((dubey_penalty(&mid, model.limits()) - 6.0).abs() < 1e-12);
    for k in 0..6 {
        let mut q = mid;
        q[k] += 0.1;
        assert!(dubey_penalty(&q, model.limits()) > 6.0);
    }
    // Every reachable sample of a field has P ≥ 6.
    let field = ArmField::compute(
        &model,
        &GridSpec::new(10, 4, (0.0, 0.6)),
        Orientations::Down,
        2,
    )
    .unwrap();
    let reachable: Vec<_> = field
        .values
        .iter()
        .filter(|v| v.reachability > 0.0)
        .collect();
    assert!(reachable.len() > 50, "{}", reachable.len());
    assert!(
        reachable
            .iter()
            .all(|v| v.penalty >= 6.0 && v.quality > 0.0)
    );
}

fn placed(field: &ArmField) -> TwoArms<'_> {
    TwoArms::new(
        field,
        &Pose::translation(0.0, 0.521, 0.0),
        field,
        &Pose::translation(0.0, -0.521, 0.0),
    )
    .unwrap()
}

fn slab_field(n: usize) -> ArmField {
    let grid = GridSpec::new(n, n / 2, (0.0, 0.3));
    ArmField::compute(&lab_arm(), &grid, Orientations::Sampled, 2).unwrap()
}

#[test]
fn the_literal_objective_is_constant_in_d_and_ours_is_not_and_peaks_inside() {
    let field = slab_field(20);
    let arms = placed(&field);
    // Every lattice shift from coinciding to disjoint (h = 0.086 m).
    let curve: Vec<_> = (0..=20).map(|m| arms.lattice_terms(m)).collect();
    let literal: Vec<f64> = curve
        .iter()
        .map(|t| t.min_quality + t.max_quality)
        .collect();
    let (lo, hi) = literal
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!((hi - lo) / hi < 0.01, "∫min + ∫max varies: {lo} .. {hi}");
    let j: Vec<f64> = curve.iter().map(|t| t.objective).collect();
    let (jl, jh) = j
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(jh - jl > 0.02, "J is flat: {jl} .. {jh}");
    let opt = arms
        .optimise(0.0, arms.separation(), DEFAULT_SMOOTHING)
        .unwrap();
    assert!(opt.interior);
    assert!(opt.at.objective > opt.curve[0].objective + 0.01);
    assert!(opt.at.objective > opt.curve[opt.curve.len() - 1].objective + 0.01);
}

/// Issue 13 §5: "the workspace tool's d is stable to ±1 cm when the grid is refined". The
/// lab cell's slab (docs/kinematics.md, convergence table), refined twice from a converged
/// grid (h = 0.054 m at 32 cells, under 0.6 of the smoothing's half-width) to 60 cells:
/// measured 1.049, 1.052, 1.050 m. The grids are chosen so that their lattices in `d` do not
/// share the optimum's neighbourhood: the plain argmax of the lattice values is 1.073, 1.092
/// and 1.030 m, and the interpolated objective this replaced gave 1.043 to 1.014 m from 30 to
/// 45 cells.
#[test]
fn d_stays_within_1_cm_when_the_grid_is_refined_twice() {
    let mut ds = Vec::new();
    for n in [32, 44, 60] {
        let field = slab_field(n);
        let arms = placed(&field);
        let opt = arms
            .optimise(0.0, arms.separation(), DEFAULT_SMOOTHING)
            .unwrap();
        assert!(opt.converged_grid(), "{n}: h = {}", opt.step);
        assert!(opt.interior);
        // Two identical arms: the lattice terms at d = 0 are exact, so λ is exactly 1/3.
        assert!(
            (arms.weight() - 1.0 / 3.0).abs() < 1e-12,
            "{}",
            arms.weight()
        );
        eprintln!("{n} cells: d = {:.4} m", opt.at.d);
        ds.push(opt.at.d);
    }
    let finest = ds[ds.len() - 1];
    for d in &ds {
        assert!(
            (d - finest).abs() <= 0.01,
            "d moves by more than 1 cm: {ds:?}"
        );
    }
    assert!((1.0..1.1).contains(&finest), "{ds:?}");
}

/// Paired grids for a general placement (the line between the bases not along a base axis,
/// the bases at different heights): at every `d = m·h`, A's sample `(i, j, k)` stands on B's
/// `(i, j + m, k)` in the world, which is what `lattice_terms` sums over. Grids that are not
/// paired are refused.
#[test]
fn paired_grids_put_each_sample_of_one_arm_on_a_sample_of_the_other() {
    let model = lab_arm();
    let yaw = |deg: f64| {
        nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), deg.to_radians())
    };
    let base_a = Pose::from_parts(nalgebra::Translation3::new(0.3, 0.4, 0.1), yaw(20.0));
    let base_b = Pose::from_parts(nalgebra::Translation3::new(-0.2, -0.5, 0.0), yaw(-35.0));
    let grids = TwoArms::grids(&model, &base_a, &model, &base_b, 8, 3, (0.05, 0.35)).unwrap();
    let fa = ArmField::compute(&model, &grids[0], Orientations::Down, 2).unwrap();
    let fb = ArmField::compute(&model, &grids[1], Orientations::Down, 2).unwrap();
    let arms = TwoArms::new(&fa, &base_a, &fb, &base_b).unwrap();
    let h = arms.step();
    for m in [0usize, 1, 3] {
        let (a, b) = arms.bases(m as f64 * h);
        for (i, j, k) in [(0, 0, 0), (3, 2, 1), (7, 4, 2)] {
            let pa = a * nalgebra::Point3::from(fa.position(i, j, k));
            let pb = b * nalgebra::Point3::from(fb.position(i, j + m, k));
            assert!(
                (pa - pb).norm() < 1e-9,
                "m {m} ({i}, {j}, {k}): {pa} vs {pb}"
            );
        }
    }
    // The same arms on unpaired grids (each along its own base's axes).
    let own = |base: &Pose| {
        let grid = GridSpec::new(8, 3, (0.05 - base.translation.z, 0.35 - base.translation.z));
        ArmField::compute(&model, &grid, Orientations::Down, 2).unwrap()
    };
    let (ga, gb) = (own(&base_a), own(&base_b));
    assert!(matches!(
        TwoArms::new(&ga, &base_a, &gb, &base_b),
        Err(workspace_analysis::PlacementError::UnpairedGrids(_))
    ));
}

/// Turning the whole cell about z changes nothing: the paired grids follow the line.
#[test]
fn d_does_not_depend_on_the_cells_heading() {
    let model = lab_arm();
    let d = |deg: f64| {
        let turn = nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Vector3::z_axis(),
            f64::to_radians(deg),
        );
        let place = |y: f64| {
            Pose::from_parts(
                nalgebra::Translation3::from(turn * nalgebra::Vector3::new(0.0, y, 0.0)),
                turn,
            )
        };
        let (a, b) = (place(0.521), place(-0.521));
        let grids = TwoArms::grids(&model, &a, &model, &b, 20, 10, (0.0, 0.3)).unwrap();
        let fa = ArmField::compute(&model, &grids[0], Orientations::Sampled, 2).unwrap();
        let fb = ArmField::compute(&model, &grids[1], Orientations::Sampled, 2).unwrap();
        let arms = TwoArms::new(&fa, &a, &fb, &b).unwrap();
        arms.optimise(0.0, arms.separation(), DEFAULT_SMOOTHING)
            .unwrap()
            .at
            .d
    };
    let (d0, d1) = (d(0.0), d(-70.0));
    assert!((d0 - d1).abs() < 1e-6, "{d0} vs {d1}");
}

/// The low-discrepancy set: `k` orientations, the tool's z axis within 90° of down, spread
/// over the hemisphere (mean approach straight down, by symmetry, to within a few per cent).
#[test]
fn the_hemisphere_set_spreads_its_approaches_over_the_lower_hemisphere() {
    let k = 144;
    let rotations = Orientations::Hemisphere(k).rotations();
    assert_eq!(rotations.len(), k);
    let mut mean = nalgebra::Vector3::zeros();
    for r in &rotations {
        let z = r * nalgebra::Vector3::z();
        assert!(z.z <= 1e-12, "{z}");
        mean += z / k as f64;
    }
    // Uniform over the hemisphere: E[z] = (0, 0, −½).
    assert!(
        (mean - nalgebra::Vector3::new(0.0, 0.0, -0.5)).norm() < 0.02,
        "{mean}"
    );
    let grid = GridSpec::new(4, 1, (0.0, 0.3));
    assert_eq!(
        ArmField::compute(&lab_arm(), &grid, Orientations::Hemisphere(0), 1).unwrap_err(),
        workspace_analysis::FieldError::NoOrientations
    );
}
