//! The quasi-static solver carrying an extra generalized force (`solve_loaded_into`, used for
//! the inertia of a moving robot): it enters exactly like gravity.

mod common;
mod statics_support;

use approx::assert_relative_eq;
use crawlgait_core::Error;
use crawlgait_core::kinematics::jacobian::BASE_DOF;
use crawlgait_core::model::nao;
use crawlgait_core::statics::gravity::{default_gravity, generalized_gravity_floating};
use crawlgait_core::statics::quasi_static::{
    StaticsScratch, StaticsSettings, StaticsSolution, StaticsStatus, solve_loaded_into,
};

use statics_support::*;

#[test]
fn a_load_of_half_the_gravity_is_one_and_a_half_gravity() {
    let model = nao();
    let settings = StaticsSettings::new(&model);
    let mut heavier = settings.clone();
    heavier.gravity = 1.5 * default_gravity();
    for (a, b, c) in [(0.0, -1.0, 1.4), (0.3, -0.8, 1.2)] {
        let (base, q) = nao_prone(a, b, c);
        let ws = placements(&model, &base, &q);
        let contacts = prone_contacts(&model, &ws);
        let load = generalized_gravity_floating(&model, &ws, &(0.5 * default_gravity()));
        let mut scratch = StaticsScratch::new(&model, contacts.len());
        let mut loaded = StaticsSolution::empty(&model, contacts.len());
        solve_loaded_into(
            &model,
            &ws,
            &contacts,
            &settings,
            load.as_slice(),
            &mut scratch,
            &mut loaded,
            None,
        )
        .unwrap();
        let reference = solve(&model, &ws, &contacts, &heavier);
        assert_eq!(loaded.status, StaticsStatus::Optimal);
        assert_eq!(reference.status, StaticsStatus::Optimal);
        assert!(loaded.equilibrium_residual < 1e-9);
        for (x, y) in loaded
            .joint_torques_nm
            .iter()
            .zip(&reference.joint_torques_nm)
        {
            assert_relative_eq!(*x, *y, epsilon = 1e-9);
        }
        // The forces are less determined than the torques (two points on one forearm squeeze
        // each other at almost no torque cost), and the heavier robot's tolerances scale with
        // its weight: 1e-4 N (measured 5e-6 N).
        for (x, y) in loaded
            .contact_forces_n
            .iter()
            .zip(&reference.contact_forces_n)
        {
            assert_relative_eq!(*x, *y, epsilon = 1e-4);
        }
    }
}

#[test]
fn a_load_on_a_joint_no_contact_reaches_lands_on_its_motor() {
    // The head is in no contact's chain: a torque load on HeadPitch is carried by its motor
    // alone, and nothing else changes.
    let model = nao();
    let settings = StaticsSettings::new(&model);
    let (base, q) = nao_prone(0.0, -1.0, 1.4);
    let ws = placements(&model, &base, &q);
    let contacts = prone_contacts(&model, &ws);
    let head = model.joint_id("HeadPitch").unwrap();
    let mut load = vec![0.0; BASE_DOF + model.nq()];
    load[BASE_DOF + head] = 0.125;
    let mut scratch = StaticsScratch::new(&model, contacts.len());
    let mut loaded = StaticsSolution::empty(&model, contacts.len());
    solve_loaded_into(
        &model,
        &ws,
        &contacts,
        &settings,
        &load,
        &mut scratch,
        &mut loaded,
        None,
    )
    .unwrap();
    let rest = solve(&model, &ws, &contacts, &settings);
    for j in 0..model.nq() {
        let expected = rest.joint_torques_nm[j] + if j == head { 0.125 } else { 0.0 };
        assert_relative_eq!(loaded.joint_torques_nm[j], expected, epsilon = 1e-9);
    }
}

#[test]
fn a_load_of_the_wrong_length_or_not_finite_is_an_error() {
    let model = nao();
    let settings = StaticsSettings::new(&model);
    let (base, q) = nao_prone(0.0, -1.0, 1.4);
    let ws = placements(&model, &base, &q);
    let contacts = prone_contacts(&model, &ws);
    let mut scratch = StaticsScratch::new(&model, contacts.len());
    let mut out = StaticsSolution::empty(&model, contacts.len());
    let short = vec![0.0; model.nq()];
    let e = solve_loaded_into(
        &model,
        &ws,
        &contacts,
        &settings,
        &short,
        &mut scratch,
        &mut out,
        None,
    );
    assert!(matches!(e, Err(Error::Dimension { .. })), "{e:?}");
    let mut nan = vec![0.0; BASE_DOF + model.nq()];
    nan[3] = f64::NAN;
    let e = solve_loaded_into(
        &model,
        &ws,
        &contacts,
        &settings,
        &nan,
        &mut scratch,
        &mut out,
        None,
    );
    assert!(e.is_err());
}
