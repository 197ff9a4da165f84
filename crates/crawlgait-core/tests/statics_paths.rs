//! The quasi-static solver paths against each other: closed form, the working set over lifting
//! and sliding contacts (cold and warm-started along grid rows) and Clarabel's SOCP, on random
//! and Table 1 crawl poses; the table independent of the thread count.

mod common;
mod statics_support;

use common::Lcg;
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::model::{RobotModel, Workspace, nao};
use crawlgait_core::statics::quasi_static::{
    Contact, StaticsMethod, StaticsSettings, StaticsSolution, StaticsStatus,
};

use statics_support::*;

/// When no bound is active the closed form and Clarabel find the same optimum.
#[test]
fn closed_form_and_clarabel_agree_without_active_bounds() {
    let model = nao();
    let (base, q) = nao_standing();
    let ws = placements(&model, &base, &q);
    let contacts = fsr_contacts(&model, &ws);
    let mut settings = StaticsSettings::new(&model);
    let closed = solve(&model, &ws, &contacts, &settings);
    assert_eq!(closed.solver, "closed-form");
    settings.method = StaticsMethod::Conic;
    let conic = solve(&model, &ws, &contacts, &settings);
    assert_eq!(conic.solver, "clarabel");
    assert_eq!(conic.status, StaticsStatus::Optimal);
    assert!(!conic.bounds_active);
    for (a, b) in closed.joint_torques_nm.iter().zip(&conic.joint_torques_nm) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
    for (a, b) in closed.contact_forces_n.iter().zip(&conic.contact_forces_n) {
        assert!((a - b).norm() < 1e-4, "{a} vs {b}");
    }
    // The arch with enough friction, too.
    let (arch_model, arch_ws, arch_contacts) = arch();
    let mut settings = StaticsSettings::new(&arch_model);
    settings.friction_coefficient = 2.0;
    let closed = solve(&arch_model, &arch_ws, &arch_contacts, &settings);
    settings.method = StaticsMethod::Conic;
    let conic = solve(&arch_model, &arch_ws, &arch_contacts, &settings);
    assert!((closed.joint_torques_nm[0] - conic.joint_torques_nm[0]).abs() < 1e-6);
    for (a, b) in closed.contact_forces_n.iter().zip(&conic.contact_forces_n) {
        assert!((a - b).norm() < 1e-5, "{a} vs {b}");
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
    /// Random near-symmetric poses (prone crawl-like with random shoulder, hip and knee angles,
    /// plus independent noise on every joint), 8 contacts: whenever the status is Optimal the
    /// balance holds to 1e-9, the forces lie in their cones, and the torques match the definition.
    #[test]
    fn optimal_means_balanced(seed in 0u64..1_000_000, shoulder in -0.3..0.6f64, hip in -1.3..-0.5f64, knee in 0.6..1.8f64, noise in 0.0..0.1f64) {
        let model = nao();
        let (base, mut q) = nao_prone(shoulder, hip, knee);
        let mut rng = Lcg(seed);
        for qj in q.iter_mut() {
            *qj += rng.uniform(-noise, noise);
        }
        model.enforce_mimic(&mut q);
        let ws = placements(&model, &base, &q);
        let contacts = prone_contacts(&model, &ws);
        let settings = StaticsSettings::new(&model);
        let sol = solve(&model, &ws, &contacts, &settings);
        if sol.status == StaticsStatus::Optimal {
            proptest::prop_assert!(sol.equilibrium_residual < 1e-9, "{}", sol.equilibrium_residual);
            check_definition(&model, &ws, &contacts, &settings, &sol);
            assert_within_cones(&contacts, &sol, settings.friction_coefficient, 1e-5);
        }
    }
}

/// The active-set result against the forced conic one: torques within 1e-6 N m, objective within
/// 1e-8 relative, balance below 1e-9, forces in their cones. Returns whether the automatic
/// solver took the active-set path (it is compared only then, and whenever it did not, it must
/// agree with Clarabel in status).
fn active_set_matches_conic(
    model: &RobotModel,
    ws: &Workspace,
    contacts: &[Contact],
    label: &str,
) -> Option<&'static str> {
    let mut settings = StaticsSettings::new(model);
    let automatic = solve(model, ws, contacts, &settings);
    settings.method = StaticsMethod::Conic;
    let conic = solve(model, ws, contacts, &settings);
    if automatic.solver != "active-set" {
        return Some(automatic.solver);
    }
    assert_eq!(automatic.status, StaticsStatus::Optimal, "{label}");
    assert!(automatic.bounds_active, "{label}");
    assert!(automatic.equilibrium_residual < 1e-9, "{label}");
    check_definition(model, ws, contacts, &settings, &automatic);
    assert_within_cones(contacts, &automatic, settings.friction_coefficient, 1e-6);
    // Some bound really is active: a contact lifted off (exactly zero force) or slides (on its
    // cone surface, to rounding).
    let mu = settings.friction_coefficient;
    assert!(
        automatic.contact_forces_n.iter().any(|f| f.norm() == 0.0
            || (f.xy().norm() - mu * f.z).abs() <= 1e-9 * (1.0 + f.norm())),
        "{label}"
    );
    // An Optimal active-set answer proves feasibility, so Clarabel must find it too.
    assert_eq!(conic.status, StaticsStatus::Optimal, "{label}");
    // Torques within 1e-6 N m, or 1e-6 of the weight-scaled torque norm when that is larger.
    let scale = 1e-6 * conic.objective.sqrt().max(1.0);
    for (j, (a, b)) in automatic
        .joint_torques_nm
        .iter()
        .zip(&conic.joint_torques_nm)
        .enumerate()
    {
        assert!(
            (a - b).abs() < scale,
            "{label} {}: active set {a} vs conic {b}",
            model.joints()[j].name
        );
    }
    assert!(
        (automatic.objective - conic.objective).abs() <= 1e-8 * conic.objective,
        "{label}: objective {} vs {}",
        automatic.objective,
        conic.objective
    );
    // Optimality: the certified optimum is never worse than the interior-point one.
    assert!(
        automatic.objective <= conic.objective * (1.0 + 1e-10),
        "{label}"
    );
    Some("active-set")
}

