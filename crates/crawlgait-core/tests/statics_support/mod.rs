//! Helpers shared by the quasi-static integration tests (`statics*.rs`): placements, the prone
//! and standing Nao with their contacts, the definition check and the cone check.
#![allow(dead_code, unused_imports)] // each test file uses a different subset

use approx::assert_relative_eq;
use crawlgait_core::Error;
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::kinematics::jacobian::point_jacobian;
use crawlgait_core::model::urdf::from_urdf_str;
use crawlgait_core::model::{RobotModel, Workspace, nao};
use crawlgait_core::statics::gravity::{
    STANDARD_GRAVITY, default_gravity, generalized_gravity_floating, potential_energy,
};
use crawlgait_core::statics::quasi_static::{
    Contact, StaticsMethod, StaticsScratch, StaticsSettings, StaticsSolution, StaticsStatus,
    default_joint_weights, solve_quasi_static,
};
use nalgebra::{
    DMatrix, DVector, IsometryMatrix3, Point3, Rotation3, SymmetricEigen, Translation3, Unit,
    Vector3,
};
use std::f64::consts::FRAC_PI_2;

pub fn placements(model: &RobotModel, base: &IsometryMatrix3<f64>, q: &[f64]) -> Workspace {
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, base, q);
    center_of_mass(model, &mut ws);
    ws
}

pub fn up() -> Unit<Vector3<f64>> {
    Vector3::z_axis()
}

pub fn set(model: &RobotModel, q: &mut [f64], name: &str, value: f64) {
    q[model.joint_id(name).unwrap()] = value;
}

pub fn solve(
    model: &RobotModel,
    ws: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
) -> StaticsSolution {
    let mut scratch = StaticsScratch::new(model, contacts.len());
    solve_quasi_static(model, ws, contacts, settings, &mut scratch).unwrap()
}

/// The Nao lying face down (torso pitched +90 deg about y, head towards +x), upper arms down,
/// forearms forward on the floor, knees bent, toes on the floor behind: 4 toe corners and
/// 4 forearm points (on the forearm axis minus the 0.025 m radius). Laterally symmetric.
pub fn nao_prone(
    shoulder_pitch: f64,
    hip_pitch: f64,
    knee_pitch: f64,
) -> (IsometryMatrix3<f64>, Vec<f64>) {
    let model = nao();
    let mut q = model.neutral_configuration();
    for (side, mirror) in [("L", 1.0), ("R", -1.0)] {
        set(
            &model,
            &mut q,
            &format!("{side}ShoulderPitch"),
            shoulder_pitch,
        );
        set(
            &model,
            &mut q,
            &format!("{side}ElbowYaw"),
            -mirror * FRAC_PI_2,
        );
        set(&model, &mut q, &format!("{side}ElbowRoll"), -mirror * 1.5);
        set(&model, &mut q, &format!("{side}HipPitch"), hip_pitch);
        set(&model, &mut q, &format!("{side}KneePitch"), knee_pitch);
    }
    let base = IsometryMatrix3::from_parts(
        Translation3::new(0.0, 0.0, 0.13),
        Rotation3::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
    );
    (base, q)
}

pub const PRONE_CONTACTS: [(&str, f64); 8] = [
    ("l_toe_left", 0.0),
    ("l_toe_right", 0.0),
    ("r_toe_left", 0.0),
    ("r_toe_right", 0.0),
    ("l_elbow_contact", 0.025),
    ("l_wrist_contact", 0.025),
    ("r_elbow_contact", 0.025),
    ("r_wrist_contact", 0.025),
];

pub const FSR_CONTACTS: [&str; 8] = [
    "LFsrFL_frame",
    "LFsrFR_frame",
    "LFsrRL_frame",
    "LFsrRR_frame",
    "RFsrFL_frame",
    "RFsrFR_frame",
    "RFsrRL_frame",
    "RFsrRR_frame",
];

pub fn prone_contacts(model: &RobotModel, ws: &Workspace) -> Vec<Contact> {
    PRONE_CONTACTS
        .iter()
        .map(|(f, r)| Contact::at_frame(model, ws, f, *r, up()).unwrap())
        .collect()
}

