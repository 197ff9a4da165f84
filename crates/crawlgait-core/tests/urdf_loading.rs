//! Reading real URDFs (issue #14 items 1-3): every problem at once, inertia tensors as notes
//! with an opt-in repair, collision meshes bounded by primitives, profiles that complete a model
//! (frames and shapes), and the official Nao URDF posed with the Nao profile.

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use approx::assert_relative_eq;
use common::shared_file;
use crawlgait_core::Error;
use crawlgait_core::kinematics::crawl_model::{CrawlModel, ElbowDistance};
use crawlgait_core::kinematics::crawl_pose::closed_chain_pose;
use crawlgait_core::kinematics::profile::RobotProfile;
use crawlgait_core::model::urdf::{
    UrdfOptions, from_urdf_file_with, from_urdf_str, inertia_box, inertia_problem,
    nearest_valid_inertia,
};
use crawlgait_core::model::{Shape, Workspace, nao};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use proptest::prelude::*;

/// A fresh folder for one test's files.
fn temp_folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("crawlgait-urdf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A binary STL of the axis-aligned box [lo, hi] (12 triangles).
fn box_stl(lo: [f32; 3], hi: [f32; 3]) -> Vec<u8> {
    let corner = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    let faces = [
        [0, 1, 3],
        [0, 3, 2],
        [4, 6, 7],
        [4, 7, 5],
        [0, 4, 5],
        [0, 5, 1],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 5, 7],
        [1, 7, 3],
    ];
    let mut bytes = vec![0u8; 80];
    bytes.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for face in faces {
        bytes.extend_from_slice(&[0u8; 12]);
        for i in face {
            for x in corner(i) {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0u8; 2]);
    }
    bytes
}

const INERTIAL: &str = r#"<inertial><origin xyz="0.01 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.025"/></inertial>"#;

fn urdf_with_mesh(filename: &str) -> String {
    format!(
        r#"<robot name="meshy">
  <link name="base">{INERTIAL}
    <visual><geometry><mesh filename="{filename}"/></geometry><material name="m"><texture/></material></visual>
    <collision><origin xyz="0 0 0.5"/><geometry><mesh filename="{filename}" scale="2 1 1"/></geometry></collision>
  </link>
  <gazebo reference="base"><mu1>0.9</mu1></gazebo>
</robot>"#
    )
}

#[test]
fn every_problem_of_a_file_is_reported_at_once() {
    let text = r#"<robot name="r">
  <link name="a"><inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="b"><inertial><mass value="nan"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="nowhere"/><child link="c"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;
    let e = from_urdf_str(text, "many.urdf").unwrap_err();
    let Error::UrdfProblems { problems, .. } = &e else {
        panic!("expected every problem at once, got {e}");
    };
    let all = problems.join("\n");
    for expected in ["link 'a'", "link 'b'", "joint 'j2'", "nowhere"] {
        assert!(all.contains(expected), "{expected} missing from:\n{all}");
    }
    assert!(e.to_string().starts_with("many.urdf: "), "{e}");

    // With the tree intact, the joints' own problems are all found too.
    let text = text
        .replace("nowhere", "a")
        .replace("value=\"-1\"", "value=\"1\"")
        .replace("nan", "1");
    let e = from_urdf_str(&text, "joints.urdf").unwrap_err().to_string();
    assert!(
        e.contains("axis") && e.contains("lower") && e.contains("2 problems"),
        "{e}"
    );
}

#[test]
fn what_a_strict_reader_refuses_is_read_or_left_out_with_a_note() {
    // A <texture/> without a file name (iCub), a Gazebo tag, a vendor element, xacro leftovers.
    let text = r#"<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="x" value="1"/>
  <link name="a">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><box size="1 1 1"/></geometry><material name="m"><texture/></material></visual>
    <collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision>
  </link>
  <sensor name="imu"/>
  <transmission name="t"/>
</robot>"#;
    let model = from_urdf_str(text, "vendor.urdf").unwrap();
    assert_eq!(model.collisions().len(), 1);
    let notes = model.notes().join("\n");
    assert!(
        notes.contains("<sensor>") && notes.contains("xacro:property"),
        "{notes}"
    );
    assert!(
        !notes.contains("transmission"),
        "documented as ignored: {notes}"
    );
    // The embedded Nao reads without a note.
    assert!(nao().notes().is_empty(), "{:?}", nao().notes());
}

