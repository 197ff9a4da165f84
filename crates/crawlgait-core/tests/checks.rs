//! Checks of a sampled whole-body motion (`gait::checks`): the support polygon on hand-made
//! polygons, finite differences on a ramp, the nominal closed-chain stroke of the embedded Nao,
//! and crafted bad frames (a joint beyond its limit, a velocity spike, the centre of mass outside
//! the support polygon, a low effort limit, bad input).
//!
//! Numbers are printed; see them with `cargo test -p crawlgait-core --test checks -- --nocapture`.

use approx::{assert_abs_diff_eq, assert_relative_eq};
use crawlgait_core::Error;
use crawlgait_core::gait::checks::{
    CheckSettings, FloorPoint, MotionReport, ViolationKind, check_motion, convex_hull,
    joint_velocity, signed_distance_to_hull,
};
use crawlgait_core::gait::frames::MotionFrame;
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::collision_height_range;
use crawlgait_core::kinematics::forward::frame_placement;
use proptest::prelude::*;

mod checks_support;
use checks_support::{nao, stroke_frames};

/// Hand-computed distances (m): exact up to rounding.
const GEOMETRY_TOLERANCE: f64 = 1e-12;

fn check(model: &CrawlModel, frames: &[MotionFrame], settings: &CheckSettings) -> MotionReport {
    check_motion(&model.robot, frames, settings).unwrap()
}

fn joint(model: &CrawlModel, name: &str) -> usize {
    model.robot.joint_id(name).unwrap()
}

// ---------------------------------------------------------------------------------------------
// Support polygon.