/// Random face-down poses (as in `optimal_means_balanced`): where the inner toes lift off, the
/// active set and Clarabel agree (where friction binds, Clarabel alone decides).
#[test]
fn active_set_equals_conic_on_random_prone_poses() {
    let model = nao();
    let mut rng = Lcg(20240611);
    let mut used = 0;
    let total = 40;
    for i in 0..total {
        let (base, mut q) = nao_prone(
            rng.uniform(-0.3, 0.6),
            rng.uniform(-1.3, -0.5),
            rng.uniform(0.6, 1.8),
        );
        let noise = rng.uniform(0.0, 0.1);
        for qj in q.iter_mut() {
            *qj += rng.uniform(-noise, noise);
        }
        model.enforce_mimic(&mut q);
        let ws = placements(&model, &base, &q);
        let contacts = prone_contacts(&model, &ws);
        let path = active_set_matches_conic(&model, &ws, &contacts, &format!("prone #{i}"));
        used += usize::from(path == Some("active-set"));
    }
    eprintln!("random prone poses: {used} of {total} on the active-set path");
    // The comparison is the point; the share (about a quarter) is only reported.
    assert!(used > 0, "none of {total} used the active set");
}

/// Real crawl poses from the seed's Table 1 grid (every 23rd point): the active set agrees with
/// Clarabel wherever it certifies the optimum. (About a quarter of the reachable poses do; in
/// most of the others friction binds at a toe or forearm point, which only Clarabel handles.)
#[test]
fn active_set_equals_conic_on_table1_crawl_poses() {
    use crawlgait_core::kinematics::crawl_model::CrawlModel;
    use crawlgait_core::kinematics::crawl_pose::{
        closed_chain_configuration, closed_chain_contacts,
    };
    use crawlgait_core::statics::grid::Grid3;
    let (crawl, _) = CrawlModel::nao().unwrap();
    let grid = Grid3::table1();
    let mut ws = crawl.workspace();
    let mut q = vec![0.0; crawl.robot.nq()];
    let mut points = Vec::new();
    let (mut reachable, mut active_set, mut clarabel) = (0, 0, 0);
    for index in (0..grid.len()).step_by(23) {
        let parameters = grid.point(index);
        if closed_chain_configuration(&crawl, &mut ws, parameters, 0.0, &mut q).is_err() {
            continue;
        }
        center_of_mass(&crawl.robot, &mut ws);
        closed_chain_contacts(&crawl, &ws, &mut points);
        let contacts: Vec<Contact> = points
            .iter()
            .map(|p| Contact {
                name: p.name.clone(),
                body: p.body,
                point: p.world,
                normal: up(),
            })
            .collect();
        reachable += 1;
        match active_set_matches_conic(&crawl.robot, &ws, &contacts, &format!("pose {index}")) {
            Some("active-set") => active_set += 1,
            Some("clarabel") => clarabel += 1,
            _ => {}
        }
    }
    eprintln!(
        "Table 1 sample: {reachable} reachable, {active_set} active set, {clarabel} clarabel"
    );
    assert!(reachable > 100);
    // With sliding contacts in the working set, nearly every pose is certified without Clarabel.
    assert!(
        10 * active_set >= 9 * reachable,
        "{active_set} of {reachable} on the active-set path"
    );
}

