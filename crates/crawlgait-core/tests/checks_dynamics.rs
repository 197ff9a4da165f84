//! The torque check with inertia (`gait::checks::torque`): finite-difference rates, the
//! inertial share against time scaling, the fallback support model, and the whole cycle.
//!
//! Numbers are printed; see them with
//! `cargo test -p crawlgait-core --test checks_dynamics -- --nocapture`.

mod checks_support;

use approx::assert_relative_eq;
use checks_support::{nao, stroke_frames, stroke_frames_lasting};
use crawlgait_core::gait::checks::rates::generalized_rates_into;
use crawlgait_core::gait::checks::{CheckSettings, TorqueModel, ViolationKind, check_motion};
use crawlgait_core::gait::cycle::{Cycle, CycleSettings, build_cycle};
use crawlgait_core::gait::frames::MotionFrame;
use crawlgait_core::gait::spline::{GaitParameterization, Parameterization, Seed12};
use crawlgait_core::units::deg_to_rad;
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Unit, Vector3};

#[test]
fn rates_are_exact_on_quadratic_motion_with_uneven_steps() {
    // Joints and base position quadratic in time, the base turning about a fixed axis at
    // constant angular acceleration: second-order differences are exact, uneven steps too.
    let axis = Unit::new_normalize(Vector3::new(0.2, -1.0, 0.4));
    let (w0, dw) = (0.7, -2.5);
    let (v0, a0) = (Vector3::new(0.1, -0.3, 0.05), Vector3::new(1.5, 0.2, -0.7));
    let joint = |t: f64| [0.3 + 1.1 * t - 2.0 * t * t, -0.2 - 0.4 * t + 3.0 * t * t];
    let times = [0.0, 0.013, 0.031, 0.04, 0.065, 0.07];
    let frames: Vec<MotionFrame> = times
        .iter()
        .map(|&t| MotionFrame {
            time_s: t,
            q: joint(t).to_vec(),
            base: IsometryMatrix3::from_parts(
                Translation3::from(v0 * t + 0.5 * a0 * t * t),
                Rotation3::from_axis_angle(&axis, w0 * t + 0.5 * dw * t * t),
            ),
            phase: crawlgait_core::gait::frames::PhaseKind::OpenChain,
            segment: "test".into(),
            contacts: Vec::new(),
        })
        .collect();
    let (mut v, mut a, mut scratch) = (vec![0.0; 8], vec![0.0; 8], vec![0.0; 8]);
    for (i, &t) in times.iter().enumerate().take(times.len() - 1).skip(1) {
        generalized_rates_into(&frames, i, &mut v, &mut a, &mut scratch);
        let expected_v = [v0 + a0 * t, axis.into_inner() * (w0 + dw * t)];
        for k in 0..3 {
            assert_relative_eq!(v[k], expected_v[0][k], epsilon = 1e-10);
            assert_relative_eq!(v[3 + k], expected_v[1][k], epsilon = 1e-10);
            assert_relative_eq!(a[k], a0[k], epsilon = 1e-8);
            assert_relative_eq!(a[3 + k], axis[k] * dw, epsilon = 1e-8);
        }
        assert_relative_eq!(v[6], 1.1 - 4.0 * t, epsilon = 1e-10);
        assert_relative_eq!(v[7], -0.4 + 6.0 * t, epsilon = 1e-10);
        assert_relative_eq!(a[6], -4.0, epsilon = 1e-8);
        assert_relative_eq!(a[7], 6.0, epsilon = 1e-8);
    }
}

#[test]
fn a_motion_at_rest_has_no_inertial_share() {
    let model = nao();
    let mut frames = stroke_frames(&model);
    let pose = frames[10].clone();
    for (k, f) in frames.iter_mut().enumerate() {
        *f = MotionFrame {
            time_s: k as f64 * 0.02,
            ..pose.clone()
        };
    }
    let report = check_motion(&model.robot, &frames, &CheckSettings::default()).unwrap();
    for t in &report.frame_torques {
        assert_eq!(t.model, TorqueModel::PlannedContacts);
        assert!(t.inertial_ratio.unwrap() < 1e-12, "{t:?}");
    }
}

