//! `crawlgait statics`: our minimum-effort statics of one pose and, for claimed torques, their
//! distance to the nearest statically consistent torque vector with the forces that give it.

use std::fmt::Write;

use anyhow::{Context, Result, bail};
use crawlgait_core::kinematics::crawl_pose::closed_chain_pose;
use crawlgait_core::model::RobotModel;
use crawlgait_core::statics::consistency::pose::floor_contacts;
use crawlgait_core::statics::consistency::{TorqueClaim, TorqueConsistency, torque_consistency};
use crawlgait_core::statics::quasi_static::settings::DEFAULT_FRICTION_COEFFICIENT;
use crawlgait_core::statics::quasi_static::{
    Contact, StaticsScratch, StaticsSettings, StaticsSolution, solve_quasi_static,
};
use nalgebra::Vector3;
use serde_json::{Value, json};

use crate::args::StaticsArgs;

/// Runs the command.
pub fn run(args: &StaticsArgs) -> Result<()> {
    let parameters = super::pose_parameters(&args.angles())?;
    let loaded = super::load_crawl_model(&args.model)?;
    let model = &loaded.model;
    let robot = &model.robot;
    let claims = match &args.torques {
        Some(spec) => parse_claims(robot, spec)?,
        None => Vec::new(),
    };
    let mut settings = StaticsSettings::new(robot);
    settings.friction_coefficient = args.friction.unwrap_or(DEFAULT_FRICTION_COEFFICIENT);
    settings.validate(robot).context("--friction")?;
    let mut workspace = model.workspace();
    let pose = closed_chain_pose(model, &mut workspace, parameters, 0.0).with_context(|| {
        let hint = super::unreachable_hint(model, parameters);
        format!(
            "posing theta3 = {} deg, theta4 = {} deg, alpha = {} deg{}",
            args.theta3_deg,
            args.theta4_deg,
            args.alpha_deg,
            if hint.is_empty() {
                String::new()
            } else {
                format!(" ({hint})")
            }
        )
    })?;
    let mut contacts = Vec::new();
    floor_contacts(&pose.contacts, &mut contacts);
    let mut scratch = StaticsScratch::new(robot, contacts.len());
    let ours = solve_quasi_static(robot, &workspace, &contacts, &settings, &mut scratch)?;
    let consistency = if claims.is_empty() {
        None
    } else {
        Some(torque_consistency(
            robot, &workspace, &contacts, &claims, &settings,
        )?)
    };
    let text = if args.output.json {
        let value = report_json(robot, &contacts, &claims, &ours, consistency.as_ref());
        serde_json::to_string_pretty(&value)? + "\n"
    } else {
        report_text(robot, &contacts, &claims, &ours, consistency.as_ref())
    };
    super::emit(&text, args.output.out.as_deref())
}

/// Parses `JOINT=NM,...` into claims of weight 1 (names checked against the robot).
fn parse_claims(robot: &RobotModel, spec: &str) -> Result<Vec<TorqueClaim>> {
    let mut claims = Vec::new();
    for item in spec.split(',').filter(|s| !s.trim().is_empty()) {
        let Some((name, value)) = item.split_once('=') else {
            bail!("--torques {item:?}: expected JOINT=NM");
        };
        let joint = robot
            .joint_id(name.trim())
            .with_context(|| format!("--torques {item:?}"))?;
        let torque: f64 = value
            .trim()
            .parse()
            .with_context(|| format!("--torques {item:?}: {value:?} is not a number of N m"))?;
        claims.push(TorqueClaim::new(joint, torque));
    }
    if claims.is_empty() {
        bail!("--torques {spec:?}: no JOINT=NM given");
    }
    crawlgait_core::statics::consistency::validate_claims(robot, &claims)
        .with_context(|| format!("--torques {spec:?}"))?;
    Ok(claims)
}

fn report_text(
    robot: &RobotModel,
    contacts: &[Contact],
    claims: &[TorqueClaim],
    ours: &StaticsSolution,
    consistency: Option<&TorqueConsistency>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "our minimum-effort statics: {:?} ({}), sum w tau^2 = {:.6} N^2 m^2",
        ours.status, ours.solver, ours.objective
    );
    let Some(c) = consistency else {
        let _ = writeln!(s, "{:<16} {:>12}", "joint", "ours_nm");
        for (j, joint) in robot.joints().iter().enumerate() {
            if joint.mimic.is_none() {
                let _ = writeln!(s, "{:<16} {:>12.6}", joint.name, ours.joint_torques_nm[j]);
            }
        }
        return s;
    };
    let _ = writeln!(
        s,
        "claimed torques: {:?}; distance to the nearest statically consistent torque vector \
         {:.6} N m ({})",
        c.status, c.distance_nm, c.solver
    );
    let _ = writeln!(
        s,
        "{:<16} {:>12} {:>12} {:>12} {:>12}",
        "joint", "claimed_nm", "nearest_nm", "residual_nm", "ours_nm"
    );
    for (claim, r) in claims.iter().zip(&c.residuals_nm) {
        let _ = writeln!(
            s,
            "{:<16} {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
            robot.joints()[claim.joint].name,
            claim.torque_nm,
            c.nearest_torques_nm[claim.joint],
            r,
            ours.joint_torques_nm[claim.joint]
        );
    }
    let _ = writeln!(
        s,
        "contact forces (N, world) of the nearest consistent torques, and ours:"
    );
    for ((contact, f), g) in contacts
        .iter()
        .zip(&c.contact_forces_n)
        .zip(&ours.contact_forces_n)
    {
        let _ = writeln!(
            s,
            "  {:<18} nearest ({:>8.4}, {:>8.4}, {:>8.4})  ours ({:>8.4}, {:>8.4}, {:>8.4})",
            contact.name, f.x, f.y, f.z, g.x, g.y, g.z
        );
    }
    s
}

fn report_json(
    robot: &RobotModel,
    contacts: &[Contact],
    claims: &[TorqueClaim],
    ours: &StaticsSolution,
    consistency: Option<&TorqueConsistency>,
) -> Value {
    let forces = |forces: &[Vector3<f64>]| -> Value {
        contacts
            .iter()
            .zip(forces)
            .map(|(c, f)| json!({"contact": c.name, "force_n": [f.x, f.y, f.z]}))
            .collect()
    };
    let motors: serde_json::Map<String, Value> = robot
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.mimic.is_none())
        .map(|(i, j)| (j.name.clone(), json!(ours.joint_torques_nm[i])))
        .collect();
    let mut value = json!({
        "min_effort": {
            "status": format!("{:?}", ours.status),
            "solver": ours.solver,
            "objective_n2m2": ours.objective,
            "torques_nm": motors,
            "contact_forces": forces(&ours.contact_forces_n),
        },
    });
    if let Some(c) = consistency {
        value["consistency"] = json!({
            "status": c.status,
            "solver": c.solver,
            "distance_nm": c.distance_nm,
            "claims": claims.iter().zip(&c.residuals_nm).map(|(claim, r)| json!({
                "joint": robot.joints()[claim.joint].name,
                "claimed_nm": claim.torque_nm,
                "nearest_nm": c.nearest_torques_nm[claim.joint],
                "residual_nm": r,
            })).collect::<Vec<_>>(),
            "contact_forces": forces(&c.contact_forces_n),
        });
    }
    value
}