/// Warm-started working sets along Table 1 rows (each pose from its predecessor's working set,
/// as the table builder does): every pose agrees with the forced conic solution (same status,
/// torques within 1e-6 of the weight-scaled torque norm, balance below 1e-9, forces in their
/// cones) and with the cold solve (torques within the same tolerance), and the warm start
/// really saves reduced solves.
#[test]
fn warm_started_rows_match_clarabel_and_the_cold_solve() {
    use crawlgait_core::kinematics::crawl_model::CrawlModel;
    use crawlgait_core::kinematics::crawl_pose::{
        closed_chain_configuration, closed_chain_contacts,
    };
    use crawlgait_core::statics::grid::Grid3;
    use crawlgait_core::statics::quasi_static::{
        StaticsScratch, WarmStart, solve_quasi_static_warm,
    };
    let (crawl, _) = CrawlModel::nao().unwrap();
    let grid = Grid3::table1();
    let settings = StaticsSettings::new(&crawl.robot);
    let mut conic_settings = settings.clone();
    conic_settings.method = StaticsMethod::Conic;
    let mut ws = crawl.workspace();
    let mut q = vec![0.0; crawl.robot.nq()];
    let mut points = Vec::new();
    let (mut warm_solves, mut cold_solves, mut compared) = (0, 0, 0);
    // Rows (theta3, theta4) spread over the grid; every pose of each row in order.
    for row in [0, 57, 123, 200, 288, 398] {
        let mut warm = WarmStart::new();
        let n = 8;
        let mut scratch = StaticsScratch::new(&crawl.robot, n);
        let mut sol = StaticsSolution::empty(&crawl.robot, n);
        for index in row * grid.alpha.count..(row + 1) * grid.alpha.count {
            if closed_chain_configuration(&crawl, &mut ws, grid.point(index), 0.0, &mut q).is_err()
            {
                warm.clear();
                continue;
            }
            center_of_mass(&crawl.robot, &mut ws);
            closed_chain_contacts(&crawl, &ws, &mut points);
            let contacts: Vec<Contact> = points
                .iter()
                .map(|p| Contact {
                    name: p.name.clone(),
                    body: p.body,
                    point: p.world,
                    normal: up(),
                })
                .collect();
            solve_quasi_static_warm(
                &crawl.robot,
                &ws,
                &contacts,
                &settings,
                &mut scratch,
                &mut sol,
                &mut warm,
            )
            .unwrap();
            let cold = solve(&crawl.robot, &ws, &contacts, &settings);
            let conic = solve(&crawl.robot, &ws, &contacts, &conic_settings);
            let label = format!("pose {index} ({})", sol.solver);
            assert_eq!(sol.status, conic.status, "{label}");
            assert_eq!(sol.status, cold.status, "{label}");
            if sol.status != StaticsStatus::Optimal {
                continue;
            }
            assert!(sol.equilibrium_residual < 1e-9, "{label}");
            check_definition(&crawl.robot, &ws, &contacts, &settings, &sol);
            assert_within_cones(&contacts, &sol, settings.friction_coefficient, 1e-6);
            let scale = 1e-6 * conic.objective.sqrt().max(1.0);
            for (j, ((a, b), c)) in sol
                .joint_torques_nm
                .iter()
                .zip(&conic.joint_torques_nm)
                .zip(&cold.joint_torques_nm)
                .enumerate()
            {
                let name = &crawl.robot.joints()[j].name;
                assert!(
                    (a - b).abs() < scale,
                    "{label} {name}: warm {a} vs conic {b}"
                );
                assert!(
                    (a - c).abs() < scale,
                    "{label} {name}: warm {a} vs cold {c}"
                );
            }
            assert!(
                sol.objective <= conic.objective * (1.0 + 1e-10),
                "{label}: {} vs {}",
                sol.objective,
                conic.objective
            );
            warm_solves += sol.working_set_solves;
            cold_solves += cold.working_set_solves;
            compared += 1;
        }
    }
    eprintln!("{compared} poses: {warm_solves} reduced solves warm, {cold_solves} cold");
    assert!(compared > 100);
    assert!(warm_solves < cold_solves);
}

