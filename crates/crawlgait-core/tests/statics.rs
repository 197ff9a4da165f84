//! The quasi-static torque model: equilibrium, virtual work, a hand-solved arch, invariance to the
//! choice of root link, left-right symmetry of the Nao, infeasibility, settings and weights. The
//! solver paths against each other: `statics_paths.rs`.

mod common;
mod statics_support;

use approx::assert_relative_eq;
use crawlgait_core::Error;
use crawlgait_core::kinematics::jacobian::point_jacobian;
use crawlgait_core::model::urdf::from_urdf_str;
use crawlgait_core::model::{RobotModel, Workspace, nao};
use crawlgait_core::statics::gravity::{STANDARD_GRAVITY, default_gravity, potential_energy};
use crawlgait_core::statics::quasi_static::{
    Contact, StaticsScratch, StaticsSettings, StaticsStatus, default_joint_weights,
    solve_quasi_static,
};
use nalgebra::{
    DMatrix, DVector, IsometryMatrix3, Point3, Rotation3, SymmetricEigen, Translation3, Vector3,
};

use statics_support::*;

#[test]
fn equilibrium_and_torques_reproduce_the_definition() {
    let model = nao();
    let settings = StaticsSettings::new(&model);
    for (base, q, prone) in [
        {
            let (b, q) = nao_standing();
            (b, q, false)
        },
        {
            let (b, q) = nao_prone(0.0, -1.0, 1.4);
            (b, q, true)
        },
        {
            let (b, q) = nao_prone(0.3, -0.8, 1.2);
            (b, q, true)
        },
    ] {
        let ws = placements(&model, &base, &q);
        let contacts = if prone {
            prone_contacts(&model, &ws)
        } else {
            fsr_contacts(&model, &ws)
        };
        let sol = solve(&model, &ws, &contacts, &settings);
        assert_eq!(sol.status, StaticsStatus::Optimal, "{}", sol.solver);
        assert!(
            sol.equilibrium_residual < 1e-9,
            "{}",
            sol.equilibrium_residual
        );
        assert!(check_definition(&model, &ws, &contacts, &settings, &sol) < 1e-9);
        assert_within_cones(&contacts, &sol, settings.friction_coefficient, 1e-5);
        // Total vertical support equals the weight.
        let support: f64 = sol.contact_forces_n.iter().map(|f| f.z).sum();
        assert_relative_eq!(
            support,
            model.total_mass() * STANDARD_GRAVITY,
            epsilon = 1e-9
        );
    }
}

/// Richardson-extrapolated central difference (error O(h^4)).
fn derivative(f: impl Fn(f64) -> f64) -> f64 {
    let h = 1e-3;
    let d1 = (f(h) - f(-h)) / (2.0 * h);
    let d2 = (f(h / 2.0) - f(-h / 2.0)) / h;
    (4.0 * d2 - d1) / 3.0
}

