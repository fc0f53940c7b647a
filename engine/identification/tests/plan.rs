//! The planner end to end on the lab's VS060: feasible at a finer sampling than it used,
//! better than where it started, deterministic per seed; and the figures it reports.

use arm_kinematics::{ArmModel, JointVector, ToolStack, Vs060Limits};
use driver_api::ArmLimits;
use payload_identification::design::{self, Guard};
use payload_identification::{
    DesignSetup, FourierTrajectory, PlannerSettings, nominal_payload, plan, sensor_on_flange_axis,
};

fn setup(samples: usize) -> DesignSetup {
    let model =
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default());
    let mut s = DesignSetup::new(
        model,
        &ArmLimits::denso_vs060_lab(),
        sensor_on_flange_axis(0.024),
    );
    s.samples = samples;
    s
}

/// A small budget: enough to improve a lot, quick in a test build.
fn settings(seed: u64) -> PlannerSettings {
    PlannerSettings {
        restarts: 2,
        evaluations_per_restart: 400,
        ..PlannerSettings::paper(seed)
    }
}

#[test]
fn the_plan_is_feasible_at_four_times_its_sampling_and_beats_its_start() {
    let setup = setup(60);
    let out = plan(&setup, &settings(3)).expect("a feasible plan");
    let fine = design::usage(&setup, &out.best, 4 * setup.samples);
    assert_eq!(fine.first_violation(&setup), None, "{fine:?}");
    // And at the stated limits without the margin the guard leaves.
    for j in 0..6 {
        let l = &setup.limits[j];
        assert!(fine.max_speed[j] <= l.velocity && fine.max_acceleration[j] <= l.acceleration);
    }
    assert!(out.initial_evaluation.log_det.is_finite());
    assert!(
        out.best_evaluation.log_det > out.initial_evaluation.log_det + 5.0,
        "{} vs {}",
        out.best_evaluation.log_det,
        out.initial_evaluation.log_det
    );
    let (v0, a0) = out.best.start_motion();
    assert!(v0 < 1e-12 && a0 < 1e-12, "not rest to rest: {v0} {a0}");
    assert_eq!(out.restart_bests.len(), 2);
    assert!(out.evaluations <= 800);
}

#[test]
fn a_tool_speed_bound_is_kept_too() {
    let mut setup = setup(60);
    setup.max_tool_speed = Some(0.25);
    let out = plan(&setup, &settings(4)).expect("a feasible plan");
    let fine = design::usage(&setup, &out.best, 4 * setup.samples);
    assert_eq!(fine.first_violation(&setup), None, "{fine:?}");
    assert!(
        fine.max_tool_speed <= 0.25 && fine.max_tool_speed > 0.1,
        "{fine:?}"
    );
}

#[test]
fn a_workspace_box_is_kept_too() {
    // Unbounded, the tool point sweeps more than this box; bounded, it stays inside it.
    let unbounded = {
        let setup = setup(60);
        let out = plan(&setup, &settings(4)).expect("a feasible plan");
        design::usage(&setup, &out.best, 4 * setup.samples)
    };
    let mut setup = setup(60);
    let centre = 0.5 * (unbounded.min_tool + unbounded.max_tool);
    let half = 0.35 * (unbounded.max_tool - unbounded.min_tool);
    setup.workspace = Some((centre - half, centre + half));
    let out = plan(&setup, &settings(4)).expect("a feasible plan in the box");
    let fine = design::usage(&setup, &out.best, 4 * setup.samples);
    assert_eq!(fine.first_violation(&setup), None, "{fine:?}");
    for i in 0..3 {
        assert!(fine.min_tool[i] >= centre[i] - half[i] && fine.max_tool[i] <= centre[i] + half[i]);
    }
    // The unbounded plan breaks it, and the violation names the box.
    let broken = unbounded.first_violation(&setup).expect("outside the box");
    assert!(broken.contains("workspace box"), "{broken}");
}

#[test]
fn the_plan_is_deterministic_per_seed() {
    let setup = setup(40);
    let small = |seed| PlannerSettings {
        restarts: 1,
        evaluations_per_restart: 150,
        ..PlannerSettings::paper(seed)
    };
    let a = plan(&setup, &small(11)).unwrap();
    let b = plan(&setup, &small(11)).unwrap();
    assert_eq!(a.best.to_parameters(), b.best.to_parameters());
    assert_eq!(a.best_evaluation, b.best_evaluation);
    let c = plan(&setup, &small(12)).unwrap();
    assert_ne!(a.best.to_parameters(), c.best.to_parameters());
}

#[test]
fn holding_still_excites_nothing_and_the_report_says_so() {
    let setup = setup(60);
    let still =
        FourierTrajectory::constant(0.1, 5, &JointVector::new(0.0, 0.3, 1.4, 0.0, 1.2, 0.0))
            .unwrap();
    let ev = design::evaluate(&setup, &still, &Guard::NONE);
    assert!(ev.is_feasible());
    // One orientation: the mass and the z force bias are the same column.
    assert_eq!(ev.log_det, f64::NEG_INFINITY);
    let m = design::information(&setup, &still, 60);
    let r = design::report(&m, 60, still.period(), 1000.0, &nominal_payload());
    assert!(r.condition_scaled > 1e6, "{}", r.condition_scaled);
}

#[test]
fn an_optimised_plan_predicts_usable_errors() {
    let setup = setup(60);
    let out = plan(&setup, &settings(5)).unwrap();
    let m = design::information(&setup, &out.best, 60);
    let r = design::report(&m, 60, out.best.period(), 1000.0, &nominal_payload());
    assert!(r.condition_scaled.is_finite() && r.condition_scaled >= 1.0);
    assert!((r.log_det - out.best_evaluation.log_det).abs() < 1e-9);
    let mass = &r.errors[0];
    assert_eq!(mass.name, "m");
    assert!(mass.of_nominal && mass.relative.unwrap() < 0.01, "{mass:?}");
    for e in &r.errors {
        assert!(e.std_error.is_finite() && e.std_error > 0.0, "{e:?}");
    }
}

#[test]
fn bad_settings_are_errors_not_panics() {
    let mut s = setup(60);
    assert!(
        plan(
            &s,
            &PlannerSettings {
                restarts: 0,
                ..settings(1)
            }
        )
        .is_err()
    );
    assert!(
        plan(
            &s,
            &PlannerSettings {
                base_frequency_hz: f64::NAN,
                ..settings(1)
            }
        )
        .is_err()
    );
    assert!(
        plan(
            &s,
            &PlannerSettings {
                harmonics: 0,
                ..settings(1)
            }
        )
        .is_err()
    );
    let mut centre = JointVector::zeros();
    centre[2] = f64::INFINITY;
    assert!(
        plan(
            &s,
            &PlannerSettings {
                centre,
                ..settings(1)
            }
        )
        .is_err()
    );
    s.samples = 3;
    assert!(plan(&s, &settings(1)).is_err());
    let mut s = setup(60);
    s.noise.torque.x = 0.0;
    assert!(plan(&s, &settings(1)).is_err());
}

#[test]
fn without_the_guard_a_coarse_plan_breaks_a_limit_between_its_samples() {
    // The check above can fail: the same planner with no guard and few samples rides its
    // constraints at the samples and crosses them in between.
    let setup = setup(20);
    let out = plan(
        &setup,
        &PlannerSettings {
            guard: Guard::NONE,
            ..settings(3)
        },
    )
    .unwrap();
    let fine = design::usage(&setup, &out.best, 4 * setup.samples);
    assert!(fine.first_violation(&setup).is_some(), "{fine:?}");
}
