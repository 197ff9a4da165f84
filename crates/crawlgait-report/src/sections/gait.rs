//! The closed-chain phase: theta3, theta4 and alpha over t (optimized against the best
//! nominal), the optimizer's convergence, and where the torque goes (the weighted torque cost
//! over (theta3, theta4) at a few alpha values of the torque table, the optimized path on it).

use crawlgait_core::gait::cost::SampledGait;
use crawlgait_core::statics::table::{PoseStatus, TorqueTable};
use crawlgait_core::units::rad_to_deg;

use super::figure;
use crate::input::{ElbowCandidateEntry, ElbowSearchEntry, GenerationEntry, ReportInput};
use crate::plots::{Cell, HeatMap, Line, LinePlot, PALETTE, heat_map, line_plot};
use crate::{Error, Result};

fn angle_points(gait: &SampledGait, values: &[f64]) -> Vec<(f64, f64)> {
    gait.times_s
        .iter()
        .zip(values)
        .map(|(&t, &v)| (t, rad_to_deg(v)))
        .collect()
}

/// theta3, theta4 and alpha over t, with the table's range as limits.
pub fn closed_chain(input: &ReportInput) -> Result<String> {
    let (opt, nom) = (&input.gait.trajectory, &input.nominal);
    let grid = &input.table.grid;
    /// Name, optimized and nominal values (rad), the table's range (rad).
    type Angle<'a> = (&'a str, &'a [f64], &'a [f64], [f64; 2]);
    let angles: [Angle; 3] = [
        (
            "theta3 (knee)",
            &opt.theta3_rad,
            &nom.theta3_rad,
            [grid.theta3.min, grid.theta3.max()],
        ),
        (
            "theta4 (hip)",
            &opt.theta4_rad,
            &nom.theta4_rad,
            [grid.theta4.min, grid.theta4.max()],
        ),
        (
            "alpha (humerus below the floor)",
            &opt.alpha_rad,
            &nom.alpha_rad,
            [grid.alpha.min, grid.alpha.max()],
        ),
    ];
    let mut s = String::from(
        "<section id=\"gait\"><h2>The closed-chain gait</h2>\n<p>The stroke over its spline \
         duration T, optimized against the best nominal gait (theta3 and theta4 constant, alpha \
         linear). Dashed red: the torque table's range, outside which the cost counts a \
         violation.</p>\n<div class=\"row\">\n",
    );
    for (k, (name, o, n, limits)) in angles.into_iter().enumerate() {
        let plot = LinePlot {
            title: name.to_string(),
            x_label: "t (s)".into(),
            y_label: "angle (deg)".into(),
            lines: vec![
                Line::solid("optimized", angle_points(opt, o), PALETTE[0]),
                Line::dashed("best nominal", angle_points(nom, n), PALETTE[1]),
            ],
            limits: limits.iter().map(|&l| rad_to_deg(l)).collect(),
            size: (400, 260),
        };
        s += &figure(
            &format!("gait-{k}"),
            &line_plot(&plot)?,
            &format!("{name} over t, optimized and best nominal"),
        );
    }
    s.push_str("</div>\n");
    if let Some(search) = &input.gait.elbow_distance_search {
        s += &elbow_search(search)?;
    }
    s += &convergence(&input.gait.history)?;
    s += &torque_map(input)?;
    s.push_str("</section>\n");
    Ok(s)
}

