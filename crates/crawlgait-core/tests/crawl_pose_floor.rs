//! The whole body against the floor over the seed's Table 1 grid, and the default elbow
//! distance d_e chosen for it (`crawl_model::choose_elbow_distance`).
//!
//! Finding: the closed chain keeps the joint points above the floor for every d_e of the joint
//! interval, but no d_e keeps every collision shape out of the floor over the whole grid. Two
//! corner poses bind against each other: at (theta3, theta4, alpha) = (45, 15, -30) deg the
//! shoulder is low (humerus at 30 deg) and the folded legs tip the trunk chest-down, so the torso
//! box (50 mm in front of the hip-shoulder axis) dips into the floor, less as d_e grows; at
//! (45, 15, -90) deg the knee folds towards the floor and the thigh dips in, more as d_e grows.
//! They cross (the least penetration of the worst pose, 17.1 mm) at about 0.4232 m; the default
//! d_e stays the middle of the joint interval (0.3998 m: 20.0 mm at worst, but 310 poses in the
//! floor against 549 at the crossing).
//!
//! Numbers are printed; see them with
//! `cargo test -p crawlgait-core --test crawl_pose_floor -- --nocapture`.

use std::collections::BTreeMap;

use approx::assert_abs_diff_eq;
use crawlgait_core::kinematics::crawl_model::BODY_FLOOR_TOLERANCE;
use crawlgait_core::kinematics::crawl_pose::{closed_chain_pose, shape_half_height};
use crawlgait_core::units::rad_to_deg;

mod crawl_pose_support;
use crawl_pose_support::*;

/// The two corner poses (degrees) that bind the clearance against each other.
const TORSO_CORNER: [f64; 3] = [45.0, 15.0, -30.0];
const THIGH_CORNER: [f64; 3] = [45.0, 15.0, -90.0];

#[test]
fn nao_table1_grid_bodies_above_the_floor() {
    let model = nao_model();
    let choice = model
        .elbow_distance_choice
        .clone()
        .expect("the default d_e is computed")
        .0;
    let clearance = model
        .body_clearance()
        .expect("the full search runs")
        .expect("the default d_e has a grid");
    let (_, joint_interval) =
        crawlgait_core::kinematics::crawl_model::CrawlModel::nao().expect("nao");
    assert_eq!(Some(choice.joint_interval), joint_interval);
    assert!(choice.body_interval.is_none(), "{choice:?}");
    let (low, high) = choice.joint_interval;
    assert_abs_diff_eq!(choice.elbow_distance, 0.5 * (low + high), epsilon = 1e-15);
    assert_abs_diff_eq!(
        model.chain.elbow_distance,
        choice.elbow_distance,
        epsilon = 0.0
    );
    println!(
        "joint interval [{low:.6}, {high:.6}] m; body interval {:?}; default d_e {:.6} m; \
         clearance {:.3} mm at {:?} deg; {} poses in the floor",
        choice.body_interval,
        choice.elbow_distance,
        clearance.clearance * 1000.0,
        clearance.lowest_pose.map(rad_to_deg),
        clearance.poses_in_floor
    );

    // The whole grid at the default d_e, through the full pose (an independent path).
    let mut ws = model.workspace();
    let (mut worst, mut in_floor) = (f64::INFINITY, 0);
    let mut by_shape: BTreeMap<String, usize> = BTreeMap::new();
    let mut by_alpha: BTreeMap<i64, usize> = BTreeMap::new();
    let mut by_theta3: BTreeMap<i64, usize> = BTreeMap::new();
    for degrees in table1_grid(1) {
        let pose = closed_chain_pose(&model, &mut ws, radians(degrees), TOE_X).expect("solves");
        worst = worst.min(pose.lowest_point);
        if pose.lowest_point >= -BODY_FLOOR_TOLERANCE {
            continue;
        }
        in_floor += 1;
        // The region that cannot be cleared at the default: a shallow humerus (the torso, hips
        // and thighs) or the steepest one (the thighs); every pose with alpha from -85 to
        // -55 deg clears.
        assert!(
            degrees[2] >= -52.5 || degrees[2] <= -87.5,
            "{degrees:?} deg: lowest collision point at z = {} m",
            pose.lowest_point
        );
        *by_alpha
            .entry((-degrees[2] * 10.0).round() as i64)
            .or_default() += 1;
        *by_theta3
            .entry((degrees[0] * 10.0).round() as i64)
            .or_default() += 1;
        for c in model.robot.collisions() {
            let placement = ws.body_placements[c.body] * c.placement;
            let bottom = placement.translation.vector.z
                - shape_half_height(c.shape, placement.rotation.matrix());
            if bottom < -BODY_FLOOR_TOLERANCE {
                *by_shape.entry(c.link.clone()).or_default() += 1;
            }
        }
    }
    println!("poses in the floor per shape: {by_shape:?}");
    println!("per -alpha (0.1 deg): {by_alpha:?}");
    println!("per theta3 (0.1 deg): {by_theta3:?}");
    assert_abs_diff_eq!(worst, clearance.clearance, epsilon = 1e-12);
    assert_eq!(in_floor, clearance.poses_in_floor);
    // The finding: about 20 mm of the worst pose stay in the floor at the default, 17 mm at the
    // best d_e.
    let (best_d_e, best_clearance) = clearance.max_clearance;
    println!(
        "highest clearance {:.3} mm at d_e {best_d_e:.6} m",
        best_clearance * 1000.0
    );
    assert!(
        (-0.021..-0.019).contains(&clearance.clearance),
        "{}",
        clearance.clearance
    );
    assert!(
        (-0.018..-0.016).contains(&best_clearance),
        "{best_clearance}"
    );
    assert!(best_clearance > clearance.clearance);

    // No d_e of the joint interval does better: the two corners alone never both clear.
    let corner_low = |d_e: f64, degrees: [f64; 3]| {
        let m = model.with_elbow_distance(d_e).expect("d_e");
        let mut ws = m.workspace();
        closed_chain_pose(&m, &mut ws, radians(degrees), TOE_X)
            .expect("solves")
            .lowest_point
    };
    let samples = 200;
    for i in 0..=samples {
        let d_e = low + (high - low) * i as f64 / samples as f64;
        let both = corner_low(d_e, TORSO_CORNER).min(corner_low(d_e, THIGH_CORNER));
        assert!(
            both <= best_clearance + 1e-9,
            "d_e {d_e}: corners at {both} m, above the best {best_clearance} m"
        );
    }
    // At the best d_e the two corners are equally deep (the crossing).
    let (torso, thigh) = (
        corner_low(best_d_e, TORSO_CORNER),
        corner_low(best_d_e, THIGH_CORNER),
    );
    println!(
        "at the best d_e: {TORSO_CORNER:?} deg lowest {:.4} mm, {THIGH_CORNER:?} deg {:.4} mm",
        torso * 1000.0,
        thigh * 1000.0
    );
    assert_abs_diff_eq!(torso, thigh, epsilon = 1e-6);
}
