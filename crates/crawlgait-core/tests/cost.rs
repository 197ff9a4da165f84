//! Integration tests of the gait cost (seed eqs 4.29-4.35, `gait::cost`), needing nothing
//! outside the repository: synthetic torque tables on the seed's Table 1 grid whose torques are
//! known analytic functions, so the torque cost is hand-computed (constant torques: exact;
//! torques linear in alpha along a linear-alpha gait: the trapezoid error is known in closed
//! form), plus the indicators, the penalty, the fast evaluation against the reference one and
//! the settings checks. The optimizers on the V-REP table: `cost_optimizers.rs`.

mod common;
mod cost_support;

use approx::assert_relative_eq;
use cost_support::*;
use crawlgait_core::Error;
use crawlgait_core::gait::cost::{CostBreakdown, CostModel, CostSettings};
use crawlgait_core::gait::spline::{
    Code9, GaitParameterization, NaturalSpline, Parameterization, dot4,
};
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::table::{PoseStatus, TorqueTable};
use crawlgait_core::units::deg_to_rad;
use proptest::prelude::*;

#[test]
fn constant_torques_give_duration_times_weighted_squares() {
    let c = [0.7, -1.3, 2.1, 0.4];
    let table = synthetic_table(Grid3::table1(), |_| c);
    for (duration, weights) in [(1.0, [1.0, 1.0, 1.0, 5.0]), (1.3, [0.5, 2.0, 0.0, 3.0])] {
        let settings = CostSettings {
            weights,
            ..Default::default()
        };
        let gait = seed12(-30.0, -88.0, duration);
        let cost = cost_model(&table, gait, settings);
        let (theta3, theta4) = (deg_to_rad(20.0), deg_to_rad(-7.5));
        let b = evaluate(&cost, &gait.nominal_parameters(theta3, theta4));
        assert_relative_eq!(b.violations.no_torque_s, 0.0, epsilon = 1e-15);
        let expected: f64 = duration * (0..4).map(|i| weights[i] * c[i] * c[i]).sum::<f64>();
        assert_relative_eq!(b.torque_cost, expected, max_relative = 1e-12);
    }
}

#[test]
fn torques_linear_in_alpha_have_the_closed_form_trapezoid_error() {
    // tau_i = a_i + b_i alpha: trilinear interpolation reproduces it (up to rounding), and along
    // alpha(t) = s + r t the integrand c_tau(t) = sum w_i (a_i + b_i alpha(t))^2 is a quadratic
    // in t. Simpson's rule is exact for it, and the trapezoid rule on N samples (h = T/(N-1))
    // exceeds the exact integral by exactly T h^2 f'' / 12 with f'' = 2 r^2 sum w_i b_i^2.
    let a = [0.3, -0.8, 1.1, 0.2];
    let slope = [0.9, 1.7, -0.6, 0.5];
    let table = synthetic_table(Grid3::table1(), |[_, _, alpha]| {
        [0, 1, 2, 3].map(|i| a[i] + slope[i] * alpha)
    });
    let duration = 1.0;
    let gait = seed12(-30.0, -88.0, duration);
    let weights = CostSettings::default().weights;
    let (s, e) = (gait.alpha_start_rad, gait.alpha_end_rad);
    let r = (e - s) / duration;
    let c_tau = |t: f64| -> f64 {
        (0..4)
            .map(|i| weights[i] * (a[i] + slope[i] * (s + r * t)).powi(2))
            .sum()
    };
    let exact = duration / 6.0 * (c_tau(0.0) + 4.0 * c_tau(0.5 * duration) + c_tau(duration));
    let second_derivative =
        2.0 * r * r * (0..4).map(|i| weights[i] * slope[i].powi(2)).sum::<f64>();
    for samples in [2, 11, 101, 1001] {
        let settings = CostSettings {
            samples,
            ..Default::default()
        };
        let cost = cost_model(&table, gait, settings);
        let params = gait.nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5));
        let b = evaluate(&cost, &params);
        let h = duration / (samples - 1) as f64;
        let predicted_error = duration * h * h * second_derivative / 12.0;
        let error = b.torque_cost - exact;
        println!(
            "linear-in-alpha torques, {samples} samples: trapezoid {:.12}, exact {exact:.12}, \
             error {error:.3e} (relative {:.3e}), predicted {predicted_error:.3e}",
            b.torque_cost,
            error / exact
        );
        assert_relative_eq!(error, predicted_error, epsilon = 1e-11, max_relative = 1e-6);
        if samples == 101 {
            // The default quadrature is within 1e-4 of the exact integral here.
            assert!(
                (error / exact).abs() < 1e-4,
                "relative error {}",
                error / exact
            );
        }
    }
}