#[test]
fn the_inertial_share_grows_as_the_square_of_the_speed() {
    // The nominal stroke's poses in 0.5 s and 0.25 s: velocities double, accelerations quadruple, so the
    // inertial force M a + h is exactly 4 times larger. The torques that carry it follow it
    // only roughly, since the least-torque force distribution shifts with the load (which toe
    // corners lift off, how the forearm points share): within 5 % wherever the inertial share
    // is above 0.01 N m (measured: 2 % at worst).
    let model = nao();
    let slow = check_motion(
        &model.robot,
        &stroke_frames_lasting(&model, 0.5),
        &CheckSettings::default(),
    )
    .unwrap();
    let fast = check_motion(
        &model.robot,
        &stroke_frames_lasting(&model, 0.25),
        &CheckSettings::default(),
    )
    .unwrap();
    let inertial = |r: &crawlgait_core::gait::checks::MotionReport, i: usize, j: usize| {
        let t = &r.frame_torques[i];
        t.torque_nm[j] - t.quasi_static_torque_nm.as_ref().unwrap()[j]
    };
    let mut compared = 0;
    for i in 0..slow.frame_torques.len() {
        for j in 0..model.robot.nq() {
            let (a, b) = (inertial(&slow, i, j), inertial(&fast, i, j));
            if a.abs() > 1e-2 {
                assert_relative_eq!(b, 4.0 * a, max_relative = 0.05);
                compared += 1;
            }
        }
    }
    println!("{compared} frames compared");
    assert!(compared >= 10);
    // Inertia off: the quasi-static torques alone, the same for both.
    let settings = CheckSettings {
        inertia: false,
        ..CheckSettings::default()
    };
    let still = check_motion(
        &model.robot,
        &stroke_frames_lasting(&model, 0.25),
        &settings,
    )
    .unwrap();
    assert!(!still.inertia_included);
    for (a, b) in still.frame_torques.iter().zip(&fast.frame_torques) {
        assert_eq!(Some(&a.torque_nm), b.quasi_static_torque_nm.as_ref());
    }
}

#[test]
fn a_frame_its_contacts_cannot_carry_gets_its_torque_from_the_floor_points() {
    // On the toes alone (four points on one line across the feet) the stroke pose falls about
    // that line: the base's six equations cannot be met, a failed check with its reason; the
    // frame's torques come from everything touching the floor (the forearms), named.
    let model = nao();
    let mut frames = stroke_frames(&model);
    let toes: Vec<usize> = model.frames.toes.iter().flatten().copied().collect();
    frames[5].contacts.retain(|c| toes.contains(&c.frame));
    let report = check_motion(&model.robot, &frames, &CheckSettings::default()).unwrap();
    let failed: Vec<_> = report
        .violations_of(ViolationKind::StaticsInfeasible)
        .collect();
    assert_eq!(failed.len(), 1);
    println!("{:?}", failed[0]);
    assert!(
        failed[0].joint_or_point.contains("six equations"),
        "{:?}",
        failed[0]
    );
    assert!(failed[0].value > 1.0);
    assert_eq!(report.frame_torques.len(), frames.len());
    let t = &report.frame_torques[5];
    assert!(!t.planned_contacts_feasible);
    assert_eq!(t.model, TorqueModel::FloorPoints, "{t:?}");
    assert!(
        t.supports.iter().any(|s| s.contains("ForeArm")),
        "{:?}",
        t.supports
    );
    assert!(t.base_residual < 1e-9);
    // Every other frame is carried as planned.
    assert_eq!(report.torque_models.planned_contacts, frames.len() - 1);
    assert_eq!(report.torque_models.floor_points, 1);
}

