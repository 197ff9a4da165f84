//! The report's per-frame series against the frame checks of `crawlgait_core::gait::checks`,
//! which compute the same quantities and keep only their extremes: on a Nao crawl cycle the
//! smallest margin and the largest torque ratio of the series are the checks' own.

use crawlgait_core::gait::checks::{CheckSettings, check_motion};
use crawlgait_core::gait::cycle::{CycleSettings, build_cycle};
use crawlgait_core::gait::spline::{GaitParameterization, Parameterization, Seed12};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::units::deg_to_rad;
use crawlgait_report::series::frame_series;

#[test]
fn the_series_extremes_are_the_checks_extremes() {
    let (model, _) = CrawlModel::nao().unwrap();
    // The CLI's default stroke: alpha from -45 to -88 deg (the seed's -30 is beyond the Nao's
    // ankle limit).
    let parameterization = GaitParameterization::Seed12(Seed12 {
        alpha_start_rad: deg_to_rad(-45.0),
        alpha_end_rad: deg_to_rad(-88.0),
        ..Seed12::default()
    });
    let params = parameterization.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    let cycle = build_cycle(
        &model,
        &parameterization,
        &params,
        &CycleSettings::default(),
    )
    .unwrap();
    let robot = &model.robot;
    let report = check_motion(robot, &cycle.frames, &CheckSettings::default()).unwrap();
    let series = frame_series(robot, &cycle.frames).unwrap();
    assert_eq!(series.times_s.len(), cycle.frames.len());

    let margin = series
        .stability_margin_m
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let expected = report.min_stability_margin_m.unwrap();
    assert_eq!(
        margin.to_bits(),
        expected.to_bits(),
        "{margin} vs {expected}"
    );

    let mut peak = 0.0f64;
    for tau in series.torques_nm.iter().flatten() {
        for (j, joint) in robot.joints().iter().enumerate() {
            let effort = joint.limits.effort;
            if joint.mimic.is_none() && effort.is_finite() && effort > 0.0 {
                peak = peak.max(tau[j].abs() / effort);
            }
        }
    }
    // The series holds the quasi-static torques (no inertia) on the planned contacts.
    let expected = report.max_quasi_static_torque_ratio.unwrap().ratio;
    assert!(
        (peak - expected).abs() <= 1e-12 * expected,
        "{peak} vs {expected}"
    );
    // Some frames have torques and a margin, and the torso moves forward over the cycle.
    assert!(series.torques_nm.iter().filter(|t| t.is_some()).count() > cycle.frames.len() / 2);
    let (first, last) = (
        series.torso_xy_heading[0],
        series.torso_xy_heading[cycle.frames.len() - 1],
    );
    assert!((last[0] - first[0] - cycle.forward_distance_m).abs() < 1e-9);
}