#[test]
fn a_collision_mesh_becomes_a_bounding_box_and_a_missing_one_a_note() {
    let dir = temp_folder("mesh");
    let package = dir.join("my_robot_description");
    std::fs::create_dir_all(package.join("meshes")).unwrap();
    std::fs::create_dir_all(package.join("urdf")).unwrap();
    std::fs::write(
        package.join("meshes/base.stl"),
        box_stl([-0.1, -0.05, 0.0], [0.1, 0.05, 0.3]),
    )
    .unwrap();
    for (name, reference) in [
        ("relative.urdf", "../meshes/base.stl"),
        (
            "package.urdf",
            "package://my_robot_description/meshes/base.stl",
        ),
    ] {
        let path = package.join("urdf").join(name);
        std::fs::write(&path, urdf_with_mesh(reference)).unwrap();
        let model = from_urdf_file_with(&path, UrdfOptions::default()).unwrap();
        assert_eq!(model.collisions().len(), 1, "{name}");
        let c = &model.collisions()[0];
        // Scale 2 along x: the box spans x -0.2..0.2, y -0.05..0.05, z 0..0.3, then +0.5 in z.
        let Shape::Box { half_extents } = c.shape else {
            panic!("{name}: expected a box, got {:?}", c.shape);
        };
        let mut sorted = half_extents;
        sorted.sort_by(f64::total_cmp);
        assert_relative_eq!(sorted[0], 0.05, epsilon = 1e-6);
        assert_relative_eq!(sorted[1], 0.15, epsilon = 1e-6);
        assert_relative_eq!(sorted[2], 0.2, epsilon = 1e-6);
        let centre = c.placement.translation.vector;
        assert_relative_eq!(centre, Vector3::new(0.0, 0.0, 0.65), epsilon = 1e-6);
        assert!(
            model.notes().join(" ").contains("1 collision meshes read"),
            "{name}"
        );
    }

    // Not shipped: no shape, one note naming the link and where it looked.
    let path = package.join("urdf/missing.urdf");
    std::fs::write(
        &path,
        urdf_with_mesh("package://my_robot_description/meshes/gone.stl"),
    )
    .unwrap();
    let model = from_urdf_file_with(&path, UrdfOptions::default()).unwrap();
    assert!(model.collisions().is_empty());
    let notes = model.notes().join("\n");
    assert!(
        notes.contains("gone.stl") && notes.contains("base") && notes.contains("[[shapes]]"),
        "{notes}"
    );
    // Offered instead: the box of the link's mass and inertia.
    let options = UrdfOptions {
        shapes_from_inertia: true,
        ..UrdfOptions::default()
    };
    let model = from_urdf_file_with(&path, options).unwrap();
    assert_eq!(model.collisions().len(), 1);
    assert_relative_eq!(
        model.collisions()[0].placement.translation.vector,
        Vector3::new(0.01, 0.0, 0.0),
        epsilon = 1e-12
    );
    // A corrupt mesh is a note too, never a refusal of the robot.
    std::fs::write(package.join("meshes/base.stl"), b"solid x\nfacet oops").unwrap();
    let path = package.join("urdf/relative.urdf");
    let model = from_urdf_file_with(&path, UrdfOptions::default()).unwrap();
    assert!(model.collisions().is_empty());
    assert!(model.notes().join(" ").contains("could not be read"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The inertia of a uniform box of mass `m` and edges `a`, about its centre, in its axes.
fn box_inertia(m: f64, a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(
        m * (a[1] * a[1] + a[2] * a[2]) / 12.0,
        m * (a[0] * a[0] + a[2] * a[2]) / 12.0,
        m * (a[0] * a[0] + a[1] * a[1]) / 12.0,
    )
}

#[test]
fn the_box_from_an_inertia_has_that_inertia() {
    // Hand-solved: edges 0.1, 0.2, 0.3 m, 2 kg.
    let moments = box_inertia(2.0, [0.1, 0.2, 0.3]);
    let rotation = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.1);
    let tensor =
        rotation.matrix() * Matrix3::from_diagonal(&moments) * rotation.matrix().transpose();
    let (placement, shape) = inertia_box(2.0, Vector3::new(0.1, 0.0, -0.2), &tensor).unwrap();
    let Shape::Box { half_extents } = shape else {
        panic!("{shape:?}");
    };
    let edges = half_extents.map(|h| 2.0 * h);
    let back = placement.rotation.matrix()
        * Matrix3::from_diagonal(&box_inertia(2.0, edges))
        * placement.rotation.matrix().transpose();
    assert_relative_eq!(back, tensor, epsilon = 1e-12);
    assert_relative_eq!(placement.translation.vector, Vector3::new(0.1, 0.0, -0.2));
    assert!(inertia_box(0.0, Vector3::zeros(), &tensor).is_none());
}

fn valid(inertia: &Matrix3<f64>) -> bool {
    inertia_problem(inertia).is_none()
}

proptest! {
    #[test]
    fn the_repaired_inertia_is_valid_and_nearest(
        diag in proptest::array::uniform3(-1.0f64..1.0),
        off in proptest::array::uniform3(-0.5f64..0.5),
        probe in proptest::array::uniform3(0.0f64..1.0),
    ) {
        let i = Matrix3::new(
            diag[0], off[0], off[1], off[0], diag[1], off[2], off[1], off[2], diag[2],
        );
        let repaired = nearest_valid_inertia(&i);
        prop_assert!(valid(&repaired), "{repaired}");
        if valid(&i) {
            prop_assert!((repaired - i).norm() <= 1e-9 * i.norm().max(1.0));
        }
        // No valid tensor with the same axes is nearer: a probe of second moments s >= 0.
        let axes = SymmetricEigen::new(i).eigenvectors;
        let s = Vector3::from(probe);
        let moments = Vector3::new(s[1] + s[2], s[0] + s[2], s[0] + s[1]);
        let other = axes * Matrix3::from_diagonal(&moments) * axes.transpose();
        prop_assert!((repaired - i).norm() <= (other - i).norm() + 1e-9);
    }
}

#[test]
fn repair_inertia_replaces_invalid_tensors_and_says_by_how_much() {
    let text = r#"<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
</robot>"#;
    let dir = temp_folder("repair");
    let path = dir.join("r.urdf");
    std::fs::write(&path, text).unwrap();
    let plain = from_urdf_file_with(&path, UrdfOptions::default()).unwrap();
    assert_eq!(plain.inertia_problems().len(), 1);
    let options = UrdfOptions {
        repair_inertia: true,
        ..UrdfOptions::default()
    };
    let repaired = from_urdf_file_with(&path, options).unwrap();
    assert!(repaired.inertia_problems().is_empty());
    repaired
        .require_valid_inertia("the physics simulation")
        .unwrap();
    assert!(valid(&repaired.bodies()[0].inertia));
    let notes = repaired.notes().join(" ");
    assert!(
        notes.contains("link 'a'") && notes.contains("Frobenius change"),
        "{notes}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_nao_profile_fits_the_embedded_nao_without_changing_it() {
    let robot = nao();
    let completed = RobotProfile::nao().complete_model(&robot).unwrap();
    // Every profile frame coincides with the embedded frame of its name; every shape's link
    // has shapes of its own: nothing is added.
    assert!(Arc::ptr_eq(&robot, &completed));
    // A profile frame somewhere else than the robot's frame of that name is refused.
    let mut profile = RobotProfile::nao();
    profile.frames.get_mut("l_toe").unwrap().xyz_m[0] += 0.01;
    let e = profile.complete_model(&robot).unwrap_err().to_string();
    assert!(
        e.contains("frames.l_toe") && e.contains("0.010000 m away"),
        "{e}"
    );
}

#[test]
fn a_robot_without_collision_geometry_is_an_error_that_says_what_to_do() {
    let text = crawlgait_core::model::nao::NAO_URDF
        .split("<collision>")
        .enumerate()
        .map(|(i, part)| {
            if i == 0 {
                part.to_string()
            } else {
                // A "<collision>" in a comment has no closing tag: kept as written.
                part.split_once("</collision>").map_or_else(
                    || format!("<collision>{part}"),
                    |(_, rest)| rest.to_string(),
                )
            }
        })
        .collect::<String>();
    let robot = Arc::new(from_urdf_str(&text, "bare.urdf").unwrap());
    assert!(robot.collisions().is_empty());
    let mut profile = RobotProfile::nao();
    profile.shapes.clear();
    let e = CrawlModel::new(robot.clone(), profile, ElbowDistance::Given(0.4))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no collision geometry") && e.contains("[[shapes]]"),
        "{e}"
    );
    // With the profile's shapes it poses like the embedded Nao.
    let (bare, _) = CrawlModel::new(robot, RobotProfile::nao(), ElbowDistance::Given(0.4)).unwrap();
    let (ours, _) = CrawlModel::new(nao(), RobotProfile::nao(), ElbowDistance::Given(0.4)).unwrap();
    same_poses(&bare, &ours, 1e-12);
}

/// The two models pose the same at a few Table 1 poses: joints, lowest and highest points.
fn same_poses(a: &CrawlModel, b: &CrawlModel, tolerance: f64) {
    for (theta3, theta4, alpha) in [
        (20.0, -7.5, -60.0),
        (0.0, 10.0, -45.0),
        (40.0, -25.0, -85.0),
    ] {
        let p = [theta3, theta4, alpha].map(f64::to_radians);
        let pa = closed_chain_pose(a, &mut Workspace::new(&a.robot), p, 0.0);
        let pb = closed_chain_pose(b, &mut Workspace::new(&b.robot), p, 0.0);
        let (Ok(pa), Ok(pb)) = (pa, pb) else {
            panic!("pose ({theta3}, {theta4}, {alpha}) failed on one model only or both");
        };
        for joint in b.robot.joints() {
            let ia = a.robot.joint_id(&joint.name).unwrap();
            let ib = b.robot.joint_id(&joint.name).unwrap();
            assert_relative_eq!(pa.q[ia], pb.q[ib], epsilon = tolerance);
        }
        assert_relative_eq!(pa.lowest_point, pb.lowest_point, epsilon = tolerance);
        assert_relative_eq!(pa.highest_point, pb.highest_point, epsilon = tolerance);
    }
}

#[test]
fn the_official_nao_urdf_poses_with_the_nao_profile_as_shipped() {
    let Some(path) = shared_file("robots/nao/nao-h25-v50.urdf") else {
        return;
    };
    let official = Arc::new(from_urdf_file_with(Path::new(&path), UrdfOptions::default()).unwrap());
    // Its meshes are not shipped: one note, no shapes but the FSR boxes.
    assert!(
        official
            .notes()
            .join(" ")
            .contains("collision meshes were not found")
    );
    let (theirs, _) =
        CrawlModel::new(official, RobotProfile::nao(), ElbowDistance::Given(0.41)).unwrap();
    let (ours, _) =
        CrawlModel::new(nao(), RobotProfile::nao(), ElbowDistance::Given(0.41)).unwrap();
    assert_eq!(
        theirs.robot.collisions().len(),
        ours.robot.collisions().len()
    );
    // The official file keeps its finger links (2e-6 kg each): the same poses to 1e-9.
    same_poses(&theirs, &ours, 1e-9);
}

/// Whether `p` (body frame) lies inside `shape` placed at `placement` (body frame).
fn inside(shape: Shape, placement: &nalgebra::IsometryMatrix3<f64>, p: &Vector3<f64>) -> bool {
    let local = placement.inverse_transform_vector(&(p - placement.translation.vector));
    let tol = 1e-9;
    match shape {
        Shape::Box { half_extents: h } => (0..3).all(|i| local[i].abs() <= h[i] + tol),
        Shape::Sphere { radius } => local.norm() <= radius + tol,
        Shape::Cylinder { radius, length } => {
            local.xy().norm() <= radius + tol && local.z.abs() <= length / 2.0 + tol
        }
    }
}

/// The humanoids of PyPI's example-robot-data (6.0.0), unmodified: each loads, every collision
/// mesh is found and read, and the bounding shapes sit where the bodies are: the centre of mass
/// of most massive bodies lies inside their shapes (a mesh placed wrongly, or in the wrong
/// units, puts it outside). `.ci/run` fetches the package; without it the test says so.
#[test]
fn the_humanoids_of_example_robot_data_load_with_their_meshes() {
    let Some(root) = std::env::var_os("CRAWLGAIT_EXAMPLE_ROBOT_DATA").map(PathBuf::from) else {
        eprintln!(
            "note: CRAWLGAIT_EXAMPLE_ROBOT_DATA is not set; skipping the third-party humanoids \
             (.ci/run fetches them)"
        );
        return;
    };
    use crawlgait_core::model::mesh::UpAxisHandling;
    // (file, collision meshes, COLLADA up axis, least share of massive bodies whose centre of
    // mass is inside their shapes)
    let robots = [
        (
            "robots/talos_data/robots/talos_reduced.urdf",
            47,
            UpAxisHandling::Ignore,
            0.9,
        ),
        (
            "robots/romeo_description/urdf/romeo.urdf",
            44,
            UpAxisHandling::Ignore,
            0.8,
        ),
        (
            "robots/icub_description/robots/icub.urdf",
            28,
            UpAxisHandling::ConvertToZUp,
            0.6,
        ),
        (
            "robots/g1_description/urdf/g1_29dof_rev_1_0.urdf",
            24,
            UpAxisHandling::Ignore,
            0.6,
        ),
    ];
    for (file, meshes, up_axis, least_share) in robots {
        let path = root.join(file);
        assert!(
            path.is_file(),
            "{path:?} is missing from CRAWLGAIT_EXAMPLE_ROBOT_DATA"
        );
        let options = UrdfOptions {
            collada_up_axis: up_axis,
            ..UrdfOptions::default()
        };
        let model = from_urdf_file_with(&path, options).unwrap();
        let notes = model.notes().join("\n");
        assert!(
            notes.contains(&format!("{meshes} collision meshes read")),
            "{file}: {notes}"
        );
        assert!(
            !notes.contains("not found") && !notes.contains("could not"),
            "{file}: {notes}"
        );
        let massive: Vec<usize> = (0..model.bodies().len())
            .filter(|&b| model.bodies()[b].mass > 0.05)
            .filter(|&b| model.collisions().iter().any(|c| c.body == b))
            .collect();
        let inside_count = massive
            .iter()
            .filter(|&&b| {
                let com = model.bodies()[b].center_of_mass;
                model
                    .collisions()
                    .iter()
                    .filter(|c| c.body == b)
                    .any(|c| inside(c.shape, &c.placement, &com))
            })
            .count();
        let share = inside_count as f64 / massive.len() as f64;
        eprintln!(
            "{file}: centre of mass inside the shapes for {inside_count} of {} bodies",
            massive.len()
        );
        assert!(
            share >= least_share,
            "{file}: only {inside_count} of {}",
            massive.len()
        );
    }
}