#[test]
fn default_quadrature_agrees_with_a_ten_times_finer_one() {
    let table = synthetic_table(Grid3::table1(), smooth_torques);
    let (coarse, fine, relative) = quadrature_relative_difference(&table, &curved_params());
    println!(
        "synthetic smooth torques, curved gait: 101 samples {coarse:.10}, 1001 samples \
         {fine:.10}, relative difference {relative:.3e}"
    );
    assert!(relative < 1e-3, "relative difference {relative}");
}

#[test]
fn theta4_outside_the_table_counts_the_time_outside() {
    // theta4 goes linearly from 5 to 25 deg; the table stops at 15 deg: outside for t > T/2.
    let table = synthetic_table(Grid3::table1(), smooth_torques);
    let gait = seed12(-30.0, -88.0, 1.0);
    let cost = cost_model(&table, gait, CostSettings::default());
    let params = controls_deg([20.0; 4], line(5.0, 25.0), line(-30.0, -88.0));
    let b = evaluate(&cost, &params);
    let dt = cost.times()[1];
    println!(
        "theta4 5 -> 25 deg: theta4_range_s = {}",
        b.violations.theta4_range_s
    );
    assert!((b.violations.theta4_range_s - 0.5).abs() <= dt);
    assert_relative_eq!(b.violations.theta3_range_s, 0.0);
    assert_relative_eq!(b.violations.alpha_rate_s, 0.0);
    assert_relative_eq!(b.violations.alpha_range_s, 0.0);
    assert!(b.violation_measure > 0.0);
}

#[test]
fn increasing_alpha_counts_the_rate_and_range_indicators() {
    // alpha controls [s, s + x, s + x, e] with x = (s - e)/3: d alpha/du is proportional to
    // v^2 - 4 u^2 (u = t/T, v = 1 - u), so alpha increases exactly for u < 1/3, and
    // alpha - s = (s - e) u (1 - u - u^2) > 0 exactly for u < (sqrt 5 - 1)/2.
    let table = synthetic_table(Grid3::table1(), smooth_torques);
    let duration = 1.0;
    let gait = seed12(-30.0, -88.0, duration);
    let cost = cost_model(&table, gait, CostSettings::default());
    let x = (-30.0 - -88.0) / 3.0;
    let params = controls_deg([20.0; 4], [-7.5; 4], [-30.0, -30.0 + x, -30.0 + x, -88.0]);
    let b = evaluate(&cost, &params);
    let dt = cost.times()[1];
    let golden = (5.0f64.sqrt() - 1.0) / 2.0;
    println!(
        "alpha rising then falling: alpha_rate_s = {} (expected ~{:.4}), alpha_range_s = {} \
         (expected ~{golden:.4})",
        b.violations.alpha_rate_s,
        duration / 3.0,
        b.violations.alpha_range_s
    );
    assert!((b.violations.alpha_rate_s - duration / 3.0).abs() <= dt);
    assert!((b.violations.alpha_range_s - golden * duration).abs() <= dt);
    // The nominal (monotone) gait has neither.
    let nominal = evaluate(
        &cost,
        &gait.nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5)),
    );
    assert_relative_eq!(nominal.violations.alpha_rate_s, 0.0);
    assert_relative_eq!(nominal.violations.alpha_range_s, 0.0);
}