#[test]
fn square_hull_and_distances() {
    let points = [
        [1.0, 1.0],
        [0.0, 0.0],
        [0.5, 0.5],
        [1.0, 0.0],
        [0.0, 1.0],
        [0.0, 0.0],
        [0.5, 0.0], // on an edge: dropped
    ];
    let hull = convex_hull(&points);
    assert_eq!(hull.len(), 4, "{hull:?}");
    let expected: [FloorPoint; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    for (got, want) in hull.iter().zip(expected) {
        assert_abs_diff_eq!(got[0], want[0]);
        assert_abs_diff_eq!(got[1], want[1]);
    }
    for (p, d) in [
        ([0.5, 0.5], 0.5),
        ([0.2, 0.5], 0.2),
        ([0.9, 0.75], 0.1),
        ([1.0, 0.5], 0.0),
        ([2.0, 0.5], -1.0),
        ([0.5, -0.25], -0.25),
        ([2.0, 2.0], -std::f64::consts::SQRT_2),
        ([-3.0, -4.0], -5.0),
    ] {
        assert_abs_diff_eq!(
            signed_distance_to_hull(p, &hull),
            d,
            epsilon = GEOMETRY_TOLERANCE
        );
    }
}

#[test]
fn triangle_distances() {
    // Right triangle 3-4-5: inradius = area / semi-perimeter = 6 / 6 = 1, incentre (1, 1).
    let hull = convex_hull(&[[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]]);
    assert_eq!(hull.len(), 3);
    for (p, d) in [
        ([1.0, 1.0], 1.0),
        ([0.5, 1.0], 0.5),
        ([0.0, -1.0], -1.0),
        // Beyond the hypotenuse 3x + 4y = 12: (12 + 12 - 12) / 5.
        ([4.0, 3.0], -2.4),
        // Beyond the vertex (4, 0), nearest to it.
        ([5.0, -1.0], -std::f64::consts::SQRT_2),
    ] {
        assert_abs_diff_eq!(
            signed_distance_to_hull(p, &hull),
            d,
            epsilon = GEOMETRY_TOLERANCE
        );
    }
}

#[test]
fn degenerate_hulls() {
    let collinear = convex_hull(&[[1.0, 0.0], [0.0, 0.0], [3.0, 0.0], [2.0, 0.0]]);
    assert_eq!(collinear.len(), 2, "{collinear:?}");
    for (p, d) in [
        ([1.0, 1.0], -1.0),
        ([1.5, 0.0], 0.0),
        ([4.0, 0.0], -1.0),
        ([-3.0, 4.0], -5.0),
    ] {
        assert_abs_diff_eq!(
            signed_distance_to_hull(p, &collinear),
            d,
            epsilon = GEOMETRY_TOLERANCE
        );
    }
    let single = convex_hull(&[[1.0, 1.0], [1.0, 1.0]]);
    assert_eq!(single.len(), 1);
    assert_abs_diff_eq!(
        signed_distance_to_hull([4.0, 5.0], &single),
        -5.0,
        epsilon = GEOMETRY_TOLERANCE
    );
    assert!(convex_hull(&[]).is_empty());
    assert!(signed_distance_to_hull([0.0, 0.0], &[]) == f64::NEG_INFINITY);
}

proptest! {
    /// The hull holds every input point (distance >= 0 up to rounding), its vertices are input
    /// points, and it turns counter-clockwise at every vertex.
    #[test]
    fn hull_contains_its_points(raw in proptest::collection::vec((-1.0..1.0f64, -1.0..1.0f64), 1..40)) {
        let points: Vec<FloorPoint> = raw.iter().map(|&(x, y)| [x, y]).collect();
        let hull = convex_hull(&points);
        for p in &points {
            prop_assert!(signed_distance_to_hull(*p, &hull) >= -1e-12);
        }
        for v in &hull {
            prop_assert!(points.iter().any(|p| p[0].to_bits() == v[0].to_bits() && p[1].to_bits() == v[1].to_bits()));
        }
        let n = hull.len();
        if n >= 3 {
            for i in 0..n {
                let (a, b, c) = (hull[i], hull[(i + 1) % n], hull[(i + 2) % n]);
                let turn = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
                prop_assert!(turn > 0.0);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Finite differences.

#[test]
fn finite_differences_are_exact_on_a_ramp() {
    let model = nao();
    let mut frames = stroke_frames(&model);
    frames.truncate(5);
    let head = joint(&model, "HeadYaw");
    // Uneven steps: central differences are exact on a linear function anyway.
    for (frame, t) in frames.iter_mut().zip([0.0, 0.01, 0.03, 0.04, 0.07]) {
        frame.time_s = t;
        frame.q[head] = 0.1 + 2.0 * t;
    }
    for i in 0..frames.len() {
        assert_abs_diff_eq!(joint_velocity(&frames, i, head), 2.0, epsilon = 1e-12);
    }
    assert_abs_diff_eq!(joint_velocity(&frames[..1], 0, head), 0.0);
}

// ---------------------------------------------------------------------------------------------
// The nominal stroke.

#[test]
fn nominal_stroke_is_stable_on_the_floor() {
    let model = nao();
    let frames = stroke_frames(&model);
    let report = check(&model, &frames, &CheckSettings::default());
    println!(
        "nominal stroke: {} frames, {} violations",
        report.frames_checked,
        report.violations.len()
    );
    for v in &report.violations {
        println!("  {v:?}");
    }
    println!(
        "  min stability margin {:.4} m at {:?}",
        report.min_stability_margin_m.unwrap(),
        report.min_stability_margin_at
    );
    println!(
        "  profile height {:.4} m at {:?}; lowest point {:.3e} m",
        report.max_profile_height_m, report.max_profile_height_at, report.lowest_point_m
    );
    println!("  max torque ratio {:?}", report.max_torque_ratio);
    println!("  max velocity ratio {:?}", report.max_velocity_ratio);

    assert_eq!(report.frames_checked, frames.len());
    assert_eq!(report.frames_with_contacts, frames.len());
    // The only violations: at alpha = -45 deg the ankle pitch is a few milliradians beyond its
    // lower limit (-1.1927 rad against -1.1894 / -1.1863 rad).
    for v in &report.violations {
        assert_eq!(v.kind, ViolationKind::JointPosition, "{v:?}");
        assert!(v.joint_or_point.ends_with("AnklePitch"), "{v:?}");
        assert!(v.value < v.limit && v.limit - v.value < 0.01, "{v:?}");
    }
    assert!(report.min_stability_margin_m.unwrap() > 0.0);
    // Contacts on the floor, nothing in it, statics solved everywhere.
    for kind in [
        ViolationKind::ContactOffFloor,
        ViolationKind::BelowFloor,
        ViolationKind::StaticsInfeasible,
        ViolationKind::Stability,
    ] {
        assert_eq!(report.violations_of(kind).count(), 0, "{kind:?}");
    }
    // The profile height is the highest collision point over the frames (seed: about 0.2 m).
    let mut ws = model.workspace();
    let mut highest = f64::NEG_INFINITY;
    for frame in &frames {
        crawlgait_core::kinematics::forward::forward_kinematics(
            &model.robot,
            &mut ws,
            &frame.base,
            &frame.q,
        );
        highest = highest.max(collision_height_range(&model.robot, &ws).1);
        for c in &frame.contacts {
            let z = frame_placement(&model.robot, &ws, c.frame)
                .translation
                .vector
                .z
                - c.radius_m;
            assert_abs_diff_eq!(z, 0.0, epsilon = 1e-9);
        }
    }
    assert_relative_eq!(report.max_profile_height_m, highest, max_relative = 1e-12);
    assert!((0.1..0.3).contains(&report.max_profile_height_m));
    let torque = report.max_torque_ratio.as_ref().unwrap();
    assert!(torque.ratio > 0.0 && torque.ratio.is_finite());
    let velocity = report.max_velocity_ratio.as_ref().unwrap();
    assert!(velocity.ratio > 0.0 && velocity.ratio < 1.0);
    // The same bits on one thread.
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| check(&model, &frames, &CheckSettings::default()));
    assert_eq!(single, report);
    // Units in the field names.
    let json = serde_json::to_value(&report).unwrap();
    for key in [
        "min_stability_margin_m",
        "max_profile_height_m",
        "lowest_point_m",
        "max_torque_ratio",
        "frames_checked",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
}

// ---------------------------------------------------------------------------------------------
// Crafted bad frames.

#[test]
fn joint_beyond_its_limit_is_reported() {
    let model = nao();
    let mut frames = stroke_frames(&model);
    let head = joint(&model, "HeadPitch");
    let upper = model.robot.joints()[head].limits.upper;
    let bad = upper + 0.1;
    frames[10].q[head] = bad;
    let report = check(&model, &frames, &CheckSettings::default());
    let positions: Vec<_> = report
        .violations_of(ViolationKind::JointPosition)
        .filter(|v| v.joint_or_point == "HeadPitch")
        .collect();
    assert_eq!(positions.len(), 1, "{:?}", report.violations);
    let v = positions[0];
    assert_eq!(v.frame_index, 10);
    assert_abs_diff_eq!(v.time_s, 0.2, epsilon = 1e-12);
    assert_eq!(v.segment, "stroke");
    assert_abs_diff_eq!(v.value, bad);
    assert_abs_diff_eq!(v.limit, upper);
    assert!(!report.is_ok());
}

#[test]
fn velocity_spike_is_reported() {
    let model = nao();
    let mut frames = stroke_frames(&model);
    let head = joint(&model, "HeadYaw");
    // A 1 rad step between frames 24 and 25 (0.02 s apart): central differences see
    // 1 rad / 0.04 s = 25 rad/s at both frames.
    for frame in &mut frames[25..] {
        frame.q[head] += 1.0;
    }
    let report = check(&model, &frames, &CheckSettings::default());
    let limit = model.robot.joints()[head].limits.velocity;
    let spikes: Vec<_> = report.violations_of(ViolationKind::JointVelocity).collect();
    println!("spike: {spikes:?} (limit {limit} rad/s)");
    assert_eq!(spikes.len(), 2, "{spikes:?}");
    for (v, (index, time)) in spikes.iter().zip([(24, 0.48), (25, 0.5)]) {
        assert_eq!(v.joint_or_point, "HeadYaw");
        assert_eq!(v.frame_index, index);
        assert_abs_diff_eq!(v.time_s, time, epsilon = 1e-12);
        assert_abs_diff_eq!(v.value, 25.0, epsilon = 1e-9);
        assert_abs_diff_eq!(v.limit, limit);
    }
    let peak = report.max_velocity_ratio.unwrap();
    assert_eq!(peak.joint, "HeadYaw");
    assert_abs_diff_eq!(peak.ratio, 25.0 / limit, epsilon = 1e-9);
    // Half the limit doubles every ratio.
    let half = CheckSettings {
        velocity_limit_fraction: 0.5,
        ..CheckSettings::default()
    };
    let slow = check(&model, &stroke_frames(&model), &half);
    let nominal = check(&model, &stroke_frames(&model), &CheckSettings::default());
    assert_relative_eq!(
        slow.max_velocity_ratio.unwrap().ratio,
        2.0 * nominal.max_velocity_ratio.unwrap().ratio,
        max_relative = 1e-12
    );
}

#[test]
fn center_of_mass_outside_the_support_polygon() {
    let model = nao();
    let mut frames = stroke_frames(&model);
    // On the toes alone the centre of mass (near the hips) is far ahead of the support.
    let toes: Vec<usize> = model.frames.toes.iter().flatten().copied().collect();
    frames[5].contacts.retain(|c| toes.contains(&c.frame));
    let report = check(&model, &frames, &CheckSettings::default());
    let stability: Vec<_> = report.violations_of(ViolationKind::Stability).collect();
    assert_eq!(stability.len(), 1, "{:?}", report.violations);
    let v = stability[0];
    assert_eq!(v.frame_index, 5);
    assert!(v.value < 0.0);
    assert_abs_diff_eq!(report.min_stability_margin_m.unwrap(), v.value);
    assert_eq!(
        report.min_stability_margin_at.as_ref().unwrap().frame_index,
        5
    );
    // Outside, the distance to the hull is at least the distance ahead of its front.
    let mut ws = model.workspace();
    crawlgait_core::kinematics::forward::forward_kinematics(
        &model.robot,
        &mut ws,
        &frames[5].base,
        &frames[5].q,
    );
    let com = center_of_mass(&model.robot, &mut ws);
    let front = toes
        .iter()
        .map(|&f| frame_placement(&model.robot, &ws, f).translation.vector.x)
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "toes only: margin {:.4} m, CoM x {:.4} m, toe front x {:.4} m",
        v.value, com.x, front
    );
    assert!(com.x > front);
    assert!(v.value <= -(com.x - front) + 1e-12);
    // Toes alone cannot hold the robot up.
    let statics: Vec<_> = report
        .violations_of(ViolationKind::StaticsInfeasible)
        .collect();
    assert_eq!(statics.len(), 1);
    assert_eq!(statics[0].frame_index, 5);
    println!("  {:?}", statics[0]);
}

#[test]
fn low_effort_limits_are_reported() {
    let model = nao();
    let frames = stroke_frames(&model);
    let nominal = check(&model, &frames, &CheckSettings::default());
    let weak = check(
        &model,
        &frames,
        &CheckSettings {
            effort_scale: 0.01,
            ..CheckSettings::default()
        },
    );
    let torques: Vec<_> = weak.violations_of(ViolationKind::Torque).collect();
    println!(
        "effort x0.01: {} torque violations; nominal peak {:?}",
        torques.len(),
        nominal.max_torque_ratio
    );
    assert!(!torques.is_empty());
    let (a, b) = (
        nominal.max_torque_ratio.clone().unwrap(),
        weak.max_torque_ratio.clone().unwrap(),
    );
    assert_eq!(
        (a.joint.as_str(), a.frame_index),
        (b.joint.as_str(), b.frame_index)
    );
    assert_relative_eq!(b.ratio, 100.0 * a.ratio, max_relative = 1e-12);
    for v in torques {
        assert!(v.value.abs() > v.limit.abs());
        let j = joint(&model, &v.joint_or_point);
        assert!(model.robot.joints()[j].mimic.is_none());
        assert_relative_eq!(
            v.limit.abs(),
            0.01 * model.robot.joints()[j].limits.effort,
            max_relative = 1e-12
        );
    }
}

#[test]
fn bad_input_is_an_error() {
    let model = nao();
    let frames = stroke_frames(&model);
    let settings = CheckSettings::default();
    let robot = &model.robot;
    assert!(matches!(
        check_motion(robot, &[], &settings),
        Err(Error::InvalidParameter { .. })
    ));
    let mut repeated = frames.clone();
    repeated[3].time_s = repeated[2].time_s;
    assert!(matches!(
        check_motion(robot, &repeated, &settings),
        Err(Error::InvalidParameter { .. })
    ));
    let mut short = frames.clone();
    short[1].q.pop();
    assert!(matches!(
        check_motion(robot, &short, &settings),
        Err(Error::Dimension { .. })
    ));
    let mut nan = frames.clone();
    nan[2].q[0] = f64::NAN;
    assert!(matches!(
        check_motion(robot, &nan, &settings),
        Err(Error::NonFinite { .. })
    ));
    let mut unknown = frames.clone();
    unknown[0].contacts[0].frame = robot.frames().len();
    assert!(matches!(
        check_motion(robot, &unknown, &settings),
        Err(Error::OutOfRange { .. })
    ));
    for bad in [
        CheckSettings {
            effort_scale: 0.0,
            ..CheckSettings::default()
        },
        CheckSettings {
            velocity_limit_fraction: f64::NAN,
            ..CheckSettings::default()
        },
        CheckSettings {
            floor_tolerance_m: -1.0,
            ..CheckSettings::default()
        },
    ] {
        assert!(matches!(
            check_motion(robot, &frames, &bad),
            Err(Error::InvalidParameter { .. })
        ));
    }
}
