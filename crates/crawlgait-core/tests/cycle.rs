//! The whole crawl cycle on the embedded Nao with the nominal gait (theta3 20 deg, theta4 -7.5 deg,
//! alpha -45 -> -88 deg): rate, continuity, contacts, floor clearance, limits, closure, distance.

use std::sync::OnceLock;

use approx::assert_abs_diff_eq;
use crawlgait_core::gait::cycle::{Cycle, CycleSettings, SEGMENT_NAMES, build_cycle};
use crawlgait_core::gait::frames::{MotionFrame, PhaseKind};
use crawlgait_core::gait::spline::{GaitParameterization, Parameterization, Seed12};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::forward::{forward_kinematics, frame_placement};
use crawlgait_core::units::deg_to_rad;
use nalgebra::Point3;

fn nao() -> CrawlModel {
    CrawlModel::nao().unwrap().0
}

fn nominal() -> (GaitParameterization, Vec<f64>) {
    let p = GaitParameterization::Seed12(Seed12 {
        alpha_start_rad: deg_to_rad(-45.0),
        alpha_end_rad: deg_to_rad(-88.0),
        ..Seed12::default()
    });
    let params = p.nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5));
    (p, params)
}

fn cycle() -> &'static Cycle {
    static CYCLE: OnceLock<Cycle> = OnceLock::new();
    CYCLE.get_or_init(|| {
        let (p, params) = nominal();
        let cycle = build_cycle(&nao(), &p, &params, &CycleSettings::default()).unwrap();
        println!(
            "nominal cycle: forward distance {:.2} mm, duration {:.2} s, speed {:.2} mm/s, \
             lowest collision point {:.2} mm",
            cycle.forward_distance_m * 1e3,
            cycle.duration_s,
            cycle.speed_m_s * 1e3,
            cycle.lowest_point_m * 1e3
        );
        for s in &cycle.segments {
            println!(
                "  {:9} {:?} {:.2}-{:.2} s, slowed x{:.3}, peak joint speed {:.2} of limit",
                s.name, s.phase, s.start_s, s.end_s, s.velocity_slowdown, s.peak_velocity_fraction
            );
        }
        for v in &cycle.limit_violations {
            println!("  limit violation: {} {} by {:.4} rad", v.0, v.1, v.2);
        }
        cycle
    })
}

/// World position of each contact point of a frame.
fn contact_points(model: &CrawlModel, frame: &MotionFrame) -> Vec<Point3<f64>> {
    let mut ws = model.workspace();
    forward_kinematics(&model.robot, &mut ws, &frame.base, &frame.q);
    frame
        .contacts
        .iter()
        .map(|c| {
            let p = frame_placement(&model.robot, &ws, c.frame)
                .translation
                .vector;
            Point3::new(p.x, p.y, p.z - c.radius_m)
        })
        .collect()
}

/// The toe frames and the lowest points of the forearms, whatever the contacts.
fn toe_and_forearm_points(model: &CrawlModel, frame: &MotionFrame) -> (Vec<f64>, Vec<f64>) {
    let mut ws = model.workspace();
    forward_kinematics(&model.robot, &mut ws, &frame.base, &frame.q);
    let z = |id: usize| frame_placement(&model.robot, &ws, id).translation.vector.z;
    let toes = model.frames.toes.iter().flatten().map(|&f| z(f)).collect();
    let r = model.geometry.elbow_height;
    let forearms = model
        .frames
        .forearms
        .iter()
        .flatten()
        .map(|&f| z(f) - r)
        .collect();
    (toes, forearms)
}

#[test]
fn frames_are_at_the_rate_and_segments_in_order() {
    let cycle = cycle();
    let dt = 1.0 / CycleSettings::default().rate_hz;
    for (i, f) in cycle.frames.iter().enumerate() {
        assert_abs_diff_eq!(f.time_s, i as f64 * dt, epsilon = 1e-9);
    }
    assert_abs_diff_eq!(
        cycle.duration_s,
        cycle.frames.last().unwrap().time_s,
        epsilon = 1e-12
    );
    let names: Vec<&str> = cycle.segments.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, SEGMENT_NAMES);
    for pair in cycle.segments.windows(2) {
        assert_abs_diff_eq!(pair[0].end_s, pair[1].start_s, epsilon = 1e-12);
    }
    for f in &cycle.frames {
        let span = cycle.segments.iter().find(|s| s.name == f.segment).unwrap();
        assert!(f.time_s >= span.start_s - 1e-9 && f.time_s <= span.end_s + 1e-9);
    }
    assert_eq!(cycle.segments[4].phase, PhaseKind::ClosedChain);
    assert_eq!(cycle.segments[0].phase, PhaseKind::OpenChain);
    assert_eq!(cycle.segments[1].phase, PhaseKind::OpenChain);
}