/// Virtual work: along any motion that keeps every contact point fixed, the power of the joint
/// torques equals the rate of change of the potential energy (the contact forces do no work and
/// the base carries no actuator). Motions from the null space of the contact Jacobian, in the
/// independent coordinates (the mimic follower moves with its leader). Tolerance 1e-7 J per unit
/// of the path parameter, against |dV/ds| of order 0.1-1.
#[test]
fn virtual_work_along_contact_preserving_motions() {
    let model = nao();
    let settings = StaticsSettings::new(&model);
    let (base, q) = nao_prone(0.2, -0.9, 1.3);
    let ws = placements(&model, &base, &q);
    let contacts = prone_contacts(&model, &ws);
    let sol = solve(&model, &ws, &contacts, &settings);
    assert_eq!(sol.status, StaticsStatus::Optimal);
    let nq = model.nq();
    // Expansion from independent velocities (6 base + leaders) to all 6 + nq.
    let independent: Vec<usize> = (0..nq)
        .filter(|&j| model.joints()[j].mimic.is_none())
        .collect();
    let mut expansion = DMatrix::zeros(6 + nq, 6 + independent.len());
    for k in 0..6 {
        expansion[(k, k)] = 1.0;
    }
    for (col, &j) in independent.iter().enumerate() {
        expansion[(6 + j, 6 + col)] = 1.0;
    }
    for (j, joint) in model.joints().iter().enumerate() {
        if let Some(m) = joint.mimic {
            let col = independent.iter().position(|&l| l == m.leader).unwrap();
            expansion[(6 + j, 6 + col)] = m.multiplier;
        }
    }
    let mut jacobian = DMatrix::zeros(3 * contacts.len(), 6 + nq);
    for (c, contact) in contacts.iter().enumerate() {
        jacobian.rows_mut(3 * c, 3).copy_from(&point_jacobian(
            &model,
            &ws,
            contact.body,
            &contact.point,
            true,
        ));
    }
    let reduced = &jacobian * &expansion;
    let eigen = SymmetricEigen::new(reduced.transpose() * &reduced);
    let largest = eigen.eigenvalues.max();
    let null: Vec<DVector<f64>> = (0..eigen.eigenvalues.len())
        .filter(|&i| eigen.eigenvalues[i] < 1e-12 * largest)
        .map(|i| &expansion * eigen.eigenvectors.column(i))
        .collect();
    // 32 - 1 mimic - 24 constraints = 7 at least.
    assert!(null.len() >= 7, "null space of dimension {}", null.len());
    let gravity = default_gravity();
    for v in &null {
        assert!((&jacobian * v).norm() < 1e-9);
        let moved = |s: f64| -> f64 {
            let o = base.translation.vector;
            let omega = Vector3::new(v[3], v[4], v[5]) * s;
            let rotation = Rotation3::new(omega);
            let shifted = Translation3::from(o + s * Vector3::new(v[0], v[1], v[2]))
                * rotation
                * Translation3::from(-o)
                * base;
            let qs: Vec<f64> = q
                .iter()
                .enumerate()
                .map(|(j, qj)| qj + s * v[6 + j])
                .collect();
            potential_energy(&model, &placements(&model, &shifted, &qs), &gravity)
        };
        let d_potential = derivative(moved);
        let power: f64 = (0..nq)
            .map(|j| sol.joint_torques_unfolded_nm[j] * v[6 + j])
            .sum();
        // The same through the motors: folded torques times the leaders' velocities.
        let motor_power: f64 = (0..nq).map(|j| sol.joint_torques_nm[j] * v[6 + j]).sum();
        assert!(
            (power - d_potential).abs() < 1e-7,
            "power {power} vs dV/ds {d_potential}"
        );
        assert!((motor_power - power).abs() < 1e-12);
    }
}

