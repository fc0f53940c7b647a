//! The planner with the cell's collision model (`arm-collision`): its plans keep the margin and
//! are certified; the certificate's bound holds against a dense sampling; an obstacle in the
//! unconstrained plan's way is avoided; a trajectory into the table is caught; bad settings are
//! errors.

use arm_collision::{CellCollisionModel, FixedObject};
use arm_kinematics::{ArmModel, JointVector, Pose, ToolStack, Vs060Limits};
use driver_api::ArmLimits;
use payload_identification::design::{CollisionConstraint, certify_clearance};
use payload_identification::{
    DesignSetup, FourierTrajectory, PlannerError, PlannerSettings, plan, sensor_on_flange_axis,
};

fn setup(cell: Option<CellCollisionModel>) -> DesignSetup {
    let model =
        ArmModel::vs060_with_limits(Vs060Limits::Lab).with_tool_stack(&ToolStack::lab_default());
    let mut s = DesignSetup::new(
        model,
        &ArmLimits::denso_vs060_lab(),
        sensor_on_flange_axis(0.024),
    );
    s.samples = 60;
    s.collision = cell.map(|c| {
        let home = c.paper_home().unwrap();
        CollisionConstraint::new(c, 0, vec![(1, home)]).unwrap()
    });
    s
}

fn settings(seed: u64) -> PlannerSettings {
    PlannerSettings {
        restarts: 2,
        evaluations_per_restart: 400,
        ..PlannerSettings::paper(seed)
    }
}

/// The exact clearance of the left arm along `tr` at `n` samples: (min, at).
fn dense_min(c: &CollisionConstraint, tr: &FourierTrajectory, n: usize) -> (f64, f64) {
    (0..n)
        .map(|i| {
            let t = i as f64 * tr.period() / n as f64;
            (
                c.clearance(&tr.sample(t).q, f64::INFINITY)
                    .unwrap()
                    .distance,
                t,
            )
        })
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a })
}

#[test]
fn the_plan_keeps_the_margin_and_its_certificate_holds_between_samples() {
    let s = setup(Some(CellCollisionModel::paper()));
    let out = plan(&s, &settings(3)).expect("a certified plan");
    let c = s.collision.as_ref().unwrap();
    let report = out.clearance.as_ref().expect("the certificate");
    assert!(report.holds(c.margin, c.margin), "{report:?}");
    assert_eq!(report.samples, 600);
    assert!(report.min_sampled.is_finite() && report.between.is_some());
    assert!(!report.between_text.is_empty());
    // The certified bound is a lower bound of what 20x finer sampling finds.
    let (min, at) = dense_min(c, &out.best, 12_000);
    assert!(
        min >= report.certified - 1e-9,
        "{min} at {at} < certified {}",
        report.certified
    );
    assert!(min <= report.min_sampled + 1e-12);
    // Deterministic per seed, with the collision model too.
    let again = plan(&s, &settings(3)).unwrap();
    assert_eq!(out.best.to_parameters(), again.best.to_parameters());
    assert_eq!(out.clearance, again.clearance);
}

#[test]
fn an_obstacle_in_the_way_of_the_unconstrained_plan_is_avoided() {
    let free = plan(&setup(None), &settings(5)).unwrap();
    // A 12 cm box where the unconstrained plan's tool point is at t = 2.5 s.
    let mut cell = CellCollisionModel::paper();
    let tool = cell.arms()[0].tool_pose_world(&free.best.sample(2.5).q);
    let p = tool.translation.vector;
    cell.add_obstacle(FixedObject {
        name: "box".into(),
        size: [0.12; 3],
        pose: Pose::translation(p.x, p.y, p.z),
    })
    .unwrap();
    let s = setup(Some(cell));
    let c = s.collision.as_ref().unwrap();
    assert_eq!(
        dense_min(c, &free.best, 600).0,
        0.0,
        "the box is in the way"
    );
    let out = plan(&s, &settings(5)).expect("a plan around the box");
    let report = out.clearance.unwrap();
    assert!(report.holds(c.margin, c.margin), "{report:?}");
    assert!(dense_min(c, &out.best, 6000).0 >= c.margin);
}

#[test]
fn a_trajectory_into_the_table_fails_the_certificate() {
    let s = setup(Some(CellCollisionModel::paper()));
    let c = s.collision.as_ref().unwrap();
    // Joint 2 swinging forward by up to 1.2 rad from the planner's centre: the tool goes
    // through the table top.
    let centre = JointVector::new(0.0, 0.3, 1.4, 0.0, 1.2, 0.0);
    let mut tr = FourierTrajectory::constant(0.1, 5, &centre).unwrap();
    let mut x = tr.to_parameters();
    x[11] = 0.6; // joint 2, a_1
    x[12] = -0.6; // joint 2, a_2: rest to rest (Σ a = 0)
    tr = tr.with_parameters(&x).unwrap();
    let r = certify_clearance(c, &tr, 200, c.margin).unwrap();
    assert!(!r.holds(c.margin, c.margin), "{r:?}");
    assert_eq!(r.min_sampled, 0.0, "{r:?}");
    assert!(r.between_text.contains("table"), "{}", r.between_text);
}

#[test]
fn bad_collision_settings_are_errors_not_panics() {
    let mut s = setup(Some(CellCollisionModel::paper()));
    s.collision.as_mut().unwrap().margin = f64::NAN;
    assert!(matches!(
        plan(&s, &settings(1)),
        Err(PlannerError::Collision(_))
    ));
    let mut s = setup(Some(CellCollisionModel::paper()));
    s.collision.as_mut().unwrap().stride = 0;
    assert!(matches!(
        plan(&s, &settings(1)),
        Err(PlannerError::Collision(_))
    ));
    assert!(CollisionConstraint::new(CellCollisionModel::paper(), 2, vec![]).is_err());
    // A margin no motion can keep (the arm's own wrist is nearer): refused, located.
    let mut s = setup(Some(CellCollisionModel::paper()));
    s.collision.as_mut().unwrap().margin = 0.2;
    let e = plan(&s, &settings(1)).unwrap_err();
    assert!(
        matches!(
            e,
            PlannerError::Infeasible(_) | PlannerError::NotCertified { .. }
        ),
        "{e}"
    );
}