/// The table does not depend on the number of threads (rows are warm-started in order, each
/// from a cleared start), bit for bit.
#[test]
fn table_is_independent_of_the_thread_count() {
    use crawlgait_core::kinematics::crawl_model::CrawlModel;
    use crawlgait_core::statics::grid::{Grid3, GridAxis};
    use crawlgait_core::statics::table_builder::build_torque_table;
    let (crawl, _) = CrawlModel::nao().unwrap();
    let step = 2.5f64.to_radians();
    let grid = Grid3::new(
        GridAxis::new("theta3", 5f64.to_radians(), 4.0 * step, 3).unwrap(),
        GridAxis::new("theta4", -20f64.to_radians(), 3.0 * step, 3).unwrap(),
        GridAxis::new("alpha", -90f64.to_radians(), step, 25).unwrap(),
    );
    let settings = StaticsSettings::new(&crawl.robot);
    let build = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| build_torque_table(&crawl, &grid, &settings, &|_| {}).unwrap())
    };
    let (one, two) = (build(1), build(2));
    assert_eq!(one.poses.len(), grid.len());
    for (a, b) in one.poses.iter().zip(&two.poses) {
        assert_eq!(a.status, b.status);
        for (x, y) in a.torques_nm.iter().zip(&b.torques_nm) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        for (x, y) in a.contact_forces_n.iter().zip(&b.contact_forces_n) {
            for (u, v) in x.iter().zip(y) {
                assert_eq!(u.to_bits(), v.to_bits());
            }
        }
    }
}

