//! The mesh readers and the fitting, tested.

use super::fit::*;
use super::*;
use nalgebra::{Rotation3, Unit, Vector2};
use proptest::prelude::*;

type V = Vector3<f64>;

fn cube_triangles() -> Vec<[V; 3]> {
    let c = |x: f64, y: f64, z: f64| V::new(x, y, z);
    let quads = [
        [c(0., 0., 0.), c(0., 1., 0.), c(1., 1., 0.), c(1., 0., 0.)],
        [c(0., 0., 1.), c(1., 0., 1.), c(1., 1., 1.), c(0., 1., 1.)],
        [c(0., 0., 0.), c(1., 0., 0.), c(1., 0., 1.), c(0., 0., 1.)],
        [c(0., 1., 0.), c(0., 1., 1.), c(1., 1., 1.), c(1., 1., 0.)],
        [c(0., 0., 0.), c(0., 0., 1.), c(0., 1., 1.), c(0., 1., 0.)],
        [c(1., 0., 0.), c(1., 1., 0.), c(1., 1., 1.), c(1., 0., 1.)],
    ];
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

fn binary_stl(header: &[u8], triangles: &[[V; 3]]) -> Vec<u8> {
    let mut bytes = vec![b' '; 80];
    bytes[..header.len()].copy_from_slice(header);
    bytes.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        bytes.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v.iter() {
                bytes.extend_from_slice(&(*c as f32).to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0u8; 2]);
    }
    bytes
}

fn flat(triangles: &[[V; 3]]) -> Vec<V> {
    triangles.iter().flatten().copied().collect()
}

fn assert_close(a: &[V], b: &[V], tol: f64) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (p, q) in a.iter().zip(b) {
        assert!((p - q).norm() <= tol, "{p:?} vs {q:?}");
    }
}

#[test]
fn binary_stl_cube_parses_to_exact_vertices() {
    let triangles = cube_triangles();
    let bytes = binary_stl(b"cube made in a test", &triangles);
    let got = parse_mesh_vertices(&bytes, "stl", "cube.stl").unwrap();
    assert_eq!(got, flat(&triangles));
}

#[test]
fn binary_stl_whose_header_starts_with_solid_is_read_as_binary() {
    let triangles = cube_triangles();
    let bytes = binary_stl(b"solid cube exported by a CAD tool", &triangles);
    let got = parse_mesh_vertices(&bytes, ".STL", "cube.STL").unwrap();
    assert_eq!(got, flat(&triangles));
}

#[test]
fn ascii_stl_cube_parses_to_exact_vertices() {
    let triangles = cube_triangles();
    let mut text = String::from("solid cube\r\n");
    for t in &triangles {
        text.push_str("  facet normal 0 0 0\r\n    outer loop\r\n");
        for v in t {
            text.push_str(&format!("\tvertex {} {} {}\r\n", v.x, v.y, v.z));
        }
        text.push_str("    endloop\r\n  endfacet\r\n");
    }
    text.push_str("endsolid cube\r\n");
    let got = parse_mesh_vertices(text.as_bytes(), "Stl", "cube.stl").unwrap();
    assert_eq!(got, flat(&triangles));
}

#[test]
fn truncated_binary_stl_is_refused_with_counts() {
    let mut bytes = binary_stl(b"part", &cube_triangles()[..3]);
    bytes[80..84].copy_from_slice(&1200u32.to_le_bytes());
    let err = parse_mesh_vertices(&bytes, "stl", "part.stl").unwrap_err();
    assert_eq!(err.path, "part.stl");
    assert!(
        err.message.contains("1200 triangles") && err.message.contains("room for 3"),
        "{err}"
    );
    // Same with a "solid" header: neither ASCII nor binary.
    bytes[..5].copy_from_slice(b"solid");
    let err = parse_mesh_vertices(&bytes, "stl", "part.stl").unwrap_err();
    assert!(err.message.contains("1200 triangles"), "{err}");
}

#[test]
fn short_or_empty_stl_is_refused() {
    let err = parse_mesh_vertices(b"abc", "stl", "x.stl").unwrap_err();
    assert!(err.message.contains("too short"), "{err}");
    let err = parse_mesh_vertices(b"solid empty\nendsolid empty\n", "stl", "x.stl").unwrap_err();
    assert!(err.message.contains("no vertices"), "{err}");
    let err = parse_mesh_vertices(b"solid s\nvertex 1 2 oops\n", "stl", "x.stl").unwrap_err();
    assert!(
        err.message.contains("line 2") && err.message.contains("oops"),
        "{err}"
    );
}