#[test]
fn violation_constant_scales_the_penalty_only() {
    let table = synthetic_table(Grid3::table1(), smooth_torques);
    let gait = seed12(-30.0, -88.0, 1.0);
    let params = controls_deg([20.0; 4], line(5.0, 25.0), [-30.0, -20.0, -60.0, -88.0]);
    let breakdowns: Vec<(f64, CostBreakdown)> = [1e5, 1e2, 0.0]
        .into_iter()
        .map(|violation_constant| {
            let settings = CostSettings {
                violation_constant,
                ..Default::default()
            };
            (
                violation_constant,
                evaluate(&cost_model(&table, gait, settings), &params),
            )
        })
        .collect();
    let reference = breakdowns[0].1;
    assert!(reference.violations.total_s() > 0.0);
    for (violation_constant, b) in &breakdowns {
        assert_eq!(b.torque_cost.to_bits(), reference.torque_cost.to_bits());
        assert_eq!(b.violations, reference.violations);
        assert_eq!(
            b.violation_measure.to_bits(),
            reference.violation_measure.to_bits()
        );
        assert_relative_eq!(
            b.penalty,
            violation_constant * b.violations.total_s(),
            max_relative = 1e-15
        );
        assert_relative_eq!(
            b.seed_total,
            b.torque_cost + b.penalty,
            max_relative = 1e-15
        );
    }
}