/// Solved by hand. Vertical: by symmetry and moment balance about foot 1,
/// `-L f2z + m g (L/4 + 3L/4) = 0`, so `f1z = f2z = m g = 9.80665 N`. Lateral forces vanish
/// (force and z-moment balance with both feet on the x axis). Horizontal: `f1x = -f2x = H` is free
/// (the statically indeterminate thrust). Apex torque (on `b`, about +y) from link `b`'s free
/// body: `tau = dV/dq - J^T f = -m g L/4 - (-(h) (-H) ... )`, which works out to
/// `tau = m g L/4 - h H` (gravity on b: `-m g L/4`; foot 2's force `(-H, 0, m g)` at lever
/// `(L/2, 0, -h)` from the apex: `J^T f2 = (L/2)(-(-m g))... = h H - m g L/2` subtracted).
/// * mu = 2: the optimum `tau = 0` needs `H = m g L / (4 h) = m g = 9.80665 N`, `H / f_z = 1 <= 2`:
///   closed form, forces (9.80665, 0, 9.80665) and (-9.80665, 0, 9.80665).
/// * mu = 0.5: friction caps `H <= mu m g = 4.903325 N`, so `tau = m g (L/4 - h mu) =
///   9.80665 * (0.25 - 0.125) = 1.22583125 N m`: conic, bound active at both feet.
#[test]
fn hand_solved_three_hinged_arch() {
    let (model, ws, contacts) = arch();
    let mg = STANDARD_GRAVITY;
    let mut settings = StaticsSettings::new(&model);
    settings.friction_coefficient = 2.0;
    let sol = solve(&model, &ws, &contacts, &settings);
    assert_eq!(sol.status, StaticsStatus::Optimal);
    assert_eq!(sol.solver, "closed-form");
    assert!(!sol.bounds_active);
    assert!(
        sol.joint_torques_nm[0].abs() < 1e-8,
        "{}",
        sol.joint_torques_nm[0]
    );
    assert_relative_eq!(
        sol.contact_forces_n[0],
        Vector3::new(mg, 0.0, mg),
        epsilon = 1e-7
    );
    assert_relative_eq!(
        sol.contact_forces_n[1],
        Vector3::new(-mg, 0.0, mg),
        epsilon = 1e-7
    );
    check_definition(&model, &ws, &contacts, &settings, &sol);

    settings.friction_coefficient = 0.5;
    let sol = solve(&model, &ws, &contacts, &settings);
    assert_eq!(sol.status, StaticsStatus::Optimal);
    assert_eq!(sol.solver, "clarabel");
    assert!(sol.bounds_active);
    assert!(sol.equilibrium_residual < 1e-9);
    assert_relative_eq!(sol.joint_torques_nm[0], 1.22583125, epsilon = 1e-6);
    assert_relative_eq!(
        sol.contact_forces_n[0],
        Vector3::new(0.5 * mg, 0.0, mg),
        epsilon = 1e-5
    );
    assert_relative_eq!(
        sol.contact_forces_n[1],
        Vector3::new(-0.5 * mg, 0.0, mg),
        epsilon = 1e-5
    );
    check_definition(&model, &ws, &contacts, &settings, &sol);
}

/// With the only joint weighted zero, every balanced force distribution is optimal and the
/// Tikhonov term picks the least-norm one: no thrust, `f = (0, 0, m g)` at each foot.
#[test]
fn regularisation_picks_the_least_norm_forces() {
    let (model, ws, contacts) = arch();
    let mut settings = StaticsSettings::new(&model);
    settings.joint_weights = vec![0.0];
    let sol = solve(&model, &ws, &contacts, &settings);
    assert_eq!(sol.status, StaticsStatus::Optimal);
    for f in &sol.contact_forces_n {
        assert_relative_eq!(*f, Vector3::new(0.0, 0.0, STANDARD_GRAVITY), epsilon = 1e-9);
    }
}

/// The regularisation changes the torques negligibly: 1e-10 (default) against 1e-13 on the Nao,
/// standing (8 sole points) and prone (toes and forearms, including two points on each rigid
/// forearm that can squeeze each other).
#[test]
fn regularisation_changes_torques_negligibly() {
    let model = nao();
    for (base, q, prone) in [
        {
            let (b, q) = nao_standing();
            (b, q, false)
        },
        {
            let (b, q) = nao_prone(0.0, -1.0, 1.4);
            (b, q, true)
        },
    ] {
        let ws = placements(&model, &base, &q);
        let contacts = if prone {
            prone_contacts(&model, &ws)
        } else {
            fsr_contacts(&model, &ws)
        };
        let mut settings = StaticsSettings::new(&model);
        let coarse = solve(&model, &ws, &contacts, &settings);
        settings.force_regularization = 1e-13;
        let fine = solve(&model, &ws, &contacts, &settings);
        assert_eq!(coarse.status, StaticsStatus::Optimal);
        assert_eq!(fine.status, StaticsStatus::Optimal);
        for (a, b) in coarse.joint_torques_nm.iter().zip(&fine.joint_torques_nm) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        assert!((coarse.objective - fine.objective).abs() < 1e-6 * (1.0 + fine.objective));
    }
}