/// The elbow distance's search: each candidate's screening torque cost and planned speed over
/// d_e, the playable ones (feasible, no unplayable failed check of their cycle) apart.
fn elbow_search(search: &ElbowSearchEntry) -> Result<String> {
    let mm = |d: f64| 1e3 * d;
    let playable = |c: &&ElbowCandidateEntry| c.feasible && c.cycle_failures == 0;
    let points = |keep: &dyn Fn(&&ElbowCandidateEntry) -> bool,
                  value: &dyn Fn(&ElbowCandidateEntry) -> Option<f64>| {
        search
            .candidates
            .iter()
            .filter(|c| keep(c))
            .filter_map(|c| value(c).map(|v| (mm(c.elbow_distance_m), v)))
            .collect::<Vec<_>>()
    };
    let torque = |c: &ElbowCandidateEntry| Some(c.torque_cost_n2m2s);
    let speed = |c: &ElbowCandidateEntry| c.speed_m_s.map(|v| 1e3 * v);
    let mut s = format!(
        "<h3>The toe-to-elbow distance, searched with the gait</h3>\n<p>Each candidate d_e with \
         its own torque table, a screening optimization and its whole cycle built and checked; \
         ranked feasible first, then by the cycle's unplayable failed checks (a joint beyond a \
         limit, a body in the floor), then by torque cost. Chosen: {:.4} m; the default (the \
         middle of the reachable interval): {:.4} m. Dashed: every candidate; solid: the \
         playable ones.</p>\n<div class=\"row\">\n",
        search.chosen_elbow_distance_m, search.default_elbow_distance_m
    );
    for (k, (title, y_label, value)) in [
        (
            "screening torque cost over d_e",
            "torque cost (N^2 m^2 s)",
            &torque as &dyn Fn(&ElbowCandidateEntry) -> Option<f64>,
        ),
        ("planned speed over d_e", "speed (mm/s)", &speed),
    ]
    .into_iter()
    .enumerate()
    {
        let plot = LinePlot {
            title: title.to_string(),
            x_label: "d_e (mm)".into(),
            y_label: y_label.into(),
            lines: vec![
                Line::dashed("every candidate", points(&|_| true, value), PALETTE[1]),
                Line::solid("playable", points(&playable, value), PALETTE[0]),
            ],
            limits: Vec::new(),
            size: (400, 260),
        };
        s += &figure(
            &format!("elbow-{k}"),
            &line_plot(&plot)?,
            &format!(
                "{title}, the chosen d_e {:.1} mm",
                mm(search.chosen_elbow_distance_m)
            ),
        );
    }
    s.push_str("</div>\n");
    Ok(s)
}

fn log10_points(
    history: &[&GenerationEntry],
    value: fn(&GenerationEntry) -> Option<f64>,
) -> Vec<(f64, f64)> {
    history
        .iter()
        .map(|g| {
            let y = value(g).filter(|v| *v > 0.0).map_or(f64::NAN, f64::log10);
            (g.generation as f64, y)
        })
        .collect()
}

/// Best and median (or, in older files, mean) cost per generation, one plot per optimizer run.
pub fn convergence(history: &[GenerationEntry]) -> Result<String> {
    let mut runs: Vec<u64> = history.iter().map(|g| g.run).collect();
    runs.dedup();
    let mut s = String::from(
        "<h3>The optimizer's convergence</h3>\n<p>The cost per generation (torque cost plus \
         the violation penalty), on a log scale: the best so far and the generation's median.</p>\n<div class=\"row\">\n",
    );
    for run in runs {
        let gens: Vec<&GenerationEntry> = history.iter().filter(|g| g.run == run).collect();
        let has_median = gens.iter().any(|g| g.median_cost.is_some());
        let (spread_label, spread): (&str, fn(&GenerationEntry) -> Option<f64>) = if has_median {
            ("generation median", |g| g.median_cost)
        } else {
            ("generation mean", |g| g.mean_cost)
        };
        let plot = LinePlot {
            title: format!("run {}", run + 1),
            x_label: "generation".into(),
            y_label: "log10 cost (N² m² s)".into(),
            lines: vec![
                Line::solid(
                    "best so far (all runs)",
                    log10_points(&gens, |g| g.best_cost),
                    PALETTE[0],
                ),
                Line::dashed(spread_label, log10_points(&gens, spread), PALETTE[1]),
            ],
            limits: vec![],
            size: (600, 280),
        };
        s += &figure(
            &format!("convergence-{run}"),
            &line_plot(&plot)?,
            &format!(
                "optimizer run {}: best and {spread_label} cost per generation",
                run + 1
            ),
        );
    }
    s.push_str("</div>\n");
    Ok(s)
}

