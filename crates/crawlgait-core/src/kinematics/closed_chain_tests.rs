//! Tests of the closed chain: hand-solved cases, the Table 1 range, the thesis code's table.

use super::*;
use approx::assert_abs_diff_eq;
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

/// The original thesis code's lengths (naocrawl_sim), converted from mm to m.
fn nao_lengths() -> [f64; 5] {
    [
        45.19f64.hypot(93.5) / 1000.0,
        0.1029,
        0.100,
        0.1885,
        0.08975,
    ]
}

const NAO_ELBOW_DISTANCE: f64 = 0.430;

/// Toy chain for hand-solved cases: foot 3, straight sub-chain 4 (with theta3 = theta4 = 0),
/// humerus `l5`.
fn toy(l5: f64, elbow_distance: f64, elbow_height: f64) -> ClosedChain {
    let third = 4.0 / 3.0;
    ClosedChain::new([3.0, third, third, third, l5], elbow_distance, elbow_height).unwrap()
}

fn angle_difference(a: f64, b: f64) -> f64 {
    wrap_angle(a - b).abs()
}

fn deg(x: f64) -> f64 {
    x.to_radians()
}

/// The 2.5 deg Table 1 grid: theta3 -5..45, theta4 -30..15, alpha -90..-30 deg.
fn table1_grid() -> Vec<(f64, f64, f64)> {
    let mut grid = Vec::new();
    for i in 0..21 {
        for j in 0..19 {
            for k in 0..25 {
                grid.push((
                    deg(-5.0 + 2.5 * i as f64),
                    deg(-30.0 + 2.5 * j as f64),
                    deg(-90.0 + 2.5 * k as f64),
                ));
            }
        }
    }
    grid
}