/// A chain of three links A - B - C (two revolute joints, 4 contacts: two under A, two under C),
/// written once with A as the root and once with C as the root. Link frames sit on the joint that
/// moves them, so the pivots are the same points; reversing a joint's parent and child and
/// negating its axis keeps the same relative motion for the same q, hence the same torque.
fn chain_urdf(root_is_a: bool) -> String {
    let inertial = |x: f64, y: f64, z: f64, m: f64| {
        format!(
            r#"<inertial><origin xyz="{x} {y} {z}"/><mass value="{m}"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>"#
        )
    };
    let limit = r#"<limit lower="-3" upper="3" effort="10" velocity="1"/>"#;
    // World positions at q = 0 (all frames unrotated): pivots P1, P2; mass centres cA, cB, cC.
    let (p1, p2) = ([0.3, 0.02, 0.2], [0.6, -0.01, 0.15]);
    let (ca, cb, cc) = ([0.1, 0.0, 0.05], [0.45, 0.01, 0.25], [0.8, 0.0, 0.05]);
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let xyz = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
    if root_is_a {
        format!(
            r#"<robot name="chain_a">
  <link name="A">{}</link><link name="B">{}</link><link name="C">{}</link>
  <joint name="j1" type="revolute"><parent link="A"/><child link="B"/><origin xyz="{}"/><axis xyz="0 1 0"/>{limit}</joint>
  <joint name="j2" type="revolute"><parent link="B"/><child link="C"/><origin xyz="{}"/><axis xyz="0 0.8 0.6"/>{limit}</joint>
</robot>"#,
            inertial(ca[0], ca[1], ca[2], 1.0),
            {
                let v = sub(cb, p1);
                inertial(v[0], v[1], v[2], 0.5)
            },
            {
                let v = sub(cc, p2);
                inertial(v[0], v[1], v[2], 0.8)
            },
            xyz(p1),
            xyz(sub(p2, p1)),
        )
    } else {
        // Root C with its frame at P2; B's frame also at P2 (its joint j2 is there); A's at P1.
        format!(
            r#"<robot name="chain_c">
  <link name="C">{}</link><link name="B">{}</link><link name="A">{}</link>
  <joint name="j2" type="revolute"><parent link="C"/><child link="B"/><origin xyz="0 0 0"/><axis xyz="0 -0.8 -0.6"/>{limit}</joint>
  <joint name="j1" type="revolute"><parent link="B"/><child link="A"/><origin xyz="{}"/><axis xyz="0 -1 0"/>{limit}</joint>
</robot>"#,
            {
                let v = sub(cc, p2);
                inertial(v[0], v[1], v[2], 0.8)
            },
            {
                let v = sub(cb, p2);
                inertial(v[0], v[1], v[2], 0.5)
            },
            {
                let v = sub(ca, p1);
                inertial(v[0], v[1], v[2], 1.0)
            },
            xyz(sub(p1, p2)),
        )
    }
}