#[test]
fn obj_reads_v_lines_only() {
    let text = "# a comment\r\nmtllib x.mtl\r\nv 1 2 3\r\nv\t-1.5\t0.25  4e-1 1.0 # w and comment\r\n\
                vn 0 0 1\r\nvt 0.5 0.5\r\nf 1 2 3\r\n  v 7 8 9 0.1 0.2 0.3\r\n#v 100 100 100\r\n";
    let got = parse_mesh_vertices(text.as_bytes(), "OBJ", "m.obj").unwrap();
    assert_eq!(
        got,
        vec![
            V::new(1., 2., 3.),
            V::new(-1.5, 0.25, 0.4),
            V::new(7., 8., 9.)
        ]
    );
    let err = parse_mesh_vertices(b"v 1 2 3\nv 1 2\n", "obj", "m.obj").unwrap_err();
    assert!(err.message.contains("OBJ line 2"), "{err}");
    let err = parse_mesh_vertices(b"vn 1 2 3\n", "obj", "m.obj").unwrap_err();
    assert!(err.message.contains("no vertices"), "{err}");
}

#[test]
fn unknown_extension_names_the_supported_ones() {
    let err = parse_mesh_vertices(b"", "ply", "m.ply").unwrap_err();
    assert!(err.message.contains(".stl, .obj, .dae"), "{err}");
    let err = read_mesh_vertices(Path::new("/nonexistent/m.3ds")).unwrap_err();
    assert!(err.message.contains(".stl, .obj, .dae"), "{err}");
    let err = read_mesh_vertices(Path::new("/nonexistent/m.stl")).unwrap_err();
    assert!(err.message.contains("cannot read"), "{err}");
    assert_eq!(format!("{err}"), format!("{}: {}", err.path, err.message));
}

/// A COLLADA document with one triangle geometry (vertices (1,0,0),
/// (0,2,0), (0,0,3)) instanced by a node with the given transforms.
fn collada(asset: &str, node_transforms: &str, count: &str) -> String {
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>{asset}</asset>
  <library_geometries>
<geometry id="tri" name="tri">
  <mesh>
    <source id="tri-pos">
      <float_array id="tri-pos-array" count="{count}">1 0 0  0 2 0
        0 0 3</float_array>
      <technique_common>
        <accessor source="#tri-pos-array" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor>
      </technique_common>
    </source>
    <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
  </mesh>
</geometry>
  </library_geometries>
  <library_visual_scenes>
<visual_scene id="other"/>
<visual_scene id="main">
  <node id="n1">{node_transforms}<instance_geometry url="#tri"/></node>
</visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#main"/></scene>
</COLLADA>"##
    )
}

const MM_Z: &str = r#"<unit meter="0.001" name="millimetre"/><up_axis>Z_UP</up_axis>"#;
const MM_Y: &str = r#"<unit meter="0.001" name="millimetre"/><up_axis>Y_UP</up_axis>"#;
const MOVE: &str = "<translate sid=\"t\">10 20 30</translate><rotate>0 0 1 90</rotate>";

/// Hand-computed: s * (T + Rz(90°) p) with T = (10,20,30), s = 0.001.
fn moved_expected() -> Vec<V> {
    vec![
        V::new(0.010, 0.021, 0.030),
        V::new(0.008, 0.020, 0.030),
        V::new(0.010, 0.020, 0.033),
    ]
}

#[test]
fn collada_unit_translate_rotate_z_up() {
    let doc = collada(MM_Z, MOVE, "9");
    for up in [UpAxisHandling::Ignore, UpAxisHandling::ConvertToZUp] {
        let got = parse_mesh_vertices_with(doc.as_bytes(), "dae", "t.dae", up).unwrap();
        assert_close(&got, &moved_expected(), 1e-15);
    }
}

#[test]
fn collada_y_up_is_ignored_by_default_and_rotated_on_request() {
    let doc = collada(MM_Y, MOVE, "9");
    let got = parse_mesh_vertices(doc.as_bytes(), "DAE", "t.dae").unwrap();
    assert_close(&got, &moved_expected(), 1e-15);
    let got =
        parse_mesh_vertices_with(doc.as_bytes(), "dae", "t.dae", UpAxisHandling::ConvertToZUp)
            .unwrap();
    // Y_UP to Z_UP: (x, y, z) -> (x, -z, y).
    let expected: Vec<V> = moved_expected()
        .iter()
        .map(|p| V::new(p.x, -p.z, p.y))
        .collect();
    assert_close(&got, &expected, 1e-15);
    // No <up_axis> means Y_UP; no <unit> means metres.
    let doc = collada("", "", "9");
    let got =
        parse_mesh_vertices_with(doc.as_bytes(), "dae", "t.dae", UpAxisHandling::ConvertToZUp)
            .unwrap();
    assert_close(
        &got,
        &[V::new(1., 0., 0.), V::new(0., 0., 2.), V::new(0., -3., 0.)],
        1e-15,
    );
}

