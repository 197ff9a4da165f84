//! Known cases of the consistency distance: our own solution (zero), a claim moved along a
//! direction no balanced contact force can produce (exactly that far), a flipped sign (found by
//! the convention search), and the pose rebuilt from a table's joint angles.

use approx::assert_abs_diff_eq;
use nalgebra::DMatrix;

use super::pose::pose_from_joint_angles;
use super::table::{TableConsistencySettings, table_consistency};
use super::*;
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::closed_chain_pose;
use crate::kinematics::jacobian::{BASE_DOF, point_jacobian_into};
use crate::statics::grid::{Grid3, GridAxis};
use crate::statics::quasi_static::solve_quasi_static;
use crate::statics::table::{PoseRecord, TorqueTable};
use crate::statics::table_builder::build_torque_table;
use crate::units::deg_to_rad;

const RIGHT_PITCH: [&str; 4] = ["RAnklePitch", "RKneePitch", "RHipPitch", "RShoulderPitch"];

fn nao() -> CrawlModel {
    CrawlModel::nao().unwrap().0
}

/// A pose of Table 1 with its workspace, contacts and our minimum-effort solution.
fn pose(model: &CrawlModel, deg: [f64; 3]) -> (Workspace, Vec<Contact>, StaticsSolution) {
    let mut ws = model.workspace();
    let p = closed_chain_pose(model, &mut ws, deg.map(deg_to_rad), 0.0).unwrap();
    let mut contacts = Vec::new();
    super::pose::floor_contacts(&p.contacts, &mut contacts);
    let settings = StaticsSettings::new(&model.robot);
    let mut scratch = StaticsScratch::new(&model.robot, contacts.len());
    let solution =
        solve_quasi_static(&model.robot, &ws, &contacts, &settings, &mut scratch).unwrap();
    assert_eq!(solution.status, StaticsStatus::Optimal);
    (ws, contacts, solution)
}

fn ids(model: &CrawlModel, names: &[&str]) -> Vec<usize> {
    names
        .iter()
        .map(|n| model.robot.joint_id(n).unwrap())
        .collect()
}

#[test]
fn our_own_solution_is_at_distance_zero() {
    let model = nao();
    let settings = StaticsSettings::new(&model.robot);
    for deg in [
        [20.0, -7.5, -60.0],
        [-2.5, -30.0, -45.0],
        [40.0, 10.0, -85.0],
    ] {
        let (ws, contacts, ours) = pose(&model, deg);
        // Every motor, then the right pitch joints alone.
        let motors: Vec<usize> = (0..model.robot.nq())
            .filter(|&j| model.robot.joints()[j].mimic.is_none())
            .collect();
        for joints in [motors, ids(&model, &RIGHT_PITCH)] {
            let claims: Vec<TorqueClaim> = joints
                .iter()
                .map(|&j| TorqueClaim::new(j, ours.joint_torques_nm[j]))
                .collect();
            let c = torque_consistency(&model.robot, &ws, &contacts, &claims, &settings).unwrap();
            assert_eq!(c.status, ConsistencyStatus::Solved);
            // Zero up to the Tikhonov term's bound (about 1e-5 N m, see the module documentation).
            assert!(c.distance_nm < 5e-5, "{deg:?}: {}", c.distance_nm);
            // The forces it found balance the robot and produce the claimed torques.
            for (claim, r) in claims.iter().zip(&c.residuals_nm) {
                assert!(r.abs() < 5e-5, "{}", model.robot.joints()[claim.joint].name);
            }
        }
    }
}

/// The map from balanced force changes (the null space of the base rows) to the torques of
/// `joints`, as a dense matrix.
fn balanced_force_to_torque(
    model: &CrawlModel,
    ws: &Workspace,
    contacts: &[Contact],
    joints: &[usize],
) -> DMatrix<f64> {
    let m = 3 * contacts.len();
    let nq = model.robot.nq();
    let mut jacobian = DMatrix::zeros(3, BASE_DOF + nq);
    let mut base = DMatrix::zeros(BASE_DOF, m);
    let mut torque = DMatrix::zeros(joints.len(), m);
    for (c, contact) in contacts.iter().enumerate() {
        point_jacobian_into(
            &model.robot,
            ws,
            contact.body,
            &contact.point,
            true,
            &mut jacobian,
        );
        for k in 0..3 {
            for i in 0..BASE_DOF {
                base[(i, 3 * c + k)] = jacobian[(k, i)];
            }
            for (r, &j) in joints.iter().enumerate() {
                // The Nao's claimed joints here have no mimic follower: u_j = g_j - J_j^T f.
                torque[(r, 3 * c + k)] = -jacobian[(k, BASE_DOF + j)];
            }
        }
    }
    // P = I - A^T (A A^T)^{-1} A projects onto the balanced force changes (A f = 0).
    let gram = (&base * base.transpose()).cholesky().unwrap();
    let projector = DMatrix::identity(m, m) - base.transpose() * gram.solve(&base);
    torque * projector
}