#[test]
fn invariant_to_the_choice_of_root_link() {
    let model_a = from_urdf_str(&chain_urdf(true), "chain_a.urdf").unwrap();
    let model_c = from_urdf_str(&chain_urdf(false), "chain_c.urdf").unwrap();
    let q_of = |model: &RobotModel| {
        let mut q = vec![0.0; 2];
        q[model.joint_id("j1").unwrap()] = 0.2;
        q[model.joint_id("j2").unwrap()] = -0.15;
        q
    };
    let ws_a = placements(&model_a, &IsometryMatrix3::identity(), &q_of(&model_a));
    let body_of = |model: &RobotModel, link: &str| model.frame(model.frame_id(link).unwrap()).body;
    let base_c = ws_a.body_placements[body_of(&model_a, "C")];
    let ws_c = placements(&model_c, &base_c, &q_of(&model_c));
    // Same physical configuration: the same centre of mass and body A in the same place.
    let com = |m: &RobotModel, ws: &Workspace| ws.subtree_first_moments[0] / m.total_mass();
    assert_relative_eq!(com(&model_a, &ws_a), com(&model_c, &ws_c), epsilon = 1e-12);
    let frame_a_in_c = ws_c.body_placements[body_of(&model_c, "A")];
    let p1_from_a = ws_a.body_placements[body_of(&model_a, "B")]
        .translation
        .vector;
    assert_relative_eq!(frame_a_in_c.translation.vector, p1_from_a, epsilon = 1e-12);
    // Contacts: points given on A and C at q = 0, carried by A's and C's placements (model A).
    let local = [
        ("A", [0.0, 0.1, 0.0]),
        ("A", [0.0, -0.1, 0.0]),
        ("C", [0.9, 0.1, 0.0]),
        ("C", [0.9, -0.1, 0.0]),
    ];
    let contacts_for = |model: &RobotModel| -> Vec<Contact> {
        local
            .iter()
            .enumerate()
            .map(|(i, (link, p))| {
                // Points relative to model A's link frames at q = 0: A at the origin, C at P2.
                let frame_offset = if *link == "A" {
                    Vector3::zeros()
                } else {
                    Vector3::new(0.6, -0.01, 0.15)
                };
                let world = ws_a.body_placements[body_of(&model_a, link)]
                    * Point3::from(Vector3::from(*p) - frame_offset);
                Contact {
                    name: format!("c{i}"),
                    body: body_of(model, link),
                    point: world,
                    normal: up(),
                }
            })
            .collect()
    };
    let weights_for = |model: &RobotModel| {
        let mut w = vec![0.0; 2];
        w[model.joint_id("j1").unwrap()] = 1.0;
        w[model.joint_id("j2").unwrap()] = 2.0;
        w
    };
    // mu = 5: closed form (no bound active), forces unique (least norm). mu = 0.8: friction
    // binds (conic). The torques must agree in both; the forces only where the optimum is
    // computed exactly: the interior-point solution is accurate in the torques but only to about
    // 1e-2 N along the force directions that only the tiny Tikhonov term sees.
    for (mu, path) in [(5.0, "closed-form"), (0.8, "clarabel")] {
        let mut sols = Vec::new();
        for (model, ws) in [(&model_a, &ws_a), (&model_c, &ws_c)] {
            let mut settings = StaticsSettings::new(model);
            settings.friction_coefficient = mu;
            settings.joint_weights = weights_for(model);
            let contacts = contacts_for(model);
            let sol = solve(model, ws, &contacts, &settings);
            assert_eq!(sol.status, StaticsStatus::Optimal);
            assert_eq!(sol.solver, path);
            check_definition(model, ws, &contacts, &settings, &sol);
            sols.push(sol);
        }
        for name in ["j1", "j2"] {
            let (ta, tc) = (
                sols[0].joint_torques_nm[model_a.joint_id(name).unwrap()],
                sols[1].joint_torques_nm[model_c.joint_id(name).unwrap()],
            );
            assert!((ta - tc).abs() < 1e-6, "mu {mu}, {name}: {ta} vs {tc}");
        }
        // Tolerance 1e-4 N on forces of about 6 N: the two models' Tikhonov weights differ
        // (eps is relative to each model's ||B||^2), and the flat directions are solved to ~1e-6.
        if path == "closed-form" {
            for (fa, fc) in sols[0]
                .contact_forces_n
                .iter()
                .zip(&sols[1].contact_forces_n)
            {
                assert!((fa - fc).norm() < 1e-4, "mu {mu}: {fa} vs {fc}");
            }
        }
    }
}