#[test]
fn collada_x_up_to_z_up() {
    let doc = collada("<up_axis>X_UP</up_axis>", "", "9");
    let got =
        parse_mesh_vertices_with(doc.as_bytes(), "dae", "t.dae", UpAxisHandling::ConvertToZUp)
            .unwrap();
    // (x, y, z) -> (-y, -z, x)
    assert_close(
        &got,
        &[V::new(0., 0., 1.), V::new(-2., 0., 0.), V::new(0., -3., 0.)],
        1e-15,
    );
}

#[test]
fn collada_matrix_scale_nesting_and_instance_node() {
    let doc = r##"<COLLADA version="1.5.0" xmlns="http://www.collada.org/2008/03/COLLADASchema">
  <library_geometries><geometry id="g"><mesh>
<source id="s"><float_array id="a" count="8">9 1 2 3 9 4 5 6</float_array>
  <technique_common><accessor source="#a" count="2" stride="4" offset="1">
    <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/><param type="float"/>
  </accessor></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#s"/></vertices>
  </mesh></geometry></library_geometries>
  <library_nodes><node id="lib"><scale>2 2 2</scale><instance_geometry url="#g"/></node></library_nodes>
  <library_visual_scenes><visual_scene id="vs">
<node id="outer">
  <matrix>1 0 0 100  0 1 0 0  0 0 1 0  0 0 0 1</matrix>
  <node id="inner"><rotate>1 0 0 180</rotate><instance_node url="#lib"/></node>
</node>
  </visual_scene></library_visual_scenes>
</COLLADA>"##;
    // Accessor (offset 1, stride 4): (1,2,3) and (4,5,6).
    // p -> T(100,0,0) Rx(180) S(2) p.
    let got = parse_mesh_vertices(doc.as_bytes(), "dae", "t.dae").unwrap();
    assert_close(
        &got,
        &[V::new(102., -4., -6.), V::new(108., -10., -12.)],
        1e-12,
    );
}

#[test]
fn collada_without_scene_falls_back_to_all_geometries() {
    let doc = collada(MM_Z, MOVE, "9");
    let start = doc.find("<library_visual_scenes>").unwrap();
    let end = doc.find("</scene>").unwrap() + "</scene>".len();
    let bare = format!("{}{}", &doc[..start], &doc[end..]);
    let got = parse_mesh_vertices(bare.as_bytes(), "dae", "t.dae").unwrap();
    assert_close(
        &got,
        &[
            V::new(0.001, 0., 0.),
            V::new(0., 0.002, 0.),
            V::new(0., 0., 0.003),
        ],
        1e-15,
    );
}

#[test]
fn collada_float_array_count_mismatch_is_refused() {
    let doc = collada(MM_Z, "", "10");
    let err = parse_mesh_vertices(doc.as_bytes(), "dae", "bad.dae").unwrap_err();
    assert!(
        err.message
            .contains("<float_array id=\"tri-pos-array\"> count 10 but 9 numbers"),
        "{err}"
    );
}

