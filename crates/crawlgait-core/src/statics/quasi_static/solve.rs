//! The entry points: closed form first, then the working set of lifting and sliding contacts,
//! conic when neither certifies the optimum.

use nalgebra::Vector3;

use super::closed_form::{assemble, balance_residual, regularization_weight, solve_closed_form};
use super::conic::{ConicOutcome, solve_conic, tangent_basis};
use super::sliding::{WarmStart, solve_working_set};
use super::{
    ACTIVE_BOUND_RELATIVE, CONE_TOLERANCE_RELATIVE, CONIC_CONE_TOLERANCE_RELATIVE, Contact,
    EQUILIBRIUM_TOLERANCE, StaticsMethod, StaticsScratch, StaticsSettings, StaticsSolution,
    StaticsStatus,
};
use crate::kinematics::jacobian::BASE_DOF;
use crate::model::{RobotModel, Workspace};
use crate::{Error, Result};

/// Quasi-static joint torques and contact forces of `model` in the configuration held by
/// `workspace` (after [`crate::kinematics::forward::forward_kinematics`] and
/// [`crate::kinematics::center_of_mass::center_of_mass`]) resting on `contacts`. See the module
/// documentation for the model and method. Errors only for invalid input (settings, a contact
/// naming a body the model lacks, a non-finite point or normal); infeasibility is a status.
pub fn solve_quasi_static(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
    scratch: &mut StaticsScratch,
) -> Result<StaticsSolution> {
    let mut out = StaticsSolution::empty(model, contacts.len());
    solve_quasi_static_into(model, workspace, contacts, settings, scratch, &mut out)?;
    Ok(out)
}

/// As [`solve_quasi_static`], writing into `out` (whose vectors are resized if needed), so that a
/// loop over poses allocates nothing on the closed-form path.
pub fn solve_quasi_static_into(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
    scratch: &mut StaticsScratch,
    out: &mut StaticsSolution,
) -> Result<()> {
    solve_with(
        model, workspace, contacts, settings, None, scratch, out, None, None,
    )
}

/// As [`solve_quasi_static_into`], with the extra generalized force `load` (6 + nq entries, the
/// floating-base convention of [`crate::kinematics::jacobian`]) added to gravity's: the contact
/// forces and motor torques then balance `g(q) + load`, e.g. `load = M a + h` from
/// [`crate::kinematics::inverse_dynamics`] for a moving robot (`tau = g + load - J^T f`, the base's
/// six rows exact). With `warm`, the working-set method starts from it and leaves this pose's
/// working set there, as [`solve_quasi_static_warm`] does (e.g. the frames of a motion, one
/// after the other). Errors also for a `load` of another length or with a non-finite entry.
#[allow(clippy::too_many_arguments)]
pub fn solve_loaded_into(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
    load: &[f64],
    scratch: &mut StaticsScratch,
    out: &mut StaticsSolution,
    warm: Option<&mut WarmStart>,
) -> Result<()> {
    if load.len() != BASE_DOF + model.nq() {
        return Err(Error::Dimension {
            what: "generalized load of the statics (6 + nq)".into(),
            expected: BASE_DOF + model.nq(),
            actual: load.len(),
        });
    }
    for (k, value) in load.iter().enumerate() {
        crate::error::ensure_finite_with(|| format!("generalized load entry {k}"), *value)?;
    }
    solve_with(
        model,
        workspace,
        contacts,
        settings,
        Some(load),
        scratch,
        out,
        warm,
        None,
    )
}

/// As [`solve_quasi_static_into`], starting the working-set method from `warm` (the working set
/// of a neighbouring pose, see [`WarmStart`]) and leaving this pose's working set there (when
/// the pose needed Clarabel, the one read off its forces, or none if Clarabel failed too). The
/// answer is certified to the same tolerance
/// as without a start, but its last bits depend on the start: for reproducible results feed
/// the poses in a fixed order from a fixed start (e.g. [`WarmStart::clear`] at each grid row).
/// With a start, the closed form is skipped (it is computed only if the working set fails,
/// for the Clarabel fallback and its diagnosis), so a pose whose bounds are all inactive
/// reports `"active-set"` with `bounds_active` false instead of `"closed-form"`.
pub fn solve_quasi_static_warm(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
    scratch: &mut StaticsScratch,
    out: &mut StaticsSolution,
    warm: &mut WarmStart,
) -> Result<()> {
    solve_with(
        model,
        workspace,
        contacts,
        settings,
        None,
        scratch,
        out,
        Some(warm),
        None,
    )
}

