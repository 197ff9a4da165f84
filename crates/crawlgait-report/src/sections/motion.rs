//! The body's motion: the static stability margin over the cycle, and the torso's path over the
//! cycles shown (x, y, heading), predicted and, when `sim.json` has it, simulated.

use crawlgait_core::gait::cycle::Cycle;
use crawlgait_core::units::rad_to_deg;

use super::figure;
use crate::Result;
use crate::input::{ReportInput, TorsoPath};
use crate::plots::{LIMIT_COLOR, Line, LinePlot, PALETTE, line_plot};
use crate::series::{FrameSeries, heading_rad};

/// The static stability margin over one cycle.
pub fn stability(series: &FrameSeries) -> Result<String> {
    let plot = LinePlot {
        title: "static stability margin".into(),
        x_label: "t (s)".into(),
        y_label: "margin (mm)".into(),
        lines: vec![Line::solid(
            "",
            series
                .times_s
                .iter()
                .zip(&series.stability_margin_m)
                .map(|(&t, m)| (t, m.map_or(f64::NAN, |m| m * 1e3)))
                .collect(),
            PALETTE[0],
        )],
        limits: vec![0.0],
        size: (920, 280),
    };
    Ok(format!(
        "<section id=\"stability\"><h2>Static stability</h2>\n<p>The signed distance of the \
         centre of mass, projected on the floor, to the edge of the support polygon (the convex \
         hull of the contact points): positive inside. Below the dashed red zero the robot \
         tips.</p>\n{}</section>\n",
        figure(
            "stability",
            &line_plot(&plot)?,
            "static stability margin over one cycle"
        )
    ))
}

/// The predicted torso path of `cycles` cycles: the root body's x, y and heading per frame.
pub fn predicted_path(cycle: &Cycle, cycles: usize) -> crate::Result<TorsoPath> {
    let repeated = cycle.repeat(cycles)?;
    let mut p = TorsoPath::default();
    for f in &repeated.frames {
        let t = f.base.translation.vector;
        p.times_s.push(f.time_s);
        p.x_m.push(t.x);
        p.y_m.push(t.y);
        p.heading_rad.push(heading_rad(&f.base));
    }
    Ok(p)
}

/// The torso's path, predicted against simulated.
pub fn torso_path(input: &ReportInput) -> Result<String> {
    let predicted = predicted_path(input.cycle, input.cycles_shown)?;
    let simulated: Vec<(&str, &TorsoPath)> = input
        .sim
        .iter()
        .flat_map(|s| &s.runs)
        .filter_map(|r| Some((r.label.as_str(), r.torso.as_ref()?)))
        .collect();
    let mut s = format!(
        "<section id=\"torso\"><h2>The torso's path</h2>\n<p>{} cycles one after another. \
         Predicted: the root body's placement of the cycle's frames; heading: the direction of its \
         z axis on the floor (the simulator's definition); each path from its first sample. {}</p>\n<div class=\"row\">\n",
        input.cycles_shown,
        if !simulated.is_empty() {
            "Simulated: the root's measured path, from sim.json."
        } else {
            "<strong>Not simulated</strong>: this run has no sim.json."
        }
    );
    type Pick = fn(&TorsoPath, usize) -> f64;
    // From each path's first sample, so that paths in frames of different origin compare.
    let parts: [(&str, &str, Pick); 3] = [
        ("forward x", "x from the start (mm)", |p, i| {
            (p.x_m[i] - p.x_m[0]) * 1e3
        }),
        ("sideways y", "y from the start (mm)", |p, i| {
            (p.y_m[i] - p.y_m[0]) * 1e3
        }),
        ("heading", "heading change (deg)", |p, i| {
            let d = p.heading_rad[i] - p.heading_rad[0];
            rad_to_deg(d.sin().atan2(d.cos()))
        }),
    ];
    for (k, (name, unit, pick)) in parts.into_iter().enumerate() {
        let points = |p: &TorsoPath| {
            (0..p.times_s.len())
                .map(|i| (p.times_s[i], pick(p, i)))
                .collect()
        };
        let mut lines = vec![Line::solid("predicted", points(&predicted), PALETTE[0])];
        for (k, (label, sim)) in simulated.iter().enumerate() {
            let color = if k == 0 {
                LIMIT_COLOR
            } else {
                PALETTE[(k + 1) % PALETTE.len()]
            };
            lines.push(Line::solid(
                format!("simulated, {label}"),
                points(sim),
                color,
            ));
        }
        let plot = LinePlot {
            title: format!("torso {name}"),
            x_label: "t (s)".into(),
            y_label: unit.into(),
            lines,
            limits: vec![],
            size: (400, 260),
        };
        s += &figure(
            &format!("torso-{k}"),
            &line_plot(&plot)?,
            &format!("torso {name} over the cycles"),
        );
    }
    s.push_str("</div>\n</section>\n");
    Ok(s)
}