/// A unit vector of claimed-joint torques that no balanced force change produces (orthogonal
/// to the range of [`balanced_force_to_torque`]); the map must have rank `joints - 1`.
fn unreachable_direction(map: &DMatrix<f64>) -> nalgebra::DVector<f64> {
    let svd = map.clone().svd(true, false);
    let u = svd.u.unwrap();
    let rank = svd.singular_values.iter().filter(|s| **s > 1e-9).count();
    assert_eq!(rank, map.nrows() - 1, "{}", svd.singular_values);
    // The thin SVD of a k x m map (k < m) has all k left singular vectors; the last one, of
    // singular value zero, spans the complement.
    let order: Vec<usize> = {
        let mut o: Vec<usize> = (0..svd.singular_values.len()).collect();
        o.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
        o
    };
    u.column(order[0]).into_owned()
}

#[test]
fn a_claim_moved_where_no_contact_force_reaches_is_exactly_that_far() {
    let model = nao();
    let settings = StaticsSettings::new(&model.robot);
    let joints = ids(&model, &RIGHT_PITCH);
    for deg in [[20.0, -7.5, -60.0], [10.0, 0.0, -75.0]] {
        let (ws, contacts, ours) = pose(&model, deg);
        let map = balanced_force_to_torque(&model, &ws, &contacts, &joints);
        // A unit vector orthogonal to the range of the map (the toes' two force components
        // move three leg torques: one direction is left).
        let direction = unreachable_direction(&map);
        for amount in [0.05, 0.3, 1.0] {
            let claims: Vec<TorqueClaim> = joints
                .iter()
                .enumerate()
                .map(|(r, &j)| {
                    TorqueClaim::new(j, ours.joint_torques_nm[j] + amount * direction[r])
                })
                .collect();
            let c = torque_consistency(&model.robot, &ws, &contacts, &claims, &settings).unwrap();
            assert_eq!(c.status, ConsistencyStatus::Solved);
            assert_abs_diff_eq!(c.distance_nm, amount, epsilon = 1e-5);
            for (r, residual) in c.residuals_nm.iter().enumerate() {
                assert_abs_diff_eq!(*residual, amount * direction[r], epsilon = 1e-5);
            }
        }
    }
}

#[test]
fn a_flipped_sign_is_at_least_as_far_as_its_unreachable_part() {
    let model = nao();
    let settings = StaticsSettings::new(&model.robot);
    let (ws, contacts, ours) = pose(&model, [20.0, -7.5, -60.0]);
    let joints = ids(&model, &RIGHT_PITCH);
    let direction =
        unreachable_direction(&balanced_force_to_torque(&model, &ws, &contacts, &joints));
    // Flipping joint k moves the claim by -2 t_k e_k, whose part along the unreachable direction
    // alone is 2 |t_k v_k| away from every consistent vector: a lower bound of the distance.
    let mut largest = 0.0f64;
    for (k, &flipped) in joints.iter().enumerate() {
        let claims: Vec<TorqueClaim> = joints
            .iter()
            .map(|&j| {
                let t = ours.joint_torques_nm[j];
                TorqueClaim::new(j, if j == flipped { -t } else { t })
            })
            .collect();
        let c = torque_consistency(&model.robot, &ws, &contacts, &claims, &settings).unwrap();
        assert_eq!(c.status, ConsistencyStatus::Solved);
        let bound = 2.0 * (ours.joint_torques_nm[flipped] * direction[k]).abs();
        assert!(
            c.distance_nm >= bound - 1e-5,
            "{k}: {} < {bound}",
            c.distance_nm
        );
        largest = largest.max(c.distance_nm);
    }
    assert!(largest > 0.1, "{largest}");
}

#[test]
fn claims_are_validated() {
    let model = nao();
    let settings = StaticsSettings::new(&model.robot);
    let (ws, contacts, _) = pose(&model, [20.0, -7.5, -60.0]);
    let knee = model.robot.joint_id("RKneePitch").unwrap();
    let follower = model.robot.joint_id("RHipYawPitch").unwrap();
    for (claims, needle) in [
        (vec![], "at least one"),
        (
            vec![TorqueClaim::new(knee, 1.0), TorqueClaim::new(knee, 2.0)],
            "twice",
        ),
        (vec![TorqueClaim::new(knee, f64::NAN)], "RKneePitch"),
        (vec![TorqueClaim::new(follower, 0.5)], "LHipYawPitch"),
        (vec![TorqueClaim::new(10_000, 0.5)], "joint index"),
    ] {
        let message = torque_consistency(&model.robot, &ws, &contacts, &claims, &settings)
            .unwrap_err()
            .to_string();
        assert!(message.contains(needle), "{message}");
    }
}

#[test]
fn a_pose_without_support_has_no_consistent_torques() {
    let model = nao();
    let settings = StaticsSettings::new(&model.robot);
    let (ws, contacts, _) = pose(&model, [20.0, -7.5, -60.0]);
    // Only the forearm contacts: nothing holds the legs up.
    let forearms: Vec<Contact> = contacts
        .iter()
        .filter(|c| c.name.contains("elbow") || c.name.contains("wrist"))
        .cloned()
        .collect();
    assert_eq!(forearms.len(), 4);
    let claims = [TorqueClaim::new(
        model.robot.joint_id("RKneePitch").unwrap(),
        0.0,
    )];
    let c = torque_consistency(&model.robot, &ws, &forearms, &claims, &settings).unwrap();
    assert_eq!(c.status, ConsistencyStatus::PoseInfeasible);
    assert!(c.distance_nm.is_nan());
}