/// The table builder gives the same torques as the builder of stop 26 (commit d1bca3f, the
/// null-space solve and a solve on the cones after every Newton step), to 1e-9 N m: its table
/// of nine Table 1 rows (theta3 -5, 15, 35 deg x theta4 -30, -10, 10 deg, every alpha; d_e
/// 0.4 m), written by `crawlgait table --elbow-distance 0.4 --theta3 -5:35:20 --theta4
/// -30:10:20 --out tests/data/table-stop26-d0400-rows.bin` at that commit. The rows are those
/// of the whole table bit for bit (each row starts cold). The joint angles are the same bits;
/// the forces may differ along the squeeze of two contacts on one body, which no torque sees.
#[test]
fn the_table_matches_the_stop_26_builder_to_1e_9_n_m() {
    use crawlgait_core::kinematics::crawl_model::CrawlModel;
    use crawlgait_core::statics::table::TorqueTable;
    use crawlgait_core::statics::table_builder::build_torque_table;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/table-stop26-d0400-rows.bin");
    let reference = TorqueTable::load(&path).unwrap();
    assert_eq!(reference.poses.len(), 225);
    let (crawl, _) = CrawlModel::nao().unwrap();
    let crawl = crawl.with_elbow_distance(0.4).unwrap();
    let settings = StaticsSettings::new(&crawl.robot);
    let table = build_torque_table(&crawl, &reference.grid, &settings, &|_| {}).unwrap();
    assert_eq!(table.torque_names, reference.torque_names);
    let mut largest = 0.0f64;
    for (i, (new, old)) in table.poses.iter().zip(&reference.poses).enumerate() {
        assert_eq!(new.status, old.status, "pose {i}");
        for (a, b) in new.angles_rad.iter().zip(&old.angles_rad) {
            assert_eq!(a.to_bits(), b.to_bits(), "pose {i}: angles");
        }
        for (a, b) in new.torques_nm.iter().zip(&old.torques_nm) {
            if a.is_nan() && b.is_nan() {
                continue;
            }
            largest = largest.max((a - b).abs());
        }
    }
    eprintln!("largest torque difference to the stop 26 builder: {largest:.3e} N m");
    assert!(largest <= 1e-9, "{largest:e} N m");
}

/// `build_torque_table_to_binary` writes, as it builds, exactly the binary form of the table it
/// returns, which is the table `build_torque_table` gives; on an error it leaves no file.
#[test]
fn the_table_written_as_built_is_the_table_built() {
    use crawlgait_core::kinematics::crawl_model::CrawlModel;
    use crawlgait_core::statics::grid::{Grid3, GridAxis};
    use crawlgait_core::statics::table_builder::{
        build_torque_table, build_torque_table_to_binary,
    };
    use crawlgait_core::units::deg_to_rad;
    let (crawl, _) = CrawlModel::nao().unwrap();
    let settings = StaticsSettings::new(&crawl.robot);
    let axis = |name, lo: f64, hi: f64, step: f64| {
        GridAxis::from_range(deg_to_rad(lo), deg_to_rad(hi), deg_to_rad(step))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    // Rows of every status: theta4 out to where the chain does not close.
    let grid = Grid3::new(
        axis("theta3", 0.0, 30.0, 7.5),
        axis("theta4", -60.0, 20.0, 10.0),
        axis("alpha", -120.0, -30.0, 7.5),
    );
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("table-as-built");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.bin");
    let streamed = build_torque_table_to_binary(&crawl, &grid, &settings, &|_| {}, &path).unwrap();
    let built = build_torque_table(&crawl, &grid, &settings, &|_| {}).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(
        bytes,
        built.to_binary(),
        "the file is the built table's binary form"
    );
    assert_eq!(bytes, streamed.to_binary());
    let statuses: std::collections::BTreeSet<_> =
        built.poses.iter().map(|p| p.status.as_str()).collect();
    assert!(
        statuses.len() >= 2,
        "poses of more than one status: {statuses:?}"
    );
    // An invalid setting fails before any file exists; so does a missing folder.
    let mut bad = settings.clone();
    bad.friction_coefficient = f64::NAN;
    let fresh = dir.join("u.bin");
    assert!(build_torque_table_to_binary(&crawl, &grid, &bad, &|_| {}, &fresh).is_err());
    let nowhere = dir.join("missing").join("t.bin");
    let message = build_torque_table_to_binary(&crawl, &grid, &settings, &|_| {}, &nowhere)
        .unwrap_err()
        .to_string();
    assert!(message.contains("missing"), "{message}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["t.bin"], "no other file, no temporary file");
}