#[test]
fn collada_errors_name_the_problem() {
    let short = collada("", "", "9").replace("count=\"3\" stride", "count=\"4\" stride");
    let err = parse_mesh_vertices(short.as_bytes(), "dae", "t.dae").unwrap_err();
    assert!(err.message.contains("needs 12 numbers"), "{err}");
    let dangling = collada("", "", "9").replace("url=\"#tri\"", "url=\"#nope\"");
    let err = parse_mesh_vertices(dangling.as_bytes(), "dae", "t.dae").unwrap_err();
    assert!(err.message.contains("#nope"), "{err}");
    let bad_unit = collada("<unit meter=\"-1\"/>", "", "9");
    let err = parse_mesh_vertices(bad_unit.as_bytes(), "dae", "t.dae").unwrap_err();
    assert!(err.message.contains("unit meter"), "{err}");
    let bad_rotate = collada("", "<rotate>0 0 1</rotate>", "9");
    let err = parse_mesh_vertices(bad_rotate.as_bytes(), "dae", "t.dae").unwrap_err();
    assert!(err.message.contains("expected 4"), "{err}");
    let err = parse_mesh_vertices(b"<COLLADA><asset>", "dae", "t.dae").unwrap_err();
    assert!(err.message.contains("XML"), "{err}");
    let err = parse_mesh_vertices(b"<model/>", "dae", "t.dae").unwrap_err();
    assert!(err.message.contains("not <COLLADA>"), "{err}");
    let cycle = r##"<COLLADA><library_nodes><node id="a"><instance_node url="#a"/></node></library_nodes>
        <library_visual_scenes><visual_scene id="s"><node><instance_node url="#a"/></node></visual_scene></library_visual_scenes></COLLADA>"##;
    let err = parse_mesh_vertices(cycle.as_bytes(), "dae", "t.dae").unwrap_err();
    assert!(err.message.contains("cycle"), "{err}");
}

#[test]
fn fit_rejects_empty_and_non_finite() {
    assert_eq!(fit_bounding_shape(&[]), None);
    assert_eq!(fit_bounding_shape(&[V::new(0., f64::NAN, 0.)]), None);
    assert_eq!(
        fit_bounding_shape(&[V::zeros(), V::new(f64::INFINITY, 0., 0.)]),
        None
    );
}

#[test]
fn fit_degenerate_sets_give_zero_volume_boxes() {
    let one = [V::new(1., 2., 3.)];
    match fit_bounding_shape(&one).unwrap() {
        FittedShape::Box { center, size, .. } => {
            assert_eq!(center, one[0]);
            assert_eq!(size, V::zeros());
        }
        other => panic!("{other:?}"),
    }
    let repeated = [V::new(1., 2., 3.); 5];
    assert_eq!(
        fit_bounding_shape(&repeated).unwrap().volume().to_bits(),
        0.0f64.to_bits()
    );
    let line: Vec<V> = (0..10).map(|i| V::new(1., 2., 3.) * f64::from(i)).collect();
    let plane: Vec<V> = (0..30)
        .map(|i| V::new(f64::from(i % 7), f64::from(i / 7), 0.5 * f64::from(i % 7)))
        .collect();
    for set in [&line, &plane] {
        let shape = fit_bounding_shape(set).unwrap();
        assert!(matches!(shape, FittedShape::Box { .. }), "{shape:?}");
        assert!(shape.volume().abs() < 1e-12, "{shape:?}");
        assert!(set.iter().all(|p| shape.contains(p, 1e-9)));
    }
}

fn rotation_from(axis: [f64; 3], angle: f64) -> Rotation3<f64> {
    match Unit::try_new(V::new(axis[0], axis[1], axis[2]), 1e-3) {
        Some(a) => Rotation3::from_axis_angle(&a, angle),
        None => Rotation3::identity(),
    }
}

