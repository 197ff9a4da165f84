//! Issue #16 item 1: the default elbow distance at every start comes from the grid's extreme
//! poses (`reachable_elbow_distance_interval_fast`, `choose_elbow_distance_fast`), not from
//! scans of the whole grid. These tests hold the fast answers to the full scans' bit for bit: on
//! the embedded Nao over the seed's Table 1 (where the fast path answers alone) and on grids
//! where it must hand over (a body interval exists, or a binding pose is no corner).

use crawlgait_core::kinematics::crawl_model::{
    CrawlModel, ElbowDistance, choose_elbow_distance, choose_elbow_distance_fast,
    reachable_elbow_distance_interval, reachable_elbow_distance_interval_fast,
};
use crawlgait_core::kinematics::profile::RobotProfile;
use crawlgait_core::units::deg_to_rad;

fn grid(theta3: (f64, f64, f64), theta4: (f64, f64, f64), alpha: (f64, f64, f64)) -> ElbowDistance {
    let d = |(a, b, c): (f64, f64, f64)| (deg_to_rad(a), deg_to_rad(b), deg_to_rad(c));
    ElbowDistance::MiddleOfCommonInterval {
        theta3: d(theta3),
        theta4: d(theta4),
        alpha: d(alpha),
    }
}

/// The grids compared: Table 1, sub-grids whose binding poses are not corners, one the body
/// clears (so the fast body check hands over to the full search).
fn grids() -> Vec<(&'static str, ElbowDistance)> {
    vec![
        ("table 1", ElbowDistance::table1()),
        (
            "table 1, theta3 from 10",
            grid((10.0, 45.0, 2.5), (-30.0, 15.0, 2.5), (-90.0, -30.0, 2.5)),
        ),
        (
            "table 1, coarse",
            grid((-5.0, 45.0, 5.0), (-30.0, 15.0, 7.5), (-85.0, -35.0, 5.0)),
        ),
        (
            "clearable middle",
            grid((10.0, 20.0, 5.0), (-10.0, 0.0, 5.0), (-65.0, -55.0, 5.0)),
        ),
    ]
}

fn given_model() -> CrawlModel {
    CrawlModel::new(
        crawlgait_core::model::nao(),
        RobotProfile::nao(),
        ElbowDistance::Given(0.4),
    )
    .expect("the Nao at 0.4 m")
    .0
}

#[test]
fn the_fast_joint_interval_is_the_full_scans() {
    let model = given_model();
    for (name, grid) in grids() {
        let full = reachable_elbow_distance_interval(&model.geometry, &grid).expect(name);
        let fast = reachable_elbow_distance_interval_fast(&model.geometry, &grid).expect(name);
        println!("{name}: full {full:?}, fast {fast:?}");
        assert_eq!(full.0.to_bits(), fast.0.to_bits(), "{name}: low end");
        assert_eq!(full.1.to_bits(), fast.1.to_bits(), "{name}: high end");
    }
}

#[test]
fn the_fast_choice_is_the_full_searchs() {
    let model = given_model();
    for (name, grid) in grids() {
        let joint = reachable_elbow_distance_interval(&model.geometry, &grid).expect(name);
        let poses = grid.grid_poses();
        let (full, _) = choose_elbow_distance(&model, &poses, joint).expect(name);
        let fast =
            choose_elbow_distance_fast(&model, &poses, &grid.extreme_poses(), joint).expect(name);
        println!("{name}: {fast:?}");
        assert_eq!(full.joint_interval, fast.joint_interval, "{name}");
        assert_eq!(full.body_interval, fast.body_interval, "{name}");
        assert_eq!(
            full.elbow_distance.to_bits(),
            fast.elbow_distance.to_bits(),
            "{name}"
        );
    }
}

/// The embedded Nao's default, the value every downstream number depends on: the middle of its
/// joint interval [0.3642, 0.4354] m, 0.3998 m, as before the fast path.
#[test]
fn the_nao_default_is_unchanged() {
    let (model, joint) = CrawlModel::nao().expect("the embedded Nao");
    let (low, high) = joint.expect("computed");
    assert_eq!(
        low.to_bits(),
        0.364_231_777_620_704_7_f64.to_bits(),
        "{low}"
    );
    assert_eq!(
        high.to_bits(),
        0.435_400_140_449_135_1_f64.to_bits(),
        "{high}"
    );
    assert_eq!(
        model.chain.elbow_distance.to_bits(),
        (0.5 * (low + high)).to_bits()
    );
    let (choice, grid) = model.elbow_distance_choice.expect("computed");
    assert!(choice.body_interval.is_none());
    assert_eq!(grid, ElbowDistance::table1());
}

#[test]
fn extreme_poses_are_the_corners_and_the_centre() {
    let poses = ElbowDistance::table1().extreme_poses();
    assert_eq!(poses.len(), 9);
    let degrees: Vec<[f64; 3]> = poses.iter().map(|p| p.map(f64::to_degrees)).collect();
    for (t3, t4, a) in [
        (-5.0, -30.0, -90.0),
        (45.0, 15.0, -30.0),
        (20.0, -7.5, -60.0),
    ] {
        assert!(
            degrees.iter().any(|p| (p[0] - t3).abs() < 1e-9
                && (p[1] - t4).abs() < 1e-9
                && (p[2] - a).abs() < 1e-9),
            "({t3}, {t4}, {a}) in {degrees:?}"
        );
    }
    assert!(ElbowDistance::Given(0.4).extreme_poses().is_empty());
}