/// The mirror partner of a left joint and the sign relating their positions and torques, from
/// the world axes at the zero pose: a rotation axis (pseudo-vector) mirrors through the x-z plane
/// as `(ax, ay, az) -> (-ax, ay, -az)`.
fn mirror_pairs(model: &RobotModel) -> Vec<(usize, usize, f64)> {
    let ws = placements(
        model,
        &IsometryMatrix3::identity(),
        &model.neutral_configuration(),
    );
    model
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.name.starts_with('L'))
        .map(|(l, j)| {
            let r = model.joint_id(&format!("R{}", &j.name[1..])).unwrap();
            let a = ws.joint_axes[l];
            let sign = Vector3::new(-a.x, a.y, -a.z).dot(&ws.joint_axes[r]);
            assert!((sign.abs() - 1.0).abs() < 1e-9, "{}", j.name);
            (l, r, sign.round())
        })
        .collect()
}

fn mirrored_fsr_contacts(model: &RobotModel, ws: &Workspace) -> Vec<Contact> {
    let left: Vec<Contact> = FSR_CONTACTS[..4]
        .iter()
        .map(|f| Contact::at_frame(model, ws, f, 0.0, up()).unwrap())
        .collect();
    let right_body = model.frame(model.frame_id("r_sole").unwrap()).body;
    // Same order as FSR_CONTACTS: RFsrFL mirrors LFsrFR, RFsrFR mirrors LFsrFL, and so on.
    let right = [1, 0, 3, 2].map(|i: usize| {
        let p = left[i].point;
        Contact {
            name: format!("mirror of {}", left[i].name),
            body: right_body,
            point: Point3::new(p.x, -p.y, p.z),
            normal: up(),
        }
    });
    left.into_iter().chain(right).collect()
}

#[test]
fn left_equals_right_for_symmetric_poses() {
    let model = nao();
    let pairs = mirror_pairs(&model);
    assert_eq!(pairs.len(), 12);
    let settings = StaticsSettings::new(&model);
    let prone_mirror = [(0, 3), (1, 2), (4, 6), (5, 7)];
    let fsr_mirror = [(0, 5), (1, 4), (2, 7), (3, 6)];
    for (base, q, prone) in [
        {
            let (b, q) = nao_standing();
            (b, q, false)
        },
        {
            let (b, q) = nao_prone(0.0, -1.0, 1.4);
            (b, q, true)
        },
        {
            let (b, q) = nao_prone(0.4, -0.7, 1.0);
            (b, q, true)
        },
    ] {
        let ws = placements(&model, &base, &q);
        // The official FSR frames are not exactly mirror images (x -0.02965 vs -0.03025): the
        // right sole's points are the left ones mirrored.
        let contacts = if prone {
            prone_contacts(&model, &ws)
        } else {
            mirrored_fsr_contacts(&model, &ws)
        };
        let sol = solve(&model, &ws, &contacts, &settings);
        assert_eq!(sol.status, StaticsStatus::Optimal);
        let tau = &sol.joint_torques_unfolded_nm;
        for &(l, r, sign) in &pairs {
            assert!(
                (tau[r] - sign * tau[l]).abs() < 1e-6,
                "{} {} vs {} {}",
                model.joints()[l].name,
                tau[l],
                model.joints()[r].name,
                tau[r]
            );
        }
        assert!(tau[model.joint_id("HeadYaw").unwrap()].abs() < 1e-6);
        for (a, b) in if prone { prone_mirror } else { fsr_mirror } {
            let (fa, fb) = (sol.contact_forces_n[a], sol.contact_forces_n[b]);
            assert!(
                (fa - Vector3::new(fb.x, -fb.y, fb.z)).norm() < 1e-4,
                "{fa} vs {fb}"
            );
        }
    }
}

