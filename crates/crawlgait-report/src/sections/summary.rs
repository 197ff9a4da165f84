//! The summary: robot, settings, predicted and simulated speed, profile height, torque cost
//! nominal vs optimized with the violations apart, and every failed check by segment with
//! links to its frames in the animation.

use std::fmt::Write;

use super::{escape, time_link};
use crate::input::{CostEntry, FailedCheck, ReportInput};

fn violations_text(cost: &CostEntry) -> String {
    let on: Vec<String> = cost
        .violations
        .iter()
        .filter(|(name, s)| name.as_str() != "total_s" && **s > 0.0)
        .map(|(name, s)| format!("{} {s:.3} s", name.trim_end_matches("_s")))
        .collect();
    if on.is_empty() {
        "none".into()
    } else {
        on.join(", ")
    }
}

fn cost_row(name: &str, cost: &CostEntry) -> String {
    format!(
        "<tr><td>{}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.3}</td><td>{}</td><td>{}</td></tr>\n",
        escape(name),
        cost.torque_cost_n2m2s,
        cost.violations.get("total_s").copied().unwrap_or(f64::NAN),
        escape(&violations_text(cost)),
        if cost.feasible {
            "feasible"
        } else {
            "INFEASIBLE"
        }
    )
}

/// The failed checks grouped by segment and kind, in the order they first occur.
pub fn group_failures(failures: &[FailedCheck]) -> Vec<(String, String, Vec<&FailedCheck>)> {
    let mut groups: Vec<(String, String, Vec<&FailedCheck>)> = Vec::new();
    for f in failures {
        match groups
            .iter_mut()
            .find(|g| g.0 == f.segment && g.1 == f.kind)
        {
            Some(g) => g.2.push(f),
            None => groups.push((f.segment.clone(), f.kind.clone(), vec![f])),
        }
    }
    groups
}

fn failures_html(input: &ReportInput) -> String {
    let failures = &input.checks.violations;
    if failures.is_empty() {
        return format!(
            "<p class=\"ok\">All {} checked frames pass every check.</p>\n",
            input.checks.frames_checked
        );
    }
    let mut s = format!(
        "<p class=\"bad\">{} failed checks in {} frames (<code>checks.json</code>). Each time \
         below shows its frame in the animation.</p>\n<table class=\"failures\"><tr><th>segment</th>\
         <th>check</th><th>failures</th><th>joint or point</th><th>worst value (limit)</th><th>frames</th></tr>\n",
        failures.len(),
        input.checks.frames_checked
    );
    for (segment, kind, list) in group_failures(failures) {
        let mut names: Vec<&str> = Vec::new();
        for f in &list {
            if !names.contains(&f.joint_or_point.as_str()) {
                names.push(&f.joint_or_point);
            }
        }
        let worst = list
            .iter()
            .filter_map(|f| Some((f.value?, f.limit?)))
            .max_by(|a, b| (a.0 - a.1).abs().total_cmp(&(b.0 - b.1).abs()));
        let worst = worst.map_or("-".to_string(), |(v, l)| format!("{v:.4} ({l:.4})"));
        let mut frames: Vec<(usize, f64)> =
            list.iter().map(|f| (f.frame_index, f.time_s)).collect();
        frames.dedup_by_key(|f| f.0);
        let links: Vec<String> = frames
            .iter()
            .map(|(i, t)| time_link(*t, &format!("{t:.2} s (frame {i})")))
            .collect();
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td>{}</td><td class=\"frames\">{}</td></tr>",
            escape(&segment),
            escape(&kind),
            list.len(),
            escape(&names.join(", ")),
            escape(&worst),
            links.join(" ")
        );
    }
    s.push_str("</table>\n");
    s
}

/// The summary section.
pub fn summary(input: &ReportInput) -> String {
    let cycle = input.cycle;
    let g = &input.gait;
    let simulated: Vec<String> = input
        .sim
        .iter()
        .flat_map(|s| &s.runs)
        .filter_map(|r| {
            let v = r.speed_m_s?;
            let verdict = match (r.passed, r.fell) {
                (_, Some(true)) => ", fell",
                (Some(true), _) => ", every condition holds",
                (Some(false), _) => ", a condition fails",
                _ => "",
            };
            Some(escape(&format!(
                "{:.1} mm/s ({}{verdict})",
                v * 1e3,
                r.label
            )))
        })
        .collect();
    let simulated = if simulated.is_empty() {
        "not simulated".to_string()
    } else {
        format!("{} (sim.json)", simulated.join("; "))
    };
    let margin = input
        .checks
        .min_stability_margin_m
        .map_or("-".into(), |m| format!("{:.1} mm", m * 1e3));
    let nominal_name = format!(
        "best nominal (theta3 {:.1}, theta4 {:.1} deg)",
        g.nominal.theta3_deg.unwrap_or(f64::NAN),
        g.nominal.theta4_deg.unwrap_or(f64::NAN)
    );
    let ratio = if g.optimized.torque_cost_n2m2s > 0.0 {
        format!(
            "{:.2}",
            g.nominal.torque_cost_n2m2s / g.optimized.torque_cost_n2m2s
        )
    } else {
        "-".into()
    };
    let mut s = String::from("<section id=\"summary\"><h2>Summary</h2>\n<table class=\"facts\">\n");
    let mut fact = |name: &str, value: String| {
        let _ = writeln!(s, "<tr><th>{}</th><td>{value}</td></tr>", escape(name));
    };
    fact("robot", escape(input.model.robot.name()));
    fact(
        "settings",
        format!(
            "<a href=\"{}\">settings.toml</a> (repeat the run with <code>crawlgait run --config settings.toml</code>)",
            escape(&input.settings_href)
        ),
    );
    fact(
        "predicted speed",
        format!(
            "{:.1} mm/s: {:.1} mm forward per cycle of {:.2} s",
            cycle.speed_m_s * 1e3,
            cycle.forward_distance_m * 1e3,
            cycle.duration_s
        ),
    );
    fact("simulated speed", simulated);
    fact(
        "profile height",
        format!(
            "{:.3} m (highest body point over the cycle); lowest body point {:.4} m",
            input.checks.max_profile_height_m, input.checks.lowest_point_m
        ),
    );
    fact("smallest static stability margin", margin);
    fact("torques from", escape(&g.torque_model));
    fact(
        "optimizer",
        escape(&format!(
            "{}, seed {}, {} generations, {} evaluations, stopped by {}",
            g.optimizer.name,
            g.optimizer.seed,
            g.optimizer.generations,
            g.optimizer.evaluations,
            g.optimizer.termination
        )),
    );
    s.push_str("</table>\n<h3>Torque cost of the closed-chain phase</h3>\n");
    s.push_str(
        "<table class=\"costs\"><tr><th>gait</th><th>torque cost (N² m² s)</th>\
         <th>violations (s)</th><th>indicators on</th><th></th></tr>\n",
    );
    s += &cost_row(&nominal_name, &g.nominal);
    s += &cost_row(&format!("optimized ({})", g.optimizer.name), &g.optimized);
    let _ = writeln!(
        s,
        "</table>\n<p>Torque-only ratio, best nominal over optimized: {ratio}. The violations \
         are reported apart from the torque cost, never added to it.</p>"
    );
    s.push_str("<h3>Failed checks</h3>\n");
    s += &failures_html(input);
    let _ = write!(
        s,
        "<details><summary>settings.toml</summary><pre>{}</pre></details>\n</section>\n",
        escape(&input.settings_toml)
    );
    s
}