/// The cycle of the best feasible nominal gait of `crawlgait run` (theta3 -2.5, theta4 -30 deg).
fn best_nominal_cycle(model: &crawlgait_core::kinematics::crawl_model::CrawlModel) -> Cycle {
    let p = GaitParameterization::Seed12(Seed12 {
        alpha_start_rad: deg_to_rad(-45.0),
        alpha_end_rad: deg_to_rad(-88.0),
        ..Seed12::default()
    });
    let params = p.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    build_cycle(model, &p, &params, &CycleSettings::default()).unwrap()
}

#[test]
fn the_default_cycle_is_counted_whole_with_the_model_of_each_figure() {
    let model = nao();
    let cycle = best_nominal_cycle(&model);
    let report = check_motion(&model.robot, &cycle.frames, &CheckSettings::default()).unwrap();
    let counts = report.torque_models;
    println!("{counts:?}");
    assert_eq!(report.frame_torques.len(), cycle.frames.len());
    assert_eq!(
        counts.planned_contacts
            + counts.floor_points
            + counts.unbounded_least_squares
            + counts.unbalanced,
        cycle.frames.len()
    );
    // Every frame is carried by its planned contacts (one arm moves at a time, the other and
    // the trunk and toes hold the centre of mass).
    for t in &report.frame_torques {
        assert_eq!(t.model, TorqueModel::PlannedContacts, "{t:?}");
    }
    assert_eq!(counts.unbalanced, 0);
    let peak = report.max_torque_ratio.as_ref().unwrap();
    let quasi = report.max_quasi_static_torque_ratio.as_ref().unwrap();
    println!("peak {peak:?}\nquasi-static {quasi:?}");
    assert!(peak.inertia_included && peak.ratio >= quasi.ratio);
    // The moving arm's shoulder pitch: its own weight and inertia along the planned motion stay
    // within the limit, and the standing arm's carries its share of the body within it too.
    for p in report
        .segment_torque_peaks
        .iter()
        .filter(|p| p.segment.ends_with("arm_forward") && p.joint.ends_with("ShoulderPitch"))
    {
        println!("{p:?}");
        assert!(p.ratio < 1.0, "{p:?}");
        assert_eq!(p.frames_off_plan, 0);
    }
    let segments: std::collections::HashSet<_> = report
        .segment_torque_peaks
        .iter()
        .map(|p| p.segment.as_str())
        .collect();
    assert_eq!(segments.len(), 6);
}

/// The frames of a motion are checked in fixed runs, each frame's statics starting from the
/// frame before's working set: every figure agrees with the frame checked alone (a cold start)
/// to the certificate's tolerance, with the same model, and the report is the same to the bit
/// on one thread and two.
#[test]
fn warm_started_frame_checks_agree_with_each_frame_alone_and_on_any_thread_count() {
    let model = nao();
    let cycle = best_nominal_cycle(&model);
    // Without inertia a frame's figure does not depend on its neighbours' positions.
    let settings = CheckSettings {
        inertia: false,
        ..CheckSettings::default()
    };
    let whole = check_motion(&model.robot, &cycle.frames, &settings).unwrap();
    let mut worst = 0.0f64;
    for (i, figure) in whole.frame_torques.iter().enumerate() {
        let alone = check_motion(&model.robot, &cycle.frames[i..=i], &settings).unwrap();
        let cold = &alone.frame_torques[0];
        assert_eq!(figure.model, cold.model, "frame {i}");
        for (a, b) in figure.torque_nm.iter().zip(&cold.torque_nm) {
            worst = worst.max((a - b).abs());
        }
    }
    println!("largest difference to the cold start: {worst:e} N m");
    // The certificate's bound: 5e-7 N m times max(1, sqrt(objective)), objectives of a few N^2 m^2.
    assert!(worst < 2e-6, "{worst:e} N m");
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| check_motion(&model.robot, &cycle.frames, &CheckSettings::default()))
            .unwrap()
    };
    let (one, two) = (on(1), on(2));
    for (a, b) in one.frame_torques.iter().zip(&two.frame_torques) {
        let bits = |t: &[f64]| t.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&a.torque_nm),
            bits(&b.torque_nm),
            "frame {}",
            a.frame_index
        );
    }
}