/// As [`solve_quasi_static_warm`] (with `warm` optional), but minimising the weighted distance
/// `sum_m w_m (u_m - target_m)^2` of the motor torques `u` to `target` (`nq` motor torques, N m,
/// a follower's entry unused) instead of `sum_m w_m u_m^2`: the same problem with `c` shifted
/// by `sqrt(W) target`, so every path (closed form, working set, certificate, Clarabel) applies.
/// `out.objective` stays `sum w u^2` of the answer; the distance is the caller's to compute.
/// The working set's answer is accepted when its weighted torques are provably within
/// `certificate_tolerance` (N m, times `max(1, sqrt(objective))`) of the exact optimum's: near a
/// consistent claim the objective is near zero, and the default 5e-7 N m absolute is below what
/// the duality gap resolves there, which sends many poses to Clarabel.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_toward_target(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
    scratch: &mut StaticsScratch,
    out: &mut StaticsSolution,
    warm: Option<&mut WarmStart>,
    target: &[f64],
    certificate_tolerance: f64,
) -> Result<()> {
    if target.len() != model.nq() {
        return Err(Error::Dimension {
            what: format!("target motor torques of {}", model.name()),
            expected: model.nq(),
            actual: target.len(),
        });
    }
    scratch.fit(model, contacts.len());
    scratch.certificate_tolerance = certificate_tolerance;
    let outcome = solve_with(
        model,
        workspace,
        contacts,
        settings,
        None,
        scratch,
        out,
        warm,
        Some(target),
    );
    scratch.certificate_tolerance = super::sliding::CERTIFICATE_TOLERANCE_RELATIVE;
    outcome
}

#[allow(clippy::too_many_arguments)]
fn solve_with(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
    load: Option<&[f64]>,
    scratch: &mut StaticsScratch,
    out: &mut StaticsSolution,
    mut warm: Option<&mut WarmStart>,
    target: Option<&[f64]>,
) -> Result<()> {
    settings.validate(model)?;
    check_contacts(model, contacts)?;
    if workspace.body_placements.len() != model.bodies().len()
        || workspace.joint_axes.len() != model.nq()
    {
        return Err(Error::Dimension {
            what: format!("workspace of {}", model.name()),
            expected: model.nq(),
            actual: workspace.joint_axes.len(),
        });
    }
    scratch.fit(model, contacts.len());
    out.working_set_solves = 0;
    let nq = model.nq();
    out.joint_torques_nm.resize(nq, 0.0);
    out.joint_torques_unfolded_nm.resize(nq, 0.0);
    out.contact_forces_n
        .resize(contacts.len(), Vector3::zeros());

    assemble(
        model,
        workspace,
        contacts,
        &settings.gravity,
        &settings.joint_weights,
        load,
        scratch,
    );
    if let Some(target) = target {
        for (j, (c, t)) in scratch.weighted_gravity.iter_mut().zip(target).enumerate() {
            *c -= settings.joint_weights[j].sqrt() * t;
        }
    }
    let weight = workspace.subtree_masses[0] * settings.gravity.norm();
    let tolerance = CONE_TOLERANCE_RELATIVE * weight.max(f64::MIN_POSITIVE);
    let mu = settings.friction_coefficient;
    let automatic = settings.method == StaticsMethod::Automatic;

    // A neighbour's working set: the closed form is not needed if it certifies.
    let start = warm
        .as_deref()
        .is_some_and(|w| automatic && w.fits(contacts.len()));
    if start {
        scratch.regularization = regularization_weight(scratch, settings.force_regularization);
        if solve_working_set(
            contacts,
            mu,
            tolerance,
            scratch,
            true,
            warm.as_deref_mut(),
            &mut out.working_set_solves,
        )
        .is_some()
        {
            finish(model, settings, scratch, out);
            if out.equilibrium_residual < EQUILIBRIUM_TOLERANCE {
                out.status = StaticsStatus::Optimal;
                out.solver = "active-set";
                out.bounds_active =
                    min_cone_slack(contacts, mu, scratch) <= ACTIVE_BOUND_RELATIVE * weight;
                return Ok(());
            }
        }
    }

    let closed_form_ok = solve_closed_form(scratch, settings.force_regularization);
    if !closed_form_ok {
        scratch.forces.fill(0.0);
    }
    finish(model, settings, scratch, out);
    let within_bounds = closed_form_ok && max_bound_violation(contacts, mu, scratch) <= tolerance;
    let balanced = out.equilibrium_residual < EQUILIBRIUM_TOLERANCE;
    out.bounds_active = false;
    out.solver = "closed-form";
    if contacts.is_empty() {
        out.status = if balanced {
            StaticsStatus::Optimal
        } else {
            StaticsStatus::Infeasible
        };
        return Ok(());
    }
    if closed_form_ok && within_bounds && balanced && automatic {
        out.status = StaticsStatus::Optimal;
        if let Some(warm) = warm.as_deref_mut() {
            warm.set_all_free(contacts.len());
        }
        return Ok(());
    }

    // Contacts that lift off or slide: the exact working-set method (see `sliding`).
    if closed_form_ok
        && balanced
        && automatic
        && solve_working_set(
            contacts,
            mu,
            tolerance,
            scratch,
            false,
            warm.as_deref_mut(),
            &mut out.working_set_solves,
        )
        .is_some()
    {
        finish(model, settings, scratch, out);
        out.status = StaticsStatus::Optimal;
        out.solver = "active-set";
        out.bounds_active = min_cone_slack(contacts, mu, scratch) <= ACTIVE_BOUND_RELATIVE * weight;
        return Ok(());
    }

    // The closed-form forces stay in `out` for diagnosis unless the conic solve succeeds.
    out.solver = "clarabel";
    if let Some(warm) = warm.as_deref_mut() {
        warm.clear();
    }
    let outcome = solve_conic(
        contacts,
        mu,
        settings.force_regularization,
        ACTIVE_BOUND_RELATIVE * weight,
        scratch,
    )?;
    out.status = match outcome {
        ConicOutcome::Infeasible => StaticsStatus::Infeasible,
        ConicOutcome::NotConverged => StaticsStatus::NotConverged,
        ConicOutcome::Solved => {
            let residual = balance_residual(scratch, scratch.forces.as_slice()).norm();
            // The interior-point solution is accurate to about 1e-10 relative: accept it only if
            // it is balanced and within the cones to the stated tolerances.
            let conic_tolerance = CONIC_CONE_TOLERANCE_RELATIVE * weight.max(f64::MIN_POSITIVE);
            if residual < EQUILIBRIUM_TOLERANCE
                && max_bound_violation(contacts, mu, scratch) <= conic_tolerance
            {
                finish(model, settings, scratch, out);
                out.bounds_active =
                    min_cone_slack(contacts, mu, scratch) <= ACTIVE_BOUND_RELATIVE * weight;
                // The next pose starts from this answer's working set, read off its forces.
                if let Some(warm) = warm {
                    warm.seed_from_forces(
                        contacts,
                        scratch.forces.as_slice(),
                        mu,
                        ACTIVE_BOUND_RELATIVE * weight,
                    );
                }
                StaticsStatus::Optimal
            } else {
                StaticsStatus::NotConverged
            }
        }
    };
    Ok(())
}