#[test]
fn new_validates() {
    let l = nao_lengths();
    assert!(ClosedChain::new(l, 0.43, 0.0).is_ok());
    let mut bad = l;
    bad[2] = 0.0;
    assert!(matches!(
        ClosedChain::new(bad, 0.43, 0.0),
        Err(Error::InvalidParameter { .. })
    ));
    bad[2] = f64::NAN;
    assert!(matches!(
        ClosedChain::new(bad, 0.43, 0.0),
        Err(Error::NonFinite { .. })
    ));
    assert!(ClosedChain::new(l, -0.1, 0.0).is_err());
    assert!(ClosedChain::new(l, 0.43, -0.01).is_err());
    assert!(matches!(
        ClosedChain::new(l, 0.43, f64::INFINITY),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn hand_solved_three_four_five() {
    // Shoulder T = (d_e, -l5 sin(-pi/2)) = (3, 4), |T| = 5 = hypot(l1 = 3, K = 4): the foot
    // and the straight sub-chain meet at a right angle at the ankle. Roots: theta1 = 0 (ankle
    // on the floor at (3, 0), theta2 = pi/2) and theta1 = 2 atan(4/3) (theta2 = -pi/2).
    let chain = toy(4.0, 3.0, 0.0);
    let roots = chain.solve_all(0.0, 0.0, -FRAC_PI_2).unwrap();
    assert_eq!(roots.len(), 2);
    let high = roots[0];
    let theta1 = 2.0 * (4.0f64 / 3.0).atan();
    assert_abs_diff_eq!(high.theta[0], theta1, epsilon = 1e-14);
    assert_abs_diff_eq!(high.theta[1], -FRAC_PI_2, epsilon = 1e-14);
    assert_abs_diff_eq!(high.theta[4], -theta1, epsilon = 1e-14);
    assert_abs_diff_eq!(high.points[4][0], 3.0, epsilon = 1e-14);
    assert_abs_diff_eq!(high.points[4][1], 4.0, epsilon = 1e-14);
    let low = roots[1];
    assert_abs_diff_eq!(low.theta[0], 0.0, epsilon = 1e-14);
    assert_abs_diff_eq!(low.theta[1], FRAC_PI_2, epsilon = 1e-14);
    assert_abs_diff_eq!(angle_difference(low.theta[4], PI), 0.0, epsilon = 1e-14);
    assert_abs_diff_eq!(low.points[1][0], 3.0, epsilon = 1e-14);
    assert_abs_diff_eq!(low.points[1][1], 0.0, epsilon = 1e-14);
    for pose in &roots {
        assert!(chain.closure_error(pose) < 1e-14);
        assert_abs_diff_eq!(pose.points[5][0], 3.0, epsilon = 1e-14);
        assert_abs_diff_eq!(pose.points[5][1], 0.0, epsilon = 1e-14);
    }
    let chosen = chain.solve(0.0, 0.0, -FRAC_PI_2).unwrap();
    assert_abs_diff_eq!(chosen.theta[0], theta1, epsilon = 1e-14);
}

#[test]
fn both_roots_above_floor_picks_the_higher_ankle() {
    // T = (1, 5) with h_e = 1: theta1 = atan2(5, 1) +- acos((9 + 26 - 16) / (6 sqrt 26)),
    // both ankles above the floor (z = 2.29 and 1.37); solve picks the first.
    let chain = toy(4.0, 1.0, 1.0);
    let roots = chain.solve_all(0.0, 0.0, -FRAC_PI_2).unwrap();
    assert_eq!(roots.len(), 2);
    assert!(roots.iter().all(ClosedChainPose::is_above_floor));
    let gamma = 5.0f64.atan2(1.0);
    let beta = (19.0 / (6.0 * 26.0f64.sqrt())).acos();
    let chosen = chain.solve(0.0, 0.0, -FRAC_PI_2).unwrap();
    assert_abs_diff_eq!(chosen.theta[0], gamma + beta, epsilon = 1e-13);
    assert_abs_diff_eq!(
        chosen.points[1][1],
        3.0 * (gamma + beta).sin(),
        epsilon = 1e-13
    );
    assert!(chosen.points[1][1] > roots[1].points[1][1]);
    assert_abs_diff_eq!(roots[1].theta[0], gamma - beta, epsilon = 1e-13);
    // The generalised elbow height: the end point is at (d_e, h_e).
    assert_abs_diff_eq!(chosen.points[5][1], 1.0, epsilon = 1e-14);
    assert!(chain.closure_error(&chosen) < 1e-14);
}

#[test]
fn unreachable_below_floor_and_non_finite_are_typed_errors() {
    let chain = toy(4.0, 10.0, 0.0);
    assert!(chain.solve_all(0.0, 0.0, -FRAC_PI_2).unwrap().is_empty());
    match chain.solve(0.0, 0.0, -FRAC_PI_2) {
        Err(Error::Unreachable {
            distance,
            reach_min,
            reach_max,
            ..
        }) => {
            assert_abs_diff_eq!(distance, 116.0f64.sqrt(), epsilon = 1e-13);
            assert_abs_diff_eq!(reach_min, 1.0, epsilon = 1e-13);
            assert_abs_diff_eq!(reach_max, 7.0, epsilon = 1e-13);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    // |T| = 1.01 just above |l1 - K| = 1 with T = (d_e, 0.5): both roots fold the foot back
    // below the floor; the better root's ankle is at 3 sin(gamma + beta).
    let d_e = (1.01f64 * 1.01 - 0.25).sqrt();
    let chain = toy(0.5, d_e, 0.0);
    assert_eq!(chain.solve_all(0.0, 0.0, -FRAC_PI_2).unwrap().len(), 2);
    let gamma = 0.5f64.atan2(d_e);
    let beta = ((9.0 + 1.01 * 1.01 - 16.0) / (6.0f64 * 1.01)).acos();
    match chain.solve(0.0, 0.0, -FRAC_PI_2) {
        Err(Error::BelowFloor {
            joint,
            height,
            floor,
            ..
        }) => {
            assert_eq!(joint, "ankle");
            assert_abs_diff_eq!(height, 3.0 * (gamma + beta).sin(), epsilon = 1e-12);
            assert_abs_diff_eq!(floor, 0.0, epsilon = 0.0);
        }
        other => panic!("expected BelowFloor, got {other:?}"),
    }
    for bad in [f64::NAN, f64::INFINITY] {
        assert!(matches!(
            chain.solve(bad, 0.0, -1.0),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            chain.solve_all(0.0, 0.0, bad),
            Err(Error::NonFinite { .. })
        ));
    }
}

#[test]
fn folded_sub_chain_is_an_invalid_parameter() {
    // l2 = 1, l3 = 1, l4 = 2: theta3 = 0, theta4 = pi folds the shoulder back onto the ankle.
    let chain = ClosedChain::new([1.0, 1.0, 1.0, 2.0, 1.0], 1.0, 0.0).unwrap();
    assert!(matches!(
        chain.solve_all(0.0, PI, -1.0),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn hand_solved_elbow_distance_interval() {
    // l5 = 0.5, h_e = 0, alpha = -pi/2, straight sub-chain: T = (d_e, 0.5). Reach |T| <= 7 gives
    // d_e <= sqrt(48.75); the higher root's ankle reaches the floor at (-3, 0) when
    // |T - (-3, 0)| = 4, i.e. d_e = sqrt(15.75) - 3 (the other root is lower).
    let lengths = toy(0.5, 1.0, 0.0).lengths;
    let (low, high) = elbow_distance_interval(lengths, 0.0, 0.0, 0.0, -FRAC_PI_2).unwrap();
    assert_abs_diff_eq!(low, 15.75f64.sqrt() - 3.0, epsilon = 1e-9);
    assert_abs_diff_eq!(high, 48.75f64.sqrt(), epsilon = 1e-12);
    let pieces = elbow_distance_pieces(lengths, 0.0, 0.0, 0.0, -FRAC_PI_2);
    assert_eq!(pieces.len(), 1);
    // Bad input gives None rather than a panic.
    assert!(elbow_distance_interval(lengths, -1.0, 0.0, 0.0, -1.0).is_none());
    assert!(elbow_distance_interval(lengths, 0.0, f64::NAN, 0.0, -1.0).is_none());
}

#[test]
fn elbow_distance_interval_ends_are_solvable_and_tight() {
    let lengths = nao_lengths();
    for &(t3, t4, a) in &[
        (deg(16.5), deg(15.0), deg(-60.0)),
        (deg(-5.0), deg(-30.0), deg(-90.0)),
        (deg(45.0), deg(15.0), deg(-30.0)),
        (deg(20.0), deg(-10.0), deg(-45.0)),
    ] {
        let (low, high) = elbow_distance_interval(lengths, 0.0, t3, t4, a).unwrap();
        for d_e in [low, 0.5 * (low + high), high] {
            let chain = ClosedChain::new(lengths, d_e, 0.0).unwrap();
            let pose = chain.solve(t3, t4, a).unwrap();
            assert!(pose.is_above_floor());
            assert!(chain.closure_error(&pose) < 1e-12);
        }
        for d_e in [low - 1e-9, high + 1e-9] {
            if d_e > 0.0 {
                let chain = ClosedChain::new(lengths, d_e, 0.0).unwrap();
                assert!(chain.solve(t3, t4, a).is_err(), "d_e {d_e} should fail");
            }
        }
    }
}

#[test]
fn common_interval_is_the_intersection() {
    let lengths = nao_lengths();
    let poses = [
        (deg(0.0), deg(0.0), deg(-40.0)),
        (deg(30.0), deg(10.0), deg(-80.0)),
    ];
    let a = elbow_distance_interval(lengths, 0.0, poses[0].0, poses[0].1, poses[0].2).unwrap();
    let b = elbow_distance_interval(lengths, 0.0, poses[1].0, poses[1].1, poses[1].2).unwrap();
    let common = common_elbow_distance_interval(lengths, 0.0, poses.into_iter()).unwrap();
    assert_abs_diff_eq!(common.0, a.0.max(b.0), epsilon = 0.0);
    assert_abs_diff_eq!(common.1, a.1.min(b.1), epsilon = 0.0);
    assert!(common_elbow_distance_interval(lengths, 0.0, std::iter::empty()).is_none());
}

/// The figure for the report: the d_e range over which the whole 2.5 deg Table 1 grid is
/// solvable above the floor with the original code's lengths and h_e = 0, and whether the
/// original 430 mm lies in it. Also checks that every pose's success set is one piece.
#[test]
fn table1_grid_common_elbow_distance() {
    let lengths = nao_lengths();
    let grid = table1_grid();
    assert_eq!(grid.len(), 9975);
    let piece_counts: Vec<usize> = grid
        .par_iter()
        .map(|&(t3, t4, a)| elbow_distance_pieces(lengths, 0.0, t3, t4, a).len())
        .collect();
    assert!(
        piece_counts.iter().all(|&n| n == 1),
        "a pose has several pieces"
    );
    let (low, high) = common_elbow_distance_interval(lengths, 0.0, grid.iter().copied()).unwrap();
    // The scan-and-binding-poses search equals the intersection of every pose's own interval.
    let per_pose = grid
        .par_iter()
        .map(|&(t3, t4, a)| elbow_distance_interval(lengths, 0.0, t3, t4, a).unwrap())
        .reduce(
            || (f64::NEG_INFINITY, f64::INFINITY),
            |x, y| (x.0.max(y.0), x.1.min(y.1)),
        );
    assert_abs_diff_eq!(low, per_pose.0, epsilon = 0.0);
    assert_abs_diff_eq!(high, per_pose.1, epsilon = 0.0);
    let contains = (low..=high).contains(&NAO_ELBOW_DISTANCE);
    println!(
        "Table 1 grid (9975 poses), h_e = 0: common d_e interval [{:.6}, {:.6}] mm; \
         430 mm inside: {contains}",
        low * 1000.0,
        high * 1000.0
    );
    let chain = ClosedChain::new(lengths, NAO_ELBOW_DISTANCE, 0.0).unwrap();
    let (mut failing, mut both_above) = (0, 0);
    for &(t3, t4, a) in &grid {
        match chain.solve(t3, t4, a) {
            Ok(pose) => {
                // The documented choice: theta1 in (0, pi), knee bent forward (theta2 < 0).
                assert!(pose.theta[0] > 0.0 && pose.theta[0] < PI && pose.theta[1] < 0.0);
            }
            Err(_) => failing += 1,
        }
        let roots = chain.solve_all(t3, t4, a).unwrap();
        if roots.len() == 2 && roots.iter().all(ClosedChainPose::is_above_floor) {
            both_above += 1;
        }
    }
    println!(
        "d_e = 430 mm: {failing} poses not solvable above the floor, {both_above} with both \
         roots above it"
    );
    assert_eq!(contains, failing == 0);
    for d_e in [low, 0.5 * (low + high), high] {
        let chain = ClosedChain::new(lengths, d_e, 0.0).unwrap();
        for &(t3, t4, a) in grid.iter().step_by(7) {
            assert!(
                chain.solve(t3, t4, a).is_ok(),
                "d_e {d_e} pose {t3} {t4} {a}"
            );
        }
    }
}

/// Finds the reference table shared/reference/vrep3_TorqueTable1_5deg.txt above the crate
/// (the project's checkout has it at ../../../shared, a worktree one level deeper).
fn reference_table() -> Option<String> {
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .map(|dir| dir.join("shared/reference/vrep3_TorqueTable1_5deg.txt"))
        .find(|path| path.is_file())
        .and_then(|path| std::fs::read_to_string(path).ok())
}

#[test]
fn reproduces_the_original_code_reference_table() {
    let Some(text) = reference_table() else {
        println!("skipped: shared/reference/vrep3_TorqueTable1_5deg.txt not found");
        return;
    };
    let chain = ClosedChain::new(nao_lengths(), NAO_ELBOW_DISTANCE, 0.0).unwrap();
    let (mut rows, mut other_root, mut worst) = (0, 0, 0.0f64);
    for (number, line) in text.lines().enumerate() {
        let columns: Vec<f64> = line
            .split(',')
            .map(|c| c.trim().parse::<f64>().unwrap())
            .collect();
        assert_eq!(columns.len(), 14, "line {}", number + 1);
        // The inputs are on a 2.5 deg grid printed to 5 digits: snap them back.
        let snap = |r: f64| deg((r.to_degrees() / 2.5).round() * 2.5);
        let (t3, t4, a) = (snap(columns[2]), snap(columns[3]), snap(columns[5]));
        let roots = chain.solve_all(t3, t4, a).unwrap();
        let error = |pose: &ClosedChainPose| {
            (0..5)
                .map(|i| angle_difference(pose.theta[i], columns[i]))
                .fold(0.0, f64::max)
        };
        let best = roots.iter().map(error).fold(f64::INFINITY, f64::min);
        assert!(best < 1e-4, "line {}: error {best} rad", number + 1);
        worst = worst.max(best);
        rows += 1;
        if columns[0] < 0.0 {
            other_root += 1;
        } else {
            // The reference's usual root is the one solve() chooses.
            let pose = chain.solve(t3, t4, a).unwrap();
            assert!(error(&pose) < 1e-4, "line {}", number + 1);
        }
    }
    assert_eq!(rows, 1430);
    println!("reference rows {rows}, other root (theta1 < 0) {other_root}, worst {worst} rad");
}

proptest! {
    #[test]
    fn every_root_closes_over_the_table1_range(
        t3 in deg(-5.0)..deg(45.0),
        t4 in deg(-30.0)..deg(15.0),
        a in deg(-90.0)..deg(-30.0),
        d_e in 0.2f64..0.5,
        h_e in 0.0f64..0.03,
    ) {
        for elbow_distance in [NAO_ELBOW_DISTANCE, d_e] {
            let chain = ClosedChain::new(nao_lengths(), elbow_distance, h_e).unwrap();
            let roots = chain.solve_all(t3, t4, a).unwrap();
            for pose in &roots {
                let closure = chain.closure_error(pose);
                prop_assert!(closure < 1e-12, "closure {closure} m");
                let sum: f64 = pose.theta.iter().sum();
                prop_assert!(angle_difference(sum, a) < 1e-12);
                prop_assert!((pose.theta[2] - t3).abs() < 1e-15);
                prop_assert!((pose.theta[3] - t4).abs() < 1e-15);
                let points = chain.forward(pose.theta);
                for (p, q) in points.iter().zip(&pose.points) {
                    prop_assert!((p[0] - q[0]).abs() < 1e-15 && (p[1] - q[1]).abs() < 1e-15);
                }
            }
            if roots.len() == 2 {
                prop_assert!(roots[0].points[1][1] >= roots[1].points[1][1]);
            }
            match chain.solve(t3, t4, a) {
                Ok(pose) => {
                    prop_assert!(pose.is_above_floor());
                    prop_assert!(roots.contains(&pose));
                }
                Err(Error::Unreachable { .. }) => prop_assert!(roots.is_empty()),
                Err(Error::BelowFloor { height, .. }) => {
                    prop_assert!(height <= 0.0);
                    prop_assert!(roots.iter().all(|p| !p.is_above_floor()));
                }
                Err(other) => prop_assert!(false, "unexpected {other:?}"),
            }
        }
    }
}