#[test]
fn joint_motion_is_continuous_in_position_and_velocity() {
    let cycle = cycle();
    let f = &cycle.frames;
    let dt = f[1].time_s - f[0].time_s;
    let velocity = |i: usize, j: usize| (f[i + 1].q[j] - f[i].q[j]) / dt;
    let nq = f[0].q.len();
    let mut worst_step: f64 = 0.0;
    let mut worst_jump: f64 = 0.0;
    for i in 1..f.len() - 1 {
        for j in 0..nq {
            worst_step = worst_step.max((f[i].q[j] - f[i - 1].q[j]).abs());
            // Rest-to-rest segments: no velocity jump at boundaries beyond the sampling.
            worst_jump = worst_jump.max((velocity(i, j) - velocity(i - 1, j)).abs());
        }
    }
    println!(
        "largest joint step per frame {worst_step:.4} rad, largest FD velocity change {worst_jump:.3} rad/s"
    );
    // Velocity changes between frames are bounded by the acceleration of the quintic, not jumps:
    // compare the change at each segment boundary with the largest change anywhere.
    for s in &cycle.segments[1..] {
        let i = (s.start_s / dt).round() as usize;
        for j in 0..nq {
            let v_before = velocity(i - 1, j);
            let v_after = velocity(i, j);
            assert!(
                (v_after - v_before).abs() <= 0.25 * worst_jump.max(1e-9) + 1e-6,
                "velocity jump at {} joint {j}: {v_before} -> {v_after}",
                s.name
            );
            // At rest: the first and last frames of a rest-to-rest quintic over n frames move
            // s(1/n) of the swing, about 2 % of the quintic's peak step for n = 15.
            let peak = (0..f.len() - 1)
                .map(|i| velocity(i, j).abs())
                .fold(0.0, f64::max);
            let rest = 0.2f64.max(0.05 * peak);
            assert!(
                v_before.abs() < rest && v_after.abs() < rest,
                "not at rest at {} joint {j}: {v_before} -> {v_after} rad/s (peak {peak})",
                s.name
            );
        }
    }
    // The base moves continuously too.
    for pair in f.windows(2) {
        let d = (pair[1].base.translation.vector - pair[0].base.translation.vector).norm();
        assert!(d < 0.01, "base jump {d} m at {}", pair[1].time_s);
    }
}

#[test]
fn active_contacts_are_on_the_floor_and_closed_chain_contacts_do_not_move() {
    let model = nao();
    let cycle = cycle();
    /// Segment, contact points, contact frames and trunk pitch of the previous frame.
    type Previous = (String, Vec<Point3<f64>>, Vec<usize>, f64);
    let mut previous: Option<Previous> = None;
    let rolling_frames: Vec<usize> = ["l_hip_contact", "r_hip_contact"]
        .iter()
        .map(|n| model.robot.frame_id(n).unwrap())
        .collect();
    // The trunk's pitch: the angle of the root's z axis (hip -> shoulder) in the x-z plane.
    let trunk_pitch = |f: &MotionFrame| {
        let z = f.base.rotation.matrix().column(2).into_owned();
        z.z.atan2(z.x)
    };
    for f in &cycle.frames {
        let points = contact_points(&model, f);
        for p in &points {
            assert_abs_diff_eq!(p.z, 0.0, epsilon = 1e-6);
        }
        match f.phase {
            PhaseKind::ClosedChain => assert_eq!(points.len(), 8),
            // The trunk's two edge points (or hip spheres) and: the four toe points and the left
            // forearm's two and hand tip; the toes and the right hand tip; the four forearm
            // points.
            PhaseKind::OpenChain => {
                let expected = match f.segment.as_str() {
                    "right_arm_forward" => 9,
                    "left_arm_forward" => 7,
                    _ => 6,
                };
                assert_eq!(points.len(), expected, "{}", f.segment);
            }
            PhaseKind::Transition => assert!(!points.is_empty()),
        }
        if let Some((segment, before, before_frames, pitch)) = &previous {
            let frames: Vec<usize> = f.contacts.iter().map(|c| c.frame).collect();
            if *segment == f.segment && *before_frames == frames {
                let turn = trunk_pitch(f) - pitch;
                for ((a, b), c) in before.iter().zip(&points).zip(&f.contacts) {
                    // A point contact stays put; a sphere (radius > 0 on a trunk frame) rolls:
                    // its contact point moves by radius x turn, without slipping.
                    let rolling = rolling_frames.contains(&c.frame);
                    let expected = if rolling { -c.radius_m * turn } else { 0.0 };
                    assert!(
                        (b.x - a.x - expected).abs() < 1e-6,
                        "{} contact moved {} m in x (rolling: {expected} m)",
                        f.segment,
                        b.x - a.x
                    );
                }
            }
        }
        let frames: Vec<usize> = f.contacts.iter().map(|c| c.frame).collect();
        previous = Some((f.segment.clone(), points, frames, trunk_pitch(f)));
    }
}