/// Smallest `mu f_n - ||f_t||` over the contacts (N): zero when some bound is active.
fn min_cone_slack(contacts: &[Contact], mu: f64, scratch: &StaticsScratch) -> f64 {
    -max_bound_violation(contacts, mu, scratch)
}

fn check_contacts(model: &RobotModel, contacts: &[Contact]) -> Result<()> {
    for contact in contacts {
        if contact.body >= model.bodies().len() {
            return Err(Error::OutOfRange {
                field: format!("body of contact {}", contact.name),
                value: contact.body as f64,
                min: 0.0,
                max: (model.bodies().len() - 1) as f64,
                unit: "",
            });
        }
        for (axis, v) in ["x", "y", "z"].iter().zip(contact.point.iter()) {
            crate::error::ensure_finite_with(
                || format!("contact {} point {axis}", contact.name),
                *v,
            )?;
        }
        for (axis, v) in ["x", "y", "z"].iter().zip(contact.normal.iter()) {
            crate::error::ensure_finite_with(
                || format!("contact {} normal {axis}", contact.name),
                *v,
            )?;
        }
    }
    Ok(())
}

/// Largest violation (N) of `f_n >= 0` or `||f_t|| <= mu f_n` over the contacts (negative when
/// every contact is strictly inside its cone).
fn max_bound_violation(contacts: &[Contact], mu: f64, scratch: &StaticsScratch) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for (c, contact) in contacts.iter().enumerate() {
        let f = scratch.forces.fixed_rows::<3>(3 * c).into_owned();
        let normal = f.dot(&contact.normal);
        let (t1, t2) = tangent_basis(&contact.normal);
        let tangential = f.dot(&t1).hypot(f.dot(&t2));
        worst = worst.max(-normal).max(tangential - mu * normal);
    }
    worst
}

/// Torques, residual, objective and forces of `scratch.forces` into `out`.
fn finish(
    model: &RobotModel,
    settings: &StaticsSettings,
    scratch: &mut StaticsScratch,
    out: &mut StaticsSolution,
) {
    let nq = model.nq();
    // tau = g_q - J_q^T f.
    scratch
        .torques
        .copy_from(&scratch.gravity.rows(BASE_DOF, nq));
    scratch
        .torques
        .gemv(-1.0, &scratch.joint_map, &scratch.forces, 1.0);
    out.joint_torques_unfolded_nm
        .copy_from_slice(scratch.torques.as_slice());
    out.joint_torques_nm
        .copy_from_slice(scratch.torques.as_slice());
    model.fold_mimic_torques(&mut out.joint_torques_nm);
    out.objective = out
        .joint_torques_nm
        .iter()
        .zip(&settings.joint_weights)
        .map(|(t, w)| w * t * t)
        .sum();
    out.equilibrium_residual = balance_residual(scratch, scratch.forces.as_slice()).norm();
    for (c, force) in out.contact_forces_n.iter_mut().enumerate() {
        *force = scratch.forces.fixed_rows::<3>(3 * c).into_owned();
    }
}