fn shared_synthetic_cost() -> &'static CostModel {
    static COST: std::sync::OnceLock<CostModel> = std::sync::OnceLock::new();
    COST.get_or_init(|| {
        let table = synthetic_table(Grid3::table1(), smooth_torques);
        cost_model(&table, seed12(-30.0, -88.0, 1.0), CostSettings::default())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Feasibility for the optimizer is exactly "no indicator on", and the measure is never
    /// below the indicator time.
    #[test]
    fn violation_measure_is_zero_iff_no_indicator_is_on(
        theta3 in prop::array::uniform4(-10.0f64..50.0),
        theta4 in prop::array::uniform4(-35.0f64..20.0),
        alpha_inner in prop::array::uniform2(-95.0f64..-25.0),
    ) {
        let cost = shared_synthetic_cost();
        let params = controls_deg(theta3, theta4, [-30.0, alpha_inner[0], alpha_inner[1], -88.0]);
        let b = evaluate(cost, &params);
        let total = b.violations.total_s();
        prop_assert_eq!(b.violation_measure > 0.0, total > 0.0);
        prop_assert!(b.violation_measure >= total);
        prop_assert!(b.violation_measure >= 0.0 && total >= 0.0);
        prop_assert!(b.torque_cost.is_finite() && b.torque_cost >= 0.0);
    }
}

/// Tolerances of the fast cost against the reference evaluation: the two differ only in the
/// rounding of the trilinear interpolant (the fast path's torque polynomial and corner weights
/// against nested linear interpolations; a few ulps, 2e-15 relative in the torque cost at worst
/// over 20,000 random gaits), so the torque cost agrees to 1e-12 relative. The indicator times
/// sum the same samples' quadrature weights, so they are equal unless an indicator value lies
/// within rounding of its threshold; they are checked to the same 1e-12 (the fast path's "safe
/// cell" shortcut only skips cells where no indicator can turn on).
const FAST_RELATIVE: f64 = 1e-12;

fn assert_fast_equals_reference(cost: &CostModel, params: &[f64]) {
    let mut scratch = cost.scratch();
    let fast = cost
        .evaluate(params, &mut scratch)
        .unwrap_or_else(|e| panic!("{e}"));
    let reference = cost
        .evaluate_reference(params, &mut scratch)
        .unwrap_or_else(|e| panic!("{e}"));
    let close = |a: f64, b: f64| (a - b).abs() <= FAST_RELATIVE * (1.0 + a.abs().max(b.abs()));
    assert!(
        close(fast.torque_cost, reference.torque_cost),
        "torque cost {} vs reference {}",
        fast.torque_cost,
        reference.torque_cost
    );
    let (f, r) = (fast.violations, reference.violations);
    for (name, a, b) in [
        ("theta3", f.theta3_range_s, r.theta3_range_s),
        ("theta4", f.theta4_range_s, r.theta4_range_s),
        ("alpha", f.alpha_range_s, r.alpha_range_s),
        ("hip", f.hip_height_s, r.hip_height_s),
        ("rate", f.alpha_rate_s, r.alpha_rate_s),
        ("limits", f.joint_limits_s, r.joint_limits_s),
        ("floor", f.body_in_floor_s, r.body_in_floor_s),
        ("no torque", f.no_torque_s, r.no_torque_s),
    ] {
        assert!(close(a, b), "{name} violation {a} s vs reference {b} s");
    }
    assert!(close(fast.violation_measure, reference.violation_measure));
    assert!(close(fast.seed_total, reference.seed_total));
}

/// A synthetic table with a patch of unsolved poses (so some cells cannot be interpolated).
fn synthetic_table_with_holes() -> TorqueTable {
    let mut table = synthetic_table(Grid3::table1(), smooth_torques);
    for (index, pose) in table.poses.iter_mut().enumerate() {
        let (i3, i4, ia) = table.grid.indices(index);
        if (8..11).contains(&i3) && (5..9).contains(&i4) && ia % 7 == 3 {
            pose.status = PoseStatus::Infeasible;
            pose.torques_nm.iter_mut().for_each(|t| *t = f64::NAN);
        }
    }
    table
}

/// The cost models the fast path is checked on: Seed12 and Code9 on the synthetic table with
/// holes, and on the V-REP table when present (real non-Ok poses and joint-limit violations).
fn fast_check_models() -> &'static Vec<CostModel> {
    static MODELS: std::sync::OnceLock<Vec<CostModel>> = std::sync::OnceLock::new();
    MODELS.get_or_init(|| {
        let model = nao();
        let mut tables = vec![synthetic_table_with_holes()];
        tables.extend(vrep_table());
        let mut models = Vec::new();
        for table in &tables {
            for gait in [
                GaitParameterization::Seed12(seed12(-30.0, -88.0, 1.0)),
                GaitParameterization::Code9(Code9::default()),
                // Piecewise: the fast path samples through `sample_into`.
                GaitParameterization::NaturalSpline(NaturalSpline {
                    alpha_end_rad: deg_to_rad(-88.0),
                    ..NaturalSpline::with_knots(4)
                }),
            ] {
                for joint_limits in [true, false] {
                    let settings = CostSettings {
                        joint_limits,
                        ..Default::default()
                    };
                    models.push(
                        CostModel::new(&model, table, gait, settings)
                            .unwrap_or_else(|e| panic!("{e}")),
                    );
                }
            }
        }
        models
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The fast cost equals the straightforward reference evaluation on random parameter
    /// vectors: uniform in the bounds widened by a quarter of their range on each side (so gaits
    /// leave the table and are clamped), and near the grid-centre nominal gait (mostly inside).
    #[test]
    fn fast_cost_equals_the_reference_evaluation(
        unit in prop::collection::vec(-0.25f64..1.25, 12),
        near_nominal in any::<bool>(),
    ) {
        for cost in fast_check_models() {
            let (lower, upper) = cost.parameterization.bounds();
            let nominal = cost
                .parameterization
                .nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5));
            let params: Vec<f64> = (0..lower.len())
                .map(|j| {
                    let range = upper[j] - lower[j];
                    if near_nominal {
                        nominal[j] + 0.2 * range * (unit[j] - 0.5)
                    } else {
                        lower[j] + range * unit[j]
                    }
                })
                .collect();
            assert_fast_equals_reference(cost, &params);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The cubic weights the fast cost precomputes per sample time give the very bits of
    /// `Parameterization::evaluate` (so the range and rate indicators match the reference's
    /// exactly), for Seed12 and Code9 at any time and parameters.
    #[test]
    fn cubic_weights_reproduce_the_spline_bits(
        params in prop::collection::vec(-2.0f64..2.0, 12),
        unit_time in -0.1f64..1.1,
    ) {
        for gait in [
            GaitParameterization::Seed12(seed12(-30.0, -88.0, 1.3)),
            GaitParameterization::Code9(Code9::default()),
        ] {
            let x = &params[..gait.dimension()];
            let t = unit_time * gait.duration_s();
            let (angles, rates) = gait.evaluate(x, t).unwrap_or_else(|e| panic!("{e}"));
            let w = gait.cubic_weights(t).unwrap_or_else(|| panic!("{gait:?} is cubic"));
            let c = gait
                .cubic_coefficients(x)
                .unwrap_or_else(|e| panic!("{e}"))
                .unwrap_or_else(|| panic!("{gait:?} is cubic"));
            for k in 0..3 {
                prop_assert_eq!(dot4(&w.values, &c[k]).to_bits(), angles[k].to_bits());
                prop_assert_eq!(dot4(&w.rates, &c[k]).to_bits(), rates[k].to_bits());
            }
        }
        let natural = GaitParameterization::NaturalSpline(NaturalSpline::with_knots(4));
        prop_assert!(natural.cubic_weights(0.5).is_none());
        let coefficients = natural.cubic_coefficients(&params[..10]);
        prop_assert!(matches!(coefficients, Ok(None)));
    }
}

#[test]
fn fast_cost_equals_the_reference_on_the_nominal_gaits() {
    for cost in fast_check_models() {
        for (theta3, theta4) in [(20.0, -7.5), (16.5, 27.5), (-5.0, -30.0), (45.0, 15.0)] {
            let params = cost
                .parameterization
                .nominal_parameters(deg_to_rad(theta3), deg_to_rad(theta4));
            assert_fast_equals_reference(cost, &params);
        }
    }
}

#[test]
fn bad_settings_are_typed_errors() {
    let table = synthetic_table(Grid3::table1(), smooth_torques);
    let gait = GaitParameterization::Seed12(seed12(-30.0, -88.0, 1.0));
    let bad = [
        CostSettings {
            samples: 0,
            ..Default::default()
        },
        CostSettings {
            samples: 1,
            ..Default::default()
        },
        CostSettings {
            weights: [1.0, -1.0, 1.0, 5.0],
            ..Default::default()
        },
        CostSettings {
            weights: [1.0, 1.0, f64::NAN, 5.0],
            ..Default::default()
        },
        CostSettings {
            violation_constant: f64::NAN,
            ..Default::default()
        },
        CostSettings {
            violation_constant: -1.0,
            ..Default::default()
        },
        CostSettings {
            violation_constant: f64::INFINITY,
            ..Default::default()
        },
    ];
    let model = nao();
    for settings in bad {
        assert!(
            matches!(settings.validate(), Err(Error::InvalidParameter { .. })),
            "{settings:?} validated"
        );
        assert!(
            matches!(
                CostModel::new(&model, &table, gait, settings.clone()),
                Err(Error::InvalidParameter { .. })
            ),
            "{settings:?} accepted by CostModel::new"
        );
    }
    // Two samples is the smallest valid quadrature.
    assert!(
        CostSettings {
            samples: 2,
            ..Default::default()
        }
        .validate()
        .is_ok()
    );
    // A bad parameterization.
    let bad_gait = GaitParameterization::Seed12(seed12(-30.0, -88.0, 0.0));
    assert!(CostModel::new(&model, &table, bad_gait, CostSettings::default()).is_err());
    // A table without the four pitch joints.
    let mut missing = table.clone();
    missing.torque_names[2] = "LAnkleRoll".to_string();
    assert!(matches!(
        CostModel::new(&model, &missing, gait, CostSettings::default()),
        Err(Error::FileFormat { .. })
    ));
    // A parameter vector of the wrong length.
    let cost = CostModel::new(&model, &table, gait, CostSettings::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(
        cost.evaluate(&[0.0; 11], &mut cost.scratch()),
        Err(Error::Dimension { .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Part 2: the V-REP table and the optimizers.