fn aabb_volume(points: &[V]) -> f64 {
    let lo = points
        .iter()
        .fold(V::repeat(f64::INFINITY), |a, p| a.inf(p));
    let hi = points
        .iter()
        .fold(V::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
    let s = hi - lo;
    s.x * s.y * s.z
}

#[test]
fn rotated_slender_box_is_fitted_tightly() {
    let dims = V::new(2.0, 0.3, 0.1);
    let rotation = rotation_from([0.3, -0.5, 0.8], 0.7);
    let offset = V::new(0.5, -1.0, 2.0);
    let mut points = Vec::new();
    for i in 0..=20 {
        for j in 0..=6 {
            for k in 0..=4 {
                let u = V::new(f64::from(i) / 20.0, f64::from(j) / 6.0, f64::from(k) / 4.0);
                let local = (u - V::repeat(0.5)).component_mul(&dims);
                points.push(rotation * local + offset);
            }
        }
    }
    let shape = fit_bounding_shape(&points).unwrap();
    let truth = dims.x * dims.y * dims.z;
    assert!(
        (shape.volume() - truth).abs() <= 0.02 * truth,
        "{} vs {truth}: {shape:?}",
        shape.volume()
    );
    assert!(points.iter().all(|p| shape.contains(p, 1e-9)));
    assert_eq!(fit_bounding_shape(&points), Some(shape));
}

#[test]
fn points_on_a_cylinder_get_that_cylinder() {
    let (radius, length) = (0.04, 0.3);
    let rotation = rotation_from([1.0, 2.0, -0.5], 1.1);
    let offset = V::new(-0.2, 0.1, 0.7);
    let mut points = Vec::new();
    for i in 0..72 {
        let angle = f64::from(i) * std::f64::consts::TAU / 72.0;
        for k in 0..=10 {
            let z = (f64::from(k) / 10.0 - 0.5) * length;
            let local = V::new(radius * angle.cos(), radius * angle.sin(), z);
            points.push(rotation * local + offset);
        }
    }
    let shape = fit_bounding_shape(&points).unwrap();
    match shape.clone() {
        FittedShape::Cylinder {
            center,
            rotation: r,
            radius: fr,
            length: fl,
        } => {
            assert!((fr - radius).abs() < 1e-3 * radius, "radius {fr}");
            assert!((fl - length).abs() < 1e-3 * length, "length {fl}");
            assert!((center - offset).norm() < 1e-9, "{center:?}");
            let axis = r * V::z();
            assert!((axis.dot(&(rotation * V::z())).abs() - 1.0).abs() < 1e-9);
            assert!(points.iter().all(|p| shape.contains(p, 1e-9)));
        }
        other => panic!("expected a cylinder, got {other:?}"),
    }
}

#[test]
fn enclosing_circle_is_minimal_on_known_sets() {
    // Square corners plus interior points: circle through the corners.
    let pts: Vec<Vector2<f64>> = [(0., 0.), (2., 0.), (2., 2.), (0., 2.), (1., 1.), (0.5, 1.5)]
        .iter()
        .map(|&(x, y)| Vector2::new(x, y))
        .collect();
    let c = enclosing_circle_centre(&pts).unwrap();
    assert!((c - Vector2::new(1., 1.)).norm() < 1e-12);
    // Obtuse triangle: the diameter of the longest side.
    let pts = [
        Vector2::new(0., 0.),
        Vector2::new(4., 0.),
        Vector2::new(2., 0.5),
    ];
    let c = enclosing_circle_centre(&pts).unwrap();
    assert!((c - Vector2::new(2., 0.)).norm() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn fitted_shape_contains_all_points_and_beats_the_aabb(
        dims in prop::array::uniform3(0.01f64..10.0),
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in 0.0f64..std::f64::consts::PI,
        offset in prop::array::uniform3(-100.0f64..100.0),
        units in prop::collection::vec(prop::array::uniform3(-0.5f64..0.5), 1..200),
    ) {
        let rotation = rotation_from(axis, angle);
        let offset = V::new(offset[0], offset[1], offset[2]);
        let points: Vec<V> = units
            .iter()
            .map(|u| rotation * V::new(u[0] * dims[0], u[1] * dims[1], u[2] * dims[2]) + offset)
            .collect();
        let shape = fit_bounding_shape(&points).unwrap();
        let scale = points.iter().map(|p| p.amax()).fold(1.0, f64::max);
        for p in &points {
            prop_assert!(shape.contains(p, 1e-9 * scale), "{:?} outside {:?}", p, shape);
        }
        let aabb = aabb_volume(&points);
        prop_assert!(shape.volume() <= aabb * (1.0 + 1e-9) + 1e-300,
            "{} > {}", shape.volume(), aabb);
    }

    #[test]
    fn parsers_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400),
                           ext in prop::sample::select(vec!["stl", "obj", "dae"])) {
        let _ = parse_mesh_vertices(&bytes, ext, "fuzz");
    }

    #[test]
    fn collada_mutations_never_panic(cut in 0usize..3000, at in 0usize..3000, byte in any::<u8>()) {
        let mut bytes = collada(MM_Y, MOVE, "9").into_bytes();
        if let Some(b) = bytes.get_mut(at) {
            *b = byte;
        }
        bytes.truncate(cut);
        let _ = parse_mesh_vertices(&bytes, "dae", "fuzz.dae");
    }

    #[test]
    fn binary_stl_length_rule(n in 0u32..20, extra in 0usize..60) {
        let triangles: Vec<[V; 3]> = cube_triangles().into_iter().cycle().take(n as usize).collect();
        let mut bytes = binary_stl(b"solid-looking header", &triangles);
        bytes.extend(std::iter::repeat_n(0u8, extra));
        let got = parse_mesh_vertices(&bytes, "stl", "p.stl");
        // A "solid" header with trailing bytes is not valid ASCII, so it
        // is read as binary too.
        if n > 0 {
            prop_assert_eq!(got.unwrap(), flat(&triangles));
        } else {
            prop_assert!(got.is_err());
        }
    }
}