#[test]
fn toes_and_forearms_stay_above_the_floor_and_clear_it_mid_swing() {
    let model = nao();
    let cycle = cycle();
    let clearance = CycleSettings::default().lift_clearance_m;
    let mut lowest: f64 = f64::INFINITY;
    for f in &cycle.frames {
        let (toes, forearms) = toe_and_forearm_points(&model, f);
        for z in toes.iter().chain(&forearms) {
            lowest = lowest.min(*z);
            assert!(
                *z > -1e-6,
                "{} at {} s: point at {z} m",
                f.segment,
                f.time_s
            );
        }
    }
    println!("lowest toe or forearm point {lowest:.3e} m");
    // Mid-swing: the moving forearm and the toes (legs_forward) are off the floor.
    let middle_frame = |k: usize| {
        let span = &cycle.segments[k];
        let middle = 0.5 * (span.start_s + span.end_s);
        cycle
            .frames
            .iter()
            .min_by(|a, b| {
                (a.time_s - middle)
                    .abs()
                    .total_cmp(&(b.time_s - middle).abs())
            })
            .unwrap()
    };
    // One arm at a time: the right in right_arm_forward, the left in left_arm_forward, while the
    // other stands (forearm flat, then on its hand tip).
    for (k, side) in [(0, 1), (1, 0)] {
        let frame = middle_frame(k);
        let (_, forearms) = toe_and_forearm_points(&model, frame);
        let n = model.frames.forearms[0].len();
        let (left, right) = forearms.split_at(n);
        let (moving, standing) = if side == 0 {
            (left, right)
        } else {
            (right, left)
        };
        println!(
            "mid {}: moving forearm {moving:?}, standing {standing:?}",
            frame.segment
        );
        for z in moving {
            assert!(
                *z >= 0.5 * clearance,
                "mid {} forearm point at {z} m",
                frame.segment
            );
        }
    }
    let (toes, _) = toe_and_forearm_points(&model, middle_frame(2));
    println!("mid legs_forward toe points {toes:?}");
    for z in &toes {
        assert!(
            *z >= 0.5 * clearance - 1e-9,
            "mid legs_forward toe at {z} m"
        );
    }
}

/// A stroke within the joint limits (the best feasible constant gait of `crawlgait run`) gives a
/// cycle within them: the transitions, the resting poses and the swings add no excess.
#[test]
fn a_stroke_within_the_limits_gives_a_cycle_within_them() {
    let model = nao();
    let (p, _) = nominal();
    let params = p.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    let cycle = build_cycle(&model, &p, &params, &CycleSettings::default()).unwrap();
    assert!(
        cycle.limit_violations.is_empty(),
        "{:?}",
        cycle.limit_violations
    );
}