#[test]
fn infeasible_poses_are_a_status() {
    let model = nao();
    let settings = StaticsSettings::new(&model);
    // Standing on the four toe corners only: the centre of mass is 9 cm behind them.
    let (base, q) = nao_standing();
    let ws = placements(&model, &base, &q);
    let toes: Vec<Contact> = ["l_toe_left", "l_toe_right", "r_toe_left", "r_toe_right"]
        .iter()
        .map(|f| Contact::at_frame(&model, &ws, f, 0.0, up()).unwrap())
        .collect();
    let sol = solve(&model, &ws, &toes, &settings);
    assert_eq!(sol.status, StaticsStatus::Infeasible);
    assert_eq!(sol.solver, "clarabel");
    // Too little friction: the arch on a floor tilted 30 deg (gravity tilted; tan 30 = 0.577 > 0.5)
    // slides; at 20 deg (tan = 0.364) it holds.
    let (arch_model, arch_ws, arch_contacts) = arch();
    let mut tilted = StaticsSettings::new(&arch_model);
    for (degrees, expected) in [
        (30.0f64, StaticsStatus::Infeasible),
        (20.0, StaticsStatus::Optimal),
    ] {
        let t = degrees.to_radians();
        tilted.gravity = STANDARD_GRAVITY * Vector3::new(t.sin(), 0.0, -t.cos());
        let ws = placements(&arch_model, &IsometryMatrix3::identity(), &[0.0]);
        let _ = &arch_ws;
        let sol = solve(&arch_model, &ws, &arch_contacts, &tilted);
        assert_eq!(sol.status, expected, "{degrees} deg");
    }
    // No contacts at all.
    let sol = solve(&model, &ws, &[], &settings);
    assert_eq!(sol.status, StaticsStatus::Infeasible);
}

#[test]
fn invalid_settings_and_contacts_are_errors() {
    let model = nao();
    let (base, q) = nao_standing();
    let ws = placements(&model, &base, &q);
    let contacts = fsr_contacts(&model, &ws);
    let mut scratch = StaticsScratch::new(&model, contacts.len());
    for mu in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        let mut settings = StaticsSettings::new(&model);
        settings.friction_coefficient = mu;
        let e = solve_quasi_static(&model, &ws, &contacts, &settings, &mut scratch).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { .. }), "{e}");
    }
    let mut settings = StaticsSettings::new(&model);
    settings.joint_weights.pop();
    assert!(matches!(
        solve_quasi_static(&model, &ws, &contacts, &settings, &mut scratch),
        Err(Error::Dimension { .. })
    ));
    let mut settings = StaticsSettings::new(&model);
    settings.joint_weights[3] = -1.0;
    assert!(matches!(
        solve_quasi_static(&model, &ws, &contacts, &settings, &mut scratch),
        Err(Error::InvalidParameter { .. })
    ));
    let settings = StaticsSettings::new(&model);
    let mut bad = contacts.clone();
    bad[0].body = 999;
    assert!(matches!(
        solve_quasi_static(&model, &ws, &bad, &settings, &mut scratch),
        Err(Error::OutOfRange { .. })
    ));
    let mut bad = contacts.clone();
    bad[1].point.x = f64::NAN;
    assert!(matches!(
        solve_quasi_static(&model, &ws, &bad, &settings, &mut scratch),
        Err(Error::NonFinite { .. })
    ));
    assert!(Contact::at_frame(&model, &ws, "no_such_frame", 0.0, up()).is_err());
}

#[test]
fn default_weights_follow_the_seed() {
    let model = nao();
    let w = default_joint_weights(&model);
    let weight = |name: &str| w[model.joint_id(name).unwrap()];
    for side in ["L", "R"] {
        for (joint, expected) in [
            ("AnklePitch", 1.0),
            ("KneePitch", 1.0),
            ("HipPitch", 1.0),
            ("ShoulderPitch", 5.0),
            ("HipRoll", 1.0),
            ("AnkleRoll", 1.0),
            ("HipYawPitch", 1.0),
            ("ElbowRoll", 5.0),
            ("ShoulderRoll", 5.0),
            ("ElbowYaw", 5.0),
            ("WristYaw", 5.0),
            ("Hand", 5.0),
        ] {
            assert_relative_eq!(weight(&format!("{side}{joint}")), expected);
        }
    }
    assert_relative_eq!(weight("HeadYaw"), 1.0);
    assert_relative_eq!(weight("HeadPitch"), 1.0);
}