/// The weighted torque cost rate sum w_i tau_i^2 (N^2 m^2) of every pose of `table` whose
/// torques are known, by pose index.
pub fn weighted_torque(table: &TorqueTable, weights: &[(String, f64)]) -> Result<Vec<Option<f64>>> {
    let columns: Vec<(usize, f64)> = weights
        .iter()
        .map(|(name, w)| {
            table
                .torque_names
                .iter()
                .position(|n| n == name)
                .map(|c| (c, *w))
                .ok_or_else(|| {
                    Error::bad_file(
                        "torque-table.bin",
                        format!("no torque column {name:?} (the cost's joint)"),
                    )
                })
        })
        .collect::<Result<_>>()?;
    Ok(table
        .poses
        .iter()
        .map(|p| {
            (p.status == PoseStatus::Ok).then(|| {
                columns
                    .iter()
                    .map(|&(c, w)| w * p.torques_nm[c] * p.torques_nm[c])
                    .sum()
            })
        })
        .collect())
}

/// Heat maps of the weighted torque over (theta3, theta4) at the table's alpha nodes nearest
/// the optimized path's alpha at the start, a third, two thirds and the end of the stroke.
pub fn torque_map(input: &ReportInput) -> Result<String> {
    let table = input.table;
    let grid = &table.grid;
    let values = weighted_torque(table, &input.torque_weights)?;
    let logs: Vec<Option<f64>> = values
        .iter()
        .map(|v| v.filter(|x| *x > 0.0).map(f64::log10))
        .collect();
    let finite: Vec<f64> = logs.iter().flatten().copied().collect();
    let scale = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let traj = &input.gait.trajectory;
    let n = traj.times_s.len();
    let mut slices: Vec<usize> = [0, n / 3, 2 * n / 3, n - 1]
        .iter()
        .filter_map(|&i| {
            let a = traj.alpha_rad[i].clamp(grid.alpha.min, grid.alpha.max());
            grid.alpha.nearest_node(a, f64::INFINITY)
        })
        .collect();
    slices.dedup();
    let path: Vec<(f64, f64)> = traj
        .theta3_rad
        .iter()
        .zip(&traj.theta4_rad)
        .map(|(&a, &b)| (rad_to_deg(a), rad_to_deg(b)))
        .collect();
    let (h3, h4) = (
        rad_to_deg(grid.theta3.step) / 2.0,
        rad_to_deg(grid.theta4.step) / 2.0,
    );
    let mut s = format!(
        "<h3>Where the torque goes</h3>\n<p>The weighted torque cost rate sum w_i tau_i² over \
         (theta3, theta4) at four alpha values of the torque table (joints and weights: {}), \
         colour on a log scale from 10^{:.2} (dark) to 10^{:.2} N² m² (bright); grey: no \
         torques (the pose does not close, or no contact forces carry it). White line: the \
         optimized path over the whole stroke; white dot: where it is at that alpha.</p>\n<div class=\"row\">\n",
        super::escape(
            &input
                .torque_weights
                .iter()
                .map(|(n, w)| format!("{n} {w}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        scale.0,
        scale.1
    );
    for ia in slices {
        let alpha = grid.alpha.value(ia);
        let mut cells = Vec::new();
        for i3 in 0..grid.theta3.count {
            for i4 in 0..grid.theta4.count {
                let (x, y) = (
                    rad_to_deg(grid.theta3.value(i3)),
                    rad_to_deg(grid.theta4.value(i4)),
                );
                cells.push(Cell {
                    x: (x - h3, x + h3),
                    y: (y - h4, y + h4),
                    value: logs[grid.index(i3, i4, ia)],
                });
            }
        }
        let nearest = (0..n)
            .min_by(|&a, &b| {
                (traj.alpha_rad[a] - alpha)
                    .abs()
                    .total_cmp(&(traj.alpha_rad[b] - alpha).abs())
            })
            .unwrap_or(0);
        let map = HeatMap {
            title: format!("alpha = {:.1} deg", rad_to_deg(alpha)),
            x_label: "theta3 (deg)".into(),
            y_label: "theta4 (deg)".into(),
            cells,
            scale,
            paths: vec![Line::solid(
                "optimized path",
                path.clone(),
                plotters::style::WHITE,
            )],
            marks: vec![(
                format!("at t = {:.2} s", traj.times_s[nearest]),
                path[nearest],
            )],
            size: (440, 340),
        };
        s += &figure(
            &format!("torque-map-{ia}"),
            &heat_map(&map)?,
            &format!(
                "weighted torque over (theta3, theta4) at alpha = {:.1} deg",
                rad_to_deg(alpha)
            ),
        );
    }
    s.push_str("</div>\n");
    Ok(s)
}