pub fn fsr_contacts(model: &RobotModel, ws: &Workspace) -> Vec<Contact> {
    FSR_CONTACTS
        .iter()
        .map(|f| Contact::at_frame(model, ws, f, 0.0, up()).unwrap())
        .collect()
}

/// Standing upright, zero pose (torso frame = world; soles at z = -0.333 m).
pub fn nao_standing() -> (IsometryMatrix3<f64>, Vec<f64>) {
    (IsometryMatrix3::identity(), nao().neutral_configuration())
}

/// Checks `tau = g - J^T f` (joint rows) and the base rows against independently built
/// (allocating) Jacobians and gravity. Returns the base residual.
pub fn check_definition(
    model: &RobotModel,
    ws: &Workspace,
    contacts: &[Contact],
    settings: &StaticsSettings,
    sol: &StaticsSolution,
) -> f64 {
    let mut generalized = generalized_gravity_floating(model, ws, &settings.gravity);
    for (contact, f) in contacts.iter().zip(&sol.contact_forces_n) {
        let jac = point_jacobian(model, ws, contact.body, &contact.point, true);
        generalized -= jac.transpose() * DVector::from_column_slice(f.as_slice());
    }
    let residual = generalized.rows(0, 6).norm();
    assert_relative_eq!(residual, sol.equilibrium_residual, epsilon = 1e-9);
    for j in 0..model.nq() {
        assert!(
            (generalized[6 + j] - sol.joint_torques_unfolded_nm[j]).abs() < 1e-12,
            "{}: {} vs {}",
            model.joints()[j].name,
            generalized[6 + j],
            sol.joint_torques_unfolded_nm[j]
        );
    }
    let mut folded = sol.joint_torques_unfolded_nm.clone();
    model.fold_mimic_torques(&mut folded);
    for (a, b) in folded.iter().zip(&sol.joint_torques_nm) {
        assert!((a - b).abs() < 1e-15);
    }
    let objective: f64 = sol
        .joint_torques_nm
        .iter()
        .zip(&settings.joint_weights)
        .map(|(t, w)| w * t * t)
        .sum();
    assert_relative_eq!(objective, sol.objective, max_relative = 1e-12);
    residual
}

/// Within the friction cone, with the stated tolerance (N).
pub fn assert_within_cones(contacts: &[Contact], sol: &StaticsSolution, mu: f64, tolerance: f64) {
    for (contact, f) in contacts.iter().zip(&sol.contact_forces_n) {
        let normal = f.dot(&contact.normal);
        let tangential = (f - normal * contact.normal.into_inner()).norm();
        assert!(normal >= -tolerance, "{}: f_n = {normal}", contact.name);
        assert!(
            tangential <= mu * normal + tolerance,
            "{}: |f_t| = {tangential}, f_n = {normal}",
            contact.name
        );
    }
}

/// A three-hinged arch in the x-z plane: link `a` from foot 1 at (0, 0, 0) to the apex at
/// (L/2, 0, h), link `b` from the apex to foot 2 at (L, 0, 0), a point mass m at each link's
/// midpoint, a revolute joint at the apex about +y moving `b`. L = 1 m, h = 0.25 m, m = 1 kg.
pub const ARCH: &str = r#"<robot name="arch">
  <link name="a"><inertial><origin xyz="0.25 0 0.125"/><mass value="1"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.25 0 -0.125"/><mass value="1"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial></link>
  <joint name="apex" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.5 0 0.25"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
</robot>"#;

pub fn arch() -> (RobotModel, Workspace, Vec<Contact>) {
    let model = from_urdf_str(ARCH, "arch.urdf").unwrap();
    let ws = placements(&model, &IsometryMatrix3::identity(), &[0.0]);
    let contacts = vec![
        Contact {
            name: "foot1".into(),
            body: 0,
            point: Point3::new(0.0, 0.0, 0.0),
            normal: up(),
        },
        Contact {
            name: "foot2".into(),
            body: 1,
            point: Point3::new(1.0, 0.0, 0.0),
            normal: up(),
        },
    ];
    (model, ws, contacts)
}