#[test]
fn the_cycle_closes_shifted_by_the_forward_distance() {
    let cycle = cycle();
    let (first, last) = (&cycle.frames[0], cycle.frames.last().unwrap());
    for (a, b) in first.q.iter().zip(&last.q) {
        assert_abs_diff_eq!(a, b, epsilon = 1e-9);
    }
    let shift = last.base.translation.vector - first.base.translation.vector;
    assert_abs_diff_eq!(shift.x, cycle.forward_distance_m, epsilon = 1e-9);
    assert_abs_diff_eq!(shift.y, 0.0, epsilon = 1e-12);
    assert_abs_diff_eq!(shift.z, 0.0, epsilon = 1e-9);
    assert!((last.base.rotation.matrix() - first.base.rotation.matrix()).norm() < 1e-9);
    assert!(cycle.forward_distance_m > 0.0);
    assert_abs_diff_eq!(
        cycle.speed_m_s,
        cycle.forward_distance_m / cycle.duration_s,
        epsilon = 1e-12
    );
}

#[test]
fn repeat_and_trajectory_chain_the_cycles() {
    let model = nao();
    let cycle = cycle();
    let three = cycle.repeat(3).unwrap();
    assert_eq!(three.frames.len(), 3 * cycle.frames.len() - 2);
    assert_abs_diff_eq!(three.duration_s, 3.0 * cycle.duration_s, epsilon = 1e-9);
    let last = three.frames.last().unwrap();
    let shift = last.base.translation.vector.x - three.frames[0].base.translation.vector.x;
    assert_abs_diff_eq!(shift, 3.0 * cycle.forward_distance_m, epsilon = 1e-9);
    let trajectory = three.trajectory(&model.robot).unwrap();
    assert_eq!(trajectory.names.len(), model.robot.nq());
    assert_eq!(trajectory.times_s.len(), three.frames.len());
    assert_eq!(trajectory.phases.len(), 3 * SEGMENT_NAMES.len());
    let single = cycle.trajectory(&model.robot).unwrap();
    let repeated = single.repeat(3).unwrap();
    assert_eq!(repeated.times_s.len(), trajectory.times_s.len());
    for (a, b) in repeated.angles_rad.iter().zip(&trajectory.angles_rad) {
        for (x, y) in a.iter().zip(b) {
            assert_abs_diff_eq!(x, y, epsilon = 1e-9);
        }
    }
    assert!(cycle.repeat(0).is_err());
}

#[test]
fn bad_settings_are_refused() {
    let (p, params) = nominal();
    let model = nao();
    for (settings, field) in [
        (
            CycleSettings {
                rate_hz: 0.0,
                ..CycleSettings::default()
            },
            "rate_hz",
        ),
        (
            CycleSettings {
                lift_clearance_m: f64::NAN,
                ..CycleSettings::default()
            },
            "lift_clearance_m",
        ),
        (
            CycleSettings {
                cycle_duration_s: Some(1.1),
                ..CycleSettings::default()
            },
            "cycle_duration_s",
        ),
        (
            CycleSettings {
                rate_hz: 1e9,
                ..CycleSettings::default()
            },
            "rate_hz",
        ),
    ] {
        let message = build_cycle(&model, &p, &params, &settings)
            .unwrap_err()
            .to_string();
        assert!(message.contains(field), "{field}: {message}");
    }
    assert!(matches!(
        build_cycle(&model, &p, &params[..5], &CycleSettings::default()),
        Err(crawlgait_core::Error::Dimension { .. })
    ));
}

/// A robot whose profile names no trunk-edge frames cannot rest its trunk: a clear error at
/// once, naming the profile key.
#[test]
fn a_profile_without_trunk_supports_is_refused_with_the_key() {
    use crawlgait_core::kinematics::crawl_model::ElbowDistance;
    use crawlgait_core::kinematics::profile::RobotProfile;
    let data = |name: &str| {
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(name)
    };
    let robot = crawlgait_core::model::urdf::from_urdf_file(&data("test_humanoid.urdf")).unwrap();
    let text = std::fs::read_to_string(data("test_humanoid.toml")).unwrap();
    let profile = RobotProfile::from_toml_str(&text, "test_humanoid.toml").unwrap();
    let (model, _) = CrawlModel::new(
        std::sync::Arc::new(robot),
        profile,
        ElbowDistance::Given(0.4),
    )
    .unwrap();
    let (p, params) = nominal();
    let message = build_cycle(&model, &p, &params, &CycleSettings::default())
        .unwrap_err()
        .to_string();
    assert!(message.contains("contacts.trunk_edge"), "{message}");
}