#[test]
fn a_pose_rebuilt_from_its_own_joint_angles_is_the_same_pose() {
    let model = nao();
    let mut ws = model.workspace();
    let parameters = [20.0, -7.5, -60.0].map(deg_to_rad);
    let original = closed_chain_pose(&model, &mut ws, parameters, 0.0).unwrap();
    let angles = [0, 1, 2, 3].map(|i| original.q[model.joints.planar[i][1]]);
    let (mut q, mut points, mut contacts) = (vec![0.0; model.robot.nq()], vec![], vec![]);
    let rebuilt =
        pose_from_joint_angles(&model, angles, &mut ws, &mut q, &mut points, &mut contacts)
            .unwrap();
    assert_abs_diff_eq!(
        rebuilt.elbow_distance_m,
        model.chain.elbow_distance,
        epsilon = 1e-9
    );
    for (a, b) in q.iter().zip(&original.q) {
        assert_abs_diff_eq!(a, b, epsilon = 1e-9);
    }
    for (a, b) in points.iter().zip(&original.contacts) {
        assert_abs_diff_eq!((a.world - b.world).norm(), 0.0, epsilon = 1e-9);
    }
    assert!(rebuilt.above_floor);
    assert_eq!(contacts.len(), original.contacts.len());
}

/// Our table on a small grid, cut down to the right pitch joints (torques and angles) with some
/// columns' signs flipped, as a foreign table would come.
fn flipped_table(model: &CrawlModel, flips: [f64; 4]) -> TorqueTable {
    let grid = Grid3::new(
        GridAxis::new("theta3", deg_to_rad(0.0), deg_to_rad(10.0), 3).unwrap(),
        GridAxis::new("theta4", deg_to_rad(-20.0), deg_to_rad(10.0), 2).unwrap(),
        GridAxis::new("alpha", deg_to_rad(-80.0), deg_to_rad(10.0), 3).unwrap(),
    );
    let settings = StaticsSettings::new(&model.robot);
    let ours = build_torque_table(model, &grid, &settings, &|_| {}).unwrap();
    let torque_columns: Vec<usize> = RIGHT_PITCH
        .iter()
        .map(|n| ours.torque_names.iter().position(|t| t == n).unwrap())
        .collect();
    let angle_columns: Vec<usize> = RIGHT_PITCH
        .iter()
        .map(|n| ours.angle_names.iter().position(|t| t == n).unwrap())
        .collect();
    let poses = ours
        .poses
        .iter()
        .map(|p| PoseRecord {
            status: p.status,
            torques_nm: torque_columns
                .iter()
                .zip(flips)
                .map(|(&c, s)| s * p.torques_nm[c])
                .collect(),
            angles_rad: angle_columns.iter().map(|&c| p.angles_rad[c]).collect(),
            contact_forces_n: vec![],
            limit_violations: vec![],
        })
        .collect();
    let names: Vec<String> = RIGHT_PITCH.iter().map(|s| s.to_string()).collect();
    TorqueTable::new(grid, "flipped", names.clone(), names, vec![], poses).unwrap()
}

#[test]
fn the_sign_search_finds_a_flipped_convention() {
    let model = nao();
    let flips = [1.0, -1.0, 1.0, -1.0];
    let table = flipped_table(&model, flips);
    let settings = TableConsistencySettings::new(&model);
    let result = table_consistency(&model, &table, &settings).unwrap();
    assert!(result.searched);
    assert_eq!(result.conventions.len(), 16);
    assert_eq!(result.conventions[result.best][..3], flips[..3]);
    let summary = super::summary::summarize(&result, &table.grid, 1e-3);
    assert!(summary.counted >= 6, "{summary:?}");
    assert!(summary.best_rms_distance_nm < 1e-5, "{summary:?}");
    assert!(summary.own_rms_distance_nm > 0.05, "{summary:?}");
    assert_abs_diff_eq!(summary.agreeing_fraction, 1.0);
    // The leg joints' signs are pinned down: each flip alone costs distance. The shoulder's is
    // not: the forearm forces make any shoulder torque, so both of its signs are consistent.
    for joint in &summary.joints[..3] {
        assert!(joint.flip_margin_nm.unwrap() > 0.01, "{joint:?}");
    }
    assert!(summary.joints[3].flip_margin_nm.unwrap() < 1e-6);
    // The right leg's three torques pin down the right toes' summed x and z force (the two toe
    // points share their sagittal position): the same as ours, since the table is ours.
    let toes = summary
        .forces
        .iter()
        .find(|g| g.group == "right toes")
        .unwrap();
    for l in [0, 2] {
        assert!(toes.median_difference_n[l].abs() < 1e-4, "{toes:?}");
    }
}
