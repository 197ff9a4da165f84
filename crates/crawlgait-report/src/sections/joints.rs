//! Every joint over the whole cycle: its position against its position limits, its speed
//! against its velocity limit, its motor torque against its effort limit (quasi-static, and
//! simulated when `sim.json` has it).

use crawlgait_core::units::rad_to_deg;

use super::figure;
use crate::Result;
use crate::input::ReportInput;
use crate::plots::{LIMIT_COLOR, Line, LinePlot, PALETTE, line_plot};
use crate::series::FrameSeries;

const SIZE: (u32, u32) = (330, 210);

/// The joints section.
pub fn joints(input: &ReportInput, series: &FrameSeries) -> Result<String> {
    let robot = &input.model.robot;
    let t = &series.times_s;
    // The first simulated run's torques (the others differ in friction only).
    let sim_run = input.sim.as_ref().and_then(|s| s.runs.first());
    let sim = sim_run.and_then(|r| r.joint_torques.as_ref());
    let mut s = format!(
        "<section id=\"joints\"><h2>Every joint over the cycle</h2>\n<p>One cycle of {:.2} s, \
         {} frames. Left: position against its URDF limits; middle: speed (finite differences) \
         against its velocity limit; right: motor torque against its effort limit, quasi-static \
         on the frame's contacts ({}). Dashed red: the limits.</p>\n",
        input.cycle.duration_s,
        t.len(),
        if sim.is_some() {
            "and simulated over the last simulated cycle, from sim.json"
        } else {
            "not simulated"
        }
    );
    for (j, joint) in robot.joints().iter().enumerate() {
        let l = joint.limits;
        let name = &joint.name;
        s += &format!(
            "<div class=\"row joint\" id=\"joint-{}\">\n",
            super::escape(name)
        );
        let position = LinePlot {
            title: format!("{name} position"),
            x_label: "t (s)".into(),
            y_label: "angle (deg)".into(),
            lines: vec![Line::solid(
                "",
                t.iter()
                    .zip(&series.positions_rad)
                    .map(|(&t, q)| (t, rad_to_deg(q[j])))
                    .collect(),
                PALETTE[0],
            )],
            limits: vec![rad_to_deg(l.lower), rad_to_deg(l.upper)],
            size: SIZE,
        };
        s += &figure(
            &format!("position-{j}"),
            &line_plot(&position)?,
            &format!("{name}: position and limits"),
        );
        let speed = LinePlot {
            title: format!("{name} speed"),
            x_label: "t (s)".into(),
            y_label: "speed (deg/s)".into(),
            lines: vec![Line::solid(
                "",
                t.iter()
                    .zip(&series.velocities_rad_s)
                    .map(|(&t, v)| (t, rad_to_deg(v[j])))
                    .collect(),
                PALETTE[2],
            )],
            limits: vec![-rad_to_deg(l.velocity), rad_to_deg(l.velocity)],
            size: SIZE,
        };
        s += &figure(
            &format!("speed-{j}"),
            &line_plot(&speed)?,
            &format!("{name}: speed and velocity limit"),
        );
        if joint.mimic.is_some() {
            s += "<p class=\"note\">A mimic joint: its torque is carried by its leader's motor.</p>\n";
        } else {
            let mut lines = vec![Line::solid(
                "quasi-static",
                t.iter()
                    .zip(&series.torques_nm)
                    .map(|(&t, tau)| (t, tau.as_ref().map_or(f64::NAN, |tau| tau[j])))
                    .collect(),
                PALETTE[3],
            )];
            if let Some(sim) = sim {
                if let Some(c) = sim.names.iter().position(|n| n == name) {
                    lines.push(Line::solid(
                        format!("simulated, {}", sim_run.map_or("", |r| r.label.as_str())),
                        sim.times_s
                            .iter()
                            .zip(&sim.torques_nm)
                            .filter(|(t, _)| **t <= input.cycle.duration_s)
                            .map(|(&t, row)| (t, row[c]))
                            .collect(),
                        LIMIT_COLOR,
                    ));
                }
            }
            let torque = LinePlot {
                title: format!("{name} torque"),
                x_label: "t (s)".into(),
                y_label: "torque (N m)".into(),
                lines,
                limits: vec![-l.effort, l.effort],
                size: SIZE,
            };
            s += &figure(
                &format!("torque-{j}"),
                &line_plot(&torque)?,
                &format!("{name}: torque and effort limit"),
            );
        }
        s.push_str("</div>\n");
    }
    s.push_str("</section>\n");
    Ok(s)
}