/// For a stroke within the joint limits (the best feasible constant gait, theta3 -2.5 deg,
/// theta4 -30 deg, of `crawlgait run`) every frame of the cycle passes every check: limits,
/// speeds, torques with inertia on the planned contacts, floor, contacts and static stability.
/// Moving one arm at a time (the other standing on its forearm, then on its hand tip) is what
/// keeps the centre of mass over a support in the open-chain segments.
#[test]
fn every_frame_of_the_cycle_passes_the_checks() {
    use crawlgait_core::gait::checks::{CheckSettings, TorqueModel, check_motion};
    let model = nao();
    let (p, _) = nominal();
    let params = p.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    let cycle = build_cycle(&model, &p, &params, &CycleSettings::default()).unwrap();
    let report = check_motion(&model.robot, &cycle.frames, &CheckSettings::default()).unwrap();
    assert!(report.violations.is_empty(), "{:?}", report.violations);
    assert!(
        report
            .frame_torques
            .iter()
            .all(|f| f.model == TorqueModel::PlannedContacts),
        "a frame its planned contacts do not carry"
    );
    let margin = report.min_stability_margin_m.unwrap();
    println!("minimum stability margin {margin:.4} m");
    // Measured 0.0150 m (right_arm_forward: the left forearm and hand, the hips and the toes).
    assert!(margin > 0.01, "{margin}");
    assert!(cycle.lowest_point_m > -1e-6, "{}", cycle.lowest_point_m);
    // The default timing aims at the seed's speed (1 ft per 7 s); six segments of at least
    // 0.3 s each besides the stroke keep it below that (measured 30.3 mm/s), above the thesis's
    // real Nao (22.6-28.9 mm/s).
    println!(
        "{:.1} mm per cycle in {:.2} s = {:.1} mm/s",
        cycle.forward_distance_m * 1e3,
        cycle.duration_s,
        cycle.speed_m_s * 1e3
    );
    assert!(
        (0.025..0.051).contains(&cycle.speed_m_s),
        "{} m/s",
        cycle.speed_m_s
    );
}

/// The standing arm of `left_arm_forward` keeps its hand tip where it landed, on the floor, while
/// the trunk turns above it: the tip does not move between the segment's frames (1e-9 m) and its
/// contact point is on the floor; its forearm keeps its heading along the direction of travel.
#[test]
fn the_standing_arm_holds_its_hand_tip() {
    let model = nao();
    let cycle = cycle();
    let mut ws = model.workspace();
    let tip = model.frames.hand_tips[1];
    let elbow = model.frames.forearms[1][0];
    let r = model.geometry.elbow_height;
    let frames: Vec<&MotionFrame> = cycle
        .frames
        .iter()
        .filter(|f| f.segment == "left_arm_forward")
        .collect();
    assert!(frames.len() > 5);
    let mut first: Option<nalgebra::Vector3<f64>> = None;
    for f in &frames {
        forward_kinematics(&model.robot, &mut ws, &f.base, &f.q);
        let p = frame_placement(&model.robot, &ws, tip).translation.vector;
        let e = frame_placement(&model.robot, &ws, elbow).translation.vector;
        assert_abs_diff_eq!(p.z - r, 0.0, epsilon = 1e-6);
        let axis = (p - e).normalize();
        assert_abs_diff_eq!(axis.y, 0.0, epsilon = 1e-7);
        match first {
            None => first = Some(p),
            Some(q) => assert!((p - q).norm() < 1e-9, "tip moved {} m", (p - q).norm()),
        }
        assert!(f.contacts.iter().any(|c| c.frame == tip), "{}", f.time_s);
    }
}

/// The resting poses are chosen within the height limit (issue #12's 0.22 m profile on the Nao):
/// the whole cycle stays within it, and without the limit the set-down pose's head does not.
#[test]
fn the_cycle_stays_within_the_height_limit() {
    use crawlgait_core::gait::checks::{CheckSettings, check_motion};
    let model = nao();
    let (p, _) = nominal();
    let params = p.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    let height = |settings: &CycleSettings| {
        let cycle = build_cycle(&model, &p, &params, settings).unwrap();
        let report = check_motion(&model.robot, &cycle.frames, &CheckSettings::default()).unwrap();
        report.max_profile_height_m
    };
    let limited = height(&CycleSettings::default());
    let free = height(&CycleSettings {
        max_height_m: 1.0,
        ..CycleSettings::default()
    });
    println!("highest point {limited:.4} m within 0.22 m, {free:.4} m without a limit");
    assert!(limited <= 0.22 + 1e-9, "{limited}");
    assert!(free > 0.22, "{free}");
}

/// A cycle squeezed in time (a 0.15 s stroke, 0.15 s segments) has frames whose planned
/// contacts carry them at rest but not with their inertia; with the torque rule its segments are
/// slowed until every frame is carried by its planned contacts within the effort limits, and
/// the slowdown is reported.
#[test]
fn segments_are_slowed_to_keep_their_torques_within_the_limits() {
    use crawlgait_core::gait::checks::{CheckSettings, TorqueModel, check_motion};
    let model = nao();
    let (p, _) = nominal();
    let params = p.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    let outcome = |respect: bool| {
        let settings = CycleSettings {
            stroke_duration_s: Some(0.15),
            min_segment_s: 0.15,
            respect_torque_limits: respect,
            ..CycleSettings::default()
        };
        let cycle = build_cycle(&model, &p, &params, &settings).unwrap();
        let report = check_motion(&model.robot, &cycle.frames, &CheckSettings::default()).unwrap();
        let frames = || report.frame_torques.iter();
        let off_plan = frames()
            .filter(|f| f.model != TorqueModel::PlannedContacts)
            .count();
        let peak = frames().map(|f| f.peak_ratio).fold(0.0, f64::max);
        let slowdown = cycle
            .segments
            .iter()
            .map(|s| s.torque_slowdown)
            .fold(1.0, f64::max);
        (off_plan, peak, slowdown, cycle.duration_s)
    };
    let (fast_off, fast_peak, none, fast_s) = outcome(false);
    let (off, peak, factor, slowed_s) = outcome(true);
    println!(
        "{fast_off} frames off their plan, peak {fast_peak:.3} in {fast_s:.2} s; slowed by up \
         to {factor:.2}: {off} frames off their plan, peak {peak:.3} in {slowed_s:.2} s"
    );
    assert!(fast_off > 0 || fast_peak > 1.0, "{fast_off} {fast_peak}");
    assert!((none - 1.0).abs() < f64::EPSILON, "{none}");
    assert_eq!(off, 0);
    assert!(peak <= 1.0, "{peak}");
    assert!(
        factor > 1.0 && slowed_s > fast_s,
        "{factor} {slowed_s} {fast_s}"
    );
}

/// Issue #14 item 3: a resting sphere is a point on a link with a radius in the profile's
/// `[frames]` when the URDF has no sphere there (here the Nao's hip spheres made boxes inside
/// them): the cycle builds with the radius given, and without it the error names the key to add.
#[test]
fn a_resting_sphere_may_be_a_profile_point_with_a_radius() {
    use crawlgait_core::kinematics::crawl_model::ElbowDistance;
    use crawlgait_core::kinematics::profile::RobotProfile;
    let text = crawlgait_core::model::nao::NAO_URDF.replace(
        r#"<geometry><sphere radius="0.04"/></geometry>"#,
        r#"<geometry><box size="0.04 0.04 0.04"/></geometry>"#,
    );
    assert_ne!(text, crawlgait_core::model::nao::NAO_URDF);
    let robot = std::sync::Arc::new(
        crawlgait_core::model::urdf::from_urdf_str(&text, "boxed hips").unwrap(),
    );
    let (p, params) = nominal();
    let without = RobotProfile::nao();
    let (model, _) = CrawlModel::new(robot.clone(), without, ElbowDistance::Given(0.4)).unwrap();
    let message = build_cycle(&model, &p, &params, &CycleSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("l_hip_contact") && message.contains("radius_m"),
        "{message}"
    );
    let mut with = RobotProfile::nao();
    for name in ["l_hip_contact", "r_hip_contact"] {
        with.frames.get_mut(name).unwrap().radius_m = Some(0.04);
    }
    let (model, _) = CrawlModel::new(robot, with, ElbowDistance::Given(0.4)).unwrap();
    build_cycle(&model, &p, &params, &CycleSettings::default()).unwrap();
}
