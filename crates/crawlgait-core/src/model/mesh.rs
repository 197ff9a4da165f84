//! Mesh vertex readers (STL, OBJ, COLLADA) and bounding-shape fitting.
//!
//! This module turns a robot link's mesh file into a cloud of vertex
//! positions and fits a small primitive (box or cylinder) that contains all of
//! them. It only needs vertex positions: faces, normals, materials and
//! textures are not read.
//!
//! # Formats read
//!
//! * **STL**, binary and ASCII, following the StereoLithography format as
//!   published by 3D Systems (1989) and documented widely since. Binary: an
//!   80-byte header, a little-endian `u32` triangle count, then 50 bytes per
//!   triangle (normal and three vertices as `f32`, then a `u16` attribute).
//!   ASCII: `solid name`, `facet normal ...`, `outer loop`, three
//!   `vertex x y z` lines, `endloop`, `endfacet`, ..., `endsolid`. Many binary
//!   exporters start the header with the word `solid`, so a file is read as
//!   binary whenever `84 + 50 * count` equals its length, and as ASCII
//!   otherwise if it starts with `solid`. A binary file without a `solid`
//!   header may carry trailing bytes after its triangles (they are ignored).
//!   Every vertex of every triangle is returned, so shared
//!   corners appear several times.
//! * **Wavefront OBJ**: the `v x y z [w]` statements of the OBJ format
//!   (Wavefront Technologies, "Object Files (.obj)", Advanced Visualizer
//!   manual). `w` and any further numbers (vertex colours) are ignored, as are
//!   all other statements (`vn`, `vt`, `f`, `g`, `usemtl`, ...), comments
//!   after `#`, CRLF line ends and tabs.
//! * **COLLADA** (`.dae`), versions 1.4.x and 1.5, following the Khronos
//!   COLLADA 1.4.1 and 1.5.0 specifications:
//!   - `<asset><unit meter="..."/>` scales every position (default 1), and
//!     `<asset><up_axis>` is `X_UP`, `Y_UP` or `Z_UP` (default `Y_UP`); see
//!     [`UpAxisHandling`] for what is done with it. Only the document-level
//!     `<asset>` is read.
//!   - Each `<geometry>`'s `<mesh>` gives its positions through
//!     `<vertices><input semantic="POSITION" source="#id"/>`, naming a
//!     `<source>` whose `<float_array>` is read through its
//!     `<technique_common><accessor count stride offset>` (named `<param>`s
//!     select the components; unnamed ones are skipped, as the spec says).
//!     All positions of the source are returned, whether or not a primitive
//!     uses them.
//!   - The `<visual_scene>` named by `<scene><instance_visual_scene url>`
//!     (else the first one) is walked: `<node>` elements nest, and their
//!     `<matrix>` (16 numbers, row-major), `<translate>`, `<rotate>` (axis and
//!     angle in degrees) and `<scale>` children are composed in document
//!     order. Every `<instance_geometry url="#id">` emits that geometry's
//!     positions through the accumulated node transform, and
//!     `<instance_node url="#id">` instantiates a node from `<library_nodes>`
//!     (or anywhere in the document) under the current transform.
//!     `<lookat>` and `<skew>` are refused; `<instance_controller>` (skinned
//!     meshes), cameras and lights are ignored.
//!   - If the document has no visual scene, or its scene instantiates no
//!     geometry at all, every geometry's positions are returned without node
//!     transforms (unit scale and up-axis handling still apply).
//!
//! # Conventions
//!
//! Positions are returned in the mesh file's own frame. STL and OBJ carry no
//! unit: their numbers are returned as they are (URDF and ROS REP 103 expect
//! metres). COLLADA positions are converted to metres with `<unit meter>`, as
//! rviz's mesh loader and Gazebo do. The file's up axis is **ignored** by
//! default ([`UpAxisHandling::Ignore`]), which is what the consumers of URDF
//! meshes do:
//!
//! * rviz's `mesh_loader.cpp` builds meshes from assimp's node tree but skips
//!   the root node's transformation ("don't convert to y-up orientation"),
//!   which is where assimp's COLLADA importer puts its up-axis conversion;
//!   it re-reads `<unit meter>` itself (ros-visualization/rviz issue #1045
//!   discusses exactly this).
//! * hpp-fcl/coal (used by Pinocchio) loads meshes through assimp and skips
//!   the root node's transformation the same way; MoveIt's geometric_shapes
//!   was changed to match rviz (moveit/geometric_shapes pull request #52);
//!   Gazebo classic's COLLADA loader does not read `<up_axis>`
//!   (gazebo-classic issue #1305). Robot packages fixed their files for
//!   tools that do honour it (e.g. Kinovarobotics/kinova-ros #49,
//!   pal-robotics/reemc_robot #7) rather than their URDF origins, a sign
//!   that those origins are written against the raw coordinates.
//!
//! Node transforms inside the file are applied (rviz and hpp-fcl keep every
//! node transform below the root). Since assimp stores the unit scale in the
//! same root transform that rviz and hpp-fcl drop, hpp-fcl effectively
//! ignores `<unit>` too, while rviz re-applies it; this module follows rviz.
//!
//! This was checked against the robots of example-robot-data, placing each
//! link's collision meshes with the URDF `<origin>` and `scale` and asking
//! whether the link's centre of mass lies inside their axis-aligned box.
//! `Y_UP` files, up axis ignored vs rotated to Z-up: TIAGo 29/30 vs 25/30
//! links, hextilt 7/7 vs 5/7, borinot 2/3 vs 1/3. `Z_UP` files (ignoring and
//! rotating to Z-up agree), ignored vs converted to Y-up as plain assimp
//! does: Romeo 18/20 vs 13/20, Kinova 11/11 vs 4/11, HyQ 9/9 vs 5/9. The
//! exception is iCub (all `Y_UP`): 9/28 ignored vs 18/28 rotated. Its meshes
//! were evidently made for a loader that honours `<up_axis>` (such as
//! OpenSceneGraph's), and up-axis-ignoring viewers are known to show that
//! model wrongly (Gepetto/example-robot-data issue #105). Use
//! [`UpAxisHandling::ConvertToZUp`] for such files.
//!
//! # Fitting
//!
//! [`fit_bounding_shape`] compares the axis-aligned box, the box aligned with
//! the principal axes of the points' covariance, and cylinders around each of
//! those axes (each centred on the smallest enclosing circle of the points
//! projected across the axis), and returns the one of least volume.
//! Everything is deterministic: the same input gives the same bits.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use nalgebra::{Matrix3, Matrix4, Rotation3, SymmetricEigen, Unit, Vector2, Vector3, Vector4};
use xml::reader::{ParserConfig, XmlEvent};

/// The mesh formats understood, for messages.
const SUPPORTED: &str = ".stl, .obj, .dae";

/// Deepest XML element nesting accepted in a COLLADA file.
const MAX_XML_DEPTH: usize = 512;

/// Deepest COLLADA `<node>` / `<instance_node>` nesting followed.
const MAX_NODE_DEPTH: usize = 128;

/// Most vertices one file may produce (guards against instancing blow-ups).
const MAX_VERTICES: usize = 50_000_000;

/// A mesh file could not be read: which file, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshError {
    /// The file, as given by the caller.
    pub path: String,
    /// What is wrong, and where in the file.
    pub message: String,
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

impl std::error::Error for MeshError {}

/// What to do with a COLLADA file's `<up_axis>`.
///
/// STL and OBJ files have no up axis; this only affects COLLADA.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpAxisHandling {
    /// Keep the coordinates as written, whatever `<up_axis>` says. This is
    /// what rviz, hpp-fcl/Pinocchio (through assimp, dropping its root
    /// transform), MoveIt and Gazebo do, so a URDF `<origin>` places the mesh
    /// correctly only under this convention. The default.
    #[default]
    Ignore,
    /// Rotate the coordinates so that the declared up axis becomes +Z (as the
    /// COLLADA spec's axis table implies: `Y_UP` maps `(x, y, z)` to
    /// `(x, -z, y)`, `X_UP` maps it to `(-y, -z, x)`, `Z_UP` is unchanged).
    /// Not what URDF consumers do; offered for files known to need it, such
    /// as the iCub meshes of example-robot-data (see the module
    /// documentation).
    ConvertToZUp,
}

/// Reads the vertex positions of an STL, OBJ or COLLADA file, chosen by the
/// file's extension (`.stl`, `.obj`, `.dae`, in any letter case).
///
/// COLLADA files are read with [`UpAxisHandling::Ignore`], the convention of
/// URDF consumers (see the module documentation). Fails if the file cannot be
/// read, is malformed, or has no vertex.
pub fn read_mesh_vertices(path: &Path) -> Result<Vec<Vector3<f64>>, MeshError> {
    read_mesh_vertices_with(path, UpAxisHandling::default())
}

/// Like [`read_mesh_vertices`], with an explicit choice of what to do with a
/// COLLADA file's up axis.
pub fn read_mesh_vertices_with(
    path: &Path,
    up_axis: UpAxisHandling,
) -> Result<Vec<Vector3<f64>>, MeshError> {
    let shown = path.display().to_string();
    let fail = |message: String| MeshError {
        path: shown.clone(),
        message,
    };
    let extension = path.extension().and_then(|e| e.to_str()).ok_or_else(|| {
        fail(format!(
            "the file name has no extension; supported mesh formats are {SUPPORTED}"
        ))
    })?;
    let format =
        format_for_extension(extension).ok_or_else(|| fail(unknown_extension(extension)))?;
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read the mesh file: {e}")))?;
    parse_format(&bytes, format, up_axis).map_err(fail)
}

/// Parses mesh bytes as the format named by `extension` (`"stl"`, `".STL"`,
/// `"obj"`, `"dae"`, ...), naming `path_for_messages` in any error.
///
/// Same behaviour as [`read_mesh_vertices`], without touching the file
/// system.
pub fn parse_mesh_vertices(
    bytes: &[u8],
    extension: &str,
    path_for_messages: &str,
) -> Result<Vec<Vector3<f64>>, MeshError> {
    parse_mesh_vertices_with(
        bytes,
        extension,
        path_for_messages,
        UpAxisHandling::default(),
    )
}

/// Like [`parse_mesh_vertices`], with an explicit choice of what to do with a
/// COLLADA file's up axis.
pub fn parse_mesh_vertices_with(
    bytes: &[u8],
    extension: &str,
    path_for_messages: &str,
    up_axis: UpAxisHandling,
) -> Result<Vec<Vector3<f64>>, MeshError> {
    let fail = |message: String| MeshError {
        path: path_for_messages.to_string(),
        message,
    };
    let format =
        format_for_extension(extension).ok_or_else(|| fail(unknown_extension(extension)))?;
    parse_format(bytes, format, up_axis).map_err(fail)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Stl,
    Obj,
    Collada,
}

fn format_for_extension(extension: &str) -> Option<Format> {
    let bare = extension.strip_prefix('.').unwrap_or(extension);
    match bare.to_ascii_lowercase().as_str() {
        "stl" => Some(Format::Stl),
        "obj" => Some(Format::Obj),
        "dae" => Some(Format::Collada),
        _ => None,
    }
}

fn unknown_extension(extension: &str) -> String {
    format!("unsupported mesh extension \"{extension}\"; supported mesh formats are {SUPPORTED}")
}

fn parse_format(
    bytes: &[u8],
    format: Format,
    up_axis: UpAxisHandling,
) -> Result<Vec<Vector3<f64>>, String> {
    let (vertices, what) = match format {
        Format::Stl => (parse_stl(bytes)?, "STL"),
        Format::Obj => (parse_obj(bytes)?, "OBJ"),
        Format::Collada => (parse_collada(bytes, up_axis)?, "COLLADA"),
    };
    if vertices.is_empty() {
        return Err(format!("{what}: no vertices"));
    }
    Ok(vertices)
}

/// Parses a number that must be finite.
fn parse_finite(token: &str) -> Option<f64> {
    token.parse::<f64>().ok().filter(|v| v.is_finite())
}

// ---------------------------------------------------------------------------
// STL

fn starts_with_solid(bytes: &[u8]) -> bool {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    bytes
        .get(start..start + 5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
}

fn parse_stl(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let solid = starts_with_solid(bytes);
    let len = bytes.len() as u64;
    let Some(&[a, b, c, d]) = bytes.get(80..84) else {
        if solid {
            return parse_ascii_stl(bytes);
        }
        return Err(format!(
            "STL: the file has {len} bytes, too short for a binary STL (84-byte header) \
             and it does not start with \"solid\" as an ASCII STL does"
        ));
    };
    let count = u64::from(u32::from_le_bytes([a, b, c, d]));
    let needed = 84 + 50 * count;
    let room = (len - 84) / 50;
    if needed == len {
        return parse_binary_stl(bytes, count);
    }
    if !solid {
        if needed < len {
            return parse_binary_stl(bytes, count);
        }
        return Err(format!(
            "binary STL says {count} triangles but the file has room for {room} \
             ({len} bytes, {needed} needed)"
        ));
    }
    match parse_ascii_stl(bytes) {
        Ok(vertices) if !vertices.is_empty() => Ok(vertices),
        _ if needed < len => parse_binary_stl(bytes, count),
        Ok(_) => Err(format!(
            "STL: the file starts with \"solid\" but has no ASCII \"vertex\" lines; \
             nor is it a binary STL: its header says {count} triangles \
             but the file has room for {room}"
        )),
        Err(e) => Err(format!(
            "{e}; nor is it a binary STL: its header says {count} triangles \
             but the file has room for {room}"
        )),
    }
}

fn parse_binary_stl(bytes: &[u8], count: u64) -> Result<Vec<Vector3<f64>>, String> {
    let end = usize::try_from(84 + 50 * count)
        .map_err(|_| format!("binary STL: {count} triangles is too many"))?;
    let body = bytes
        .get(84..end)
        .ok_or_else(|| format!("binary STL says {count} triangles but the file is too short"))?;
    let mut out = Vec::with_capacity(body.len() / 50 * 3);
    for (index, triangle) in body.chunks_exact(50).enumerate() {
        for corner in 0..3 {
            let base = 12 + 12 * corner;
            let x = le_f32(triangle, base);
            let y = le_f32(triangle, base + 4);
            let z = le_f32(triangle, base + 8);
            let v = Vector3::new(f64::from(x), f64::from(y), f64::from(z));
            if !v.iter().all(|c| c.is_finite()) {
                return Err(format!(
                    "binary STL: triangle {index} has a non-finite vertex coordinate"
                ));
            }
            out.push(v);
        }
    }
    Ok(out)
}

fn le_f32(chunk: &[u8], offset: usize) -> f32 {
    chunk
        .get(offset..offset + 4)
        .and_then(|s| <[u8; 4]>::try_from(s).ok())
        .map_or(f32::NAN, f32::from_le_bytes)
}

fn parse_ascii_stl(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut tokens = text
        .lines()
        .enumerate()
        .flat_map(|(i, line)| line.split_whitespace().map(move |t| (i + 1, t)));
    let mut out = Vec::new();
    while let Some((line, token)) = tokens.next() {
        if !token.eq_ignore_ascii_case("vertex") {
            continue;
        }
        let mut c = [0.0; 3];
        for (k, slot) in c.iter_mut().enumerate() {
            let (at, t) = tokens.next().ok_or_else(|| {
                format!("ASCII STL line {line}: \"vertex\" needs 3 coordinates, found {k}")
            })?;
            *slot = parse_finite(t).ok_or_else(|| {
                format!("ASCII STL line {at}: vertex coordinate \"{t}\" is not a finite number")
            })?;
        }
        out.push(Vector3::new(c[0], c[1], c[2]));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------
// OBJ

fn parse_obj(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or_default();
        let mut tokens = line.split_whitespace();
        if tokens.next() != Some("v") {
            continue;
        }
        let mut c = [0.0; 3];
        for (k, slot) in c.iter_mut().enumerate() {
            let t = tokens.next().ok_or_else(|| {
                format!("OBJ line {}: \"v\" needs 3 coordinates, found {k}", i + 1)
            })?;
            *slot = parse_finite(t).ok_or_else(|| {
                format!(
                    "OBJ line {}: coordinate \"{t}\" is not a finite number",
                    i + 1
                )
            })?;
        }
        out.push(Vector3::new(c[0], c[1], c[2]));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------
// A small XML tree for COLLADA

#[derive(Debug)]
struct Elem {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<usize>,
    text: String,
}

static EMPTY_ELEM: Elem = Elem {
    name: String::new(),
    attrs: Vec::new(),
    children: Vec::new(),
    text: String::new(),
};

/// Elements whose text content is kept (the others' text is not needed).
const TEXT_ELEMENTS: [&str; 6] = [
    "float_array",
    "matrix",
    "translate",
    "rotate",
    "scale",
    "up_axis",
];

struct Doc {
    elems: Vec<Elem>,
}

impl Doc {
    fn parse(bytes: &[u8]) -> Result<Doc, String> {
        let reader = ParserConfig::new()
            .cdata_to_characters(true)
            .ignore_comments(true)
            .create_reader(bytes);
        let mut elems: Vec<Elem> = Vec::new();
        let mut stack: Vec<usize> = Vec::new();
        for event in reader {
            match event.map_err(|e| format!("COLLADA: not well-formed XML: {e}"))? {
                XmlEvent::StartElement {
                    name, attributes, ..
                } => {
                    if stack.len() >= MAX_XML_DEPTH {
                        return Err(format!(
                            "COLLADA: XML elements nested deeper than {MAX_XML_DEPTH}"
                        ));
                    }
                    if stack.is_empty() && !elems.is_empty() {
                        return Err("COLLADA: more than one root element".to_string());
                    }
                    let index = elems.len();
                    elems.push(Elem {
                        name: name.local_name,
                        attrs: attributes
                            .into_iter()
                            .map(|a| (a.name.local_name, a.value))
                            .collect(),
                        children: Vec::new(),
                        text: String::new(),
                    });
                    if let Some(parent) = stack.last().and_then(|&p| elems.get_mut(p)) {
                        parent.children.push(index);
                    }
                    stack.push(index);
                }
                XmlEvent::EndElement { .. } => {
                    stack.pop();
                }
                XmlEvent::Characters(text) | XmlEvent::CData(text) => {
                    if let Some(top) = stack.last().and_then(|&p| elems.get_mut(p)) {
                        if TEXT_ELEMENTS.contains(&top.name.as_str()) {
                            if !top.text.is_empty() {
                                top.text.push(' ');
                            }
                            top.text.push_str(&text);
                        }
                    }
                }
                XmlEvent::EndDocument => break,
                _ => {}
            }
        }
        if elems.is_empty() {
            return Err("COLLADA: the document has no root element".to_string());
        }
        Ok(Doc { elems })
    }

    fn el(&self, index: usize) -> &Elem {
        self.elems.get(index).unwrap_or(&EMPTY_ELEM)
    }

    fn name(&self, index: usize) -> &str {
        &self.el(index).name
    }

    fn attr(&self, index: usize, key: &str) -> Option<&str> {
        self.el(index)
            .attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn children_named<'a>(
        &'a self,
        index: usize,
        name: &'a str,
    ) -> impl Iterator<Item = usize> + 'a {
        self.el(index)
            .children
            .iter()
            .copied()
            .filter(move |&c| self.name(c) == name)
    }

    fn child(&self, index: usize, name: &str) -> Option<usize> {
        self.children_named(index, name).next()
    }

    /// Describes an element for messages: `<name id="...">`.
    fn describe(&self, index: usize) -> String {
        match self.attr(index, "id") {
            Some(id) => format!("<{} id=\"{id}\">", self.name(index)),
            None => format!("<{}>", self.name(index)),
        }
    }
}

// ---------------------------------------------------------------------------
// COLLADA

struct Collada<'a> {
    doc: &'a Doc,
    /// Element index by `id`, first occurrence wins.
    ids: BTreeMap<&'a str, usize>,
    /// Positions already read, by `<geometry>` element index.
    geometry_cache: BTreeMap<usize, Vec<Vector3<f64>>>,
    out: Vec<Vector3<f64>>,
    instanced: bool,
}

fn parse_collada(bytes: &[u8], up_axis: UpAxisHandling) -> Result<Vec<Vector3<f64>>, String> {
    let doc = Doc::parse(bytes)?;
    let root = 0;
    if doc.name(root) != "COLLADA" {
        return Err(format!(
            "COLLADA: the root element is <{}>, not <COLLADA>",
            doc.name(root)
        ));
    }
    let mut ids = BTreeMap::new();
    for (index, elem) in doc.elems.iter().enumerate() {
        if let Some((_, id)) = elem.attrs.iter().find(|(k, _)| k == "id") {
            ids.entry(id.as_str()).or_insert(index);
        }
    }

    let mut meter = 1.0;
    let mut up = 'Y';
    if let Some(asset) = doc.child(root, "asset") {
        if let Some(unit) = doc.child(asset, "unit") {
            if let Some(text) = doc.attr(unit, "meter") {
                meter = parse_finite(text.trim())
                    .filter(|m| *m > 0.0)
                    .ok_or_else(|| {
                        format!("COLLADA: <unit meter=\"{text}\"> is not a positive number")
                    })?;
            }
        }
        if let Some(axis) = doc.child(asset, "up_axis") {
            up = match doc.el(axis).text.trim() {
                "X_UP" => 'X',
                "Y_UP" => 'Y',
                "Z_UP" => 'Z',
                other => {
                    return Err(format!(
                        "COLLADA: <up_axis> is \"{other}\", expected X_UP, Y_UP or Z_UP"
                    ));
                }
            };
        }
    }

    let mut reader = Collada {
        doc: &doc,
        ids,
        geometry_cache: BTreeMap::new(),
        out: Vec::new(),
        instanced: false,
    };
    reader.walk_scene(root)?;
    if !reader.instanced {
        reader.out.clear();
        let geometries: Vec<usize> = doc
            .children_named(root, "library_geometries")
            .flat_map(|lib| doc.children_named(lib, "geometry"))
            .collect();
        for geometry in geometries {
            reader.emit_geometry(geometry, &Matrix4::identity())?;
        }
    }

    let axes = match (up_axis, up) {
        (UpAxisHandling::ConvertToZUp, 'Y') => {
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
        }
        (UpAxisHandling::ConvertToZUp, 'X') => {
            Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0)
        }
        _ => Matrix3::identity(),
    };
    let convert = axes * meter;
    let mut out = reader.out;
    for p in &mut out {
        *p = convert * *p;
        if !p.iter().all(|c| c.is_finite()) {
            return Err("COLLADA: a transformed vertex position is not finite".to_string());
        }
    }
    Ok(out)
}

/// Strips the `#` of a same-document URL reference.
fn local_reference<'s>(url: &'s str, what: &str) -> Result<&'s str, String> {
    url.strip_prefix('#').ok_or_else(|| {
        format!("COLLADA: {what} url \"{url}\" is not a same-document \"#id\" reference")
    })
}

/// Parses whitespace-separated finite numbers.
fn parse_numbers(text: &str, what: &str) -> Result<Vec<f64>, String> {
    text.split_whitespace()
        .enumerate()
        .map(|(i, t)| {
            parse_finite(t)
                .ok_or_else(|| format!("COLLADA: {what}: item {i} \"{t}\" is not a finite number"))
        })
        .collect()
}

fn parse_count(text: Option<&str>, what: &str, default: Option<usize>) -> Result<usize, String> {
    match text {
        Some(t) => t
            .trim()
            .parse::<usize>()
            .map_err(|_| format!("COLLADA: {what} \"{t}\" is not a non-negative integer")),
        None => default.ok_or_else(|| format!("COLLADA: {what} is missing")),
    }
}

impl Collada<'_> {
    fn walk_scene(&mut self, root: usize) -> Result<(), String> {
        let doc = self.doc;
        let scenes: Vec<usize> = doc
            .children_named(root, "library_visual_scenes")
            .flat_map(|lib| doc.children_named(lib, "visual_scene"))
            .collect();
        let named = doc
            .child(root, "scene")
            .and_then(|s| doc.child(s, "instance_visual_scene"));
        let scene = match named {
            Some(instance) => {
                let url = doc.attr(instance, "url").unwrap_or_default();
                let id = local_reference(url, "<instance_visual_scene>")?;
                let found = scenes
                    .iter()
                    .copied()
                    .find(|&s| doc.attr(s, "id") == Some(id));
                Some(found.ok_or_else(|| {
                    format!(
                        "COLLADA: <instance_visual_scene url=\"{url}\"> names no <visual_scene>"
                    )
                })?)
            }
            None => scenes.first().copied(),
        };
        if let Some(scene) = scene {
            let nodes: Vec<usize> = doc.children_named(scene, "node").collect();
            for node in nodes {
                self.walk_node(node, &Matrix4::identity(), 0)?;
            }
        }
        Ok(())
    }

    fn walk_node(
        &mut self,
        node: usize,
        parent: &Matrix4<f64>,
        depth: usize,
    ) -> Result<(), String> {
        if depth > MAX_NODE_DEPTH {
            return Err(format!(
                "COLLADA: nodes nested (or instanced) deeper than {MAX_NODE_DEPTH}; \
                 is there an <instance_node> cycle?"
            ));
        }
        let doc = self.doc;
        let mut local = Matrix4::identity();
        for &child in &doc.el(node).children {
            if let Some(m) = self.transform_element(child, node)? {
                local *= m;
            }
        }
        let transform = parent * local;
        for &child in &doc.el(node).children {
            match doc.name(child) {
                "instance_geometry" => {
                    let url = doc.attr(child, "url").unwrap_or_default();
                    let id = local_reference(url, "<instance_geometry>")?;
                    let geometry = self
                        .ids
                        .get(id)
                        .copied()
                        .filter(|&g| doc.name(g) == "geometry")
                        .ok_or_else(|| {
                            format!(
                                "COLLADA: <instance_geometry url=\"{url}\"> names no <geometry>"
                            )
                        })?;
                    self.instanced = true;
                    self.emit_geometry(geometry, &transform)?;
                }
                "node" => self.walk_node(child, &transform, depth + 1)?,
                "instance_node" => {
                    let url = doc.attr(child, "url").unwrap_or_default();
                    let id = local_reference(url, "<instance_node>")?;
                    let target = self
                        .ids
                        .get(id)
                        .copied()
                        .filter(|&n| doc.name(n) == "node")
                        .ok_or_else(|| {
                            format!("COLLADA: <instance_node url=\"{url}\"> names no <node>")
                        })?;
                    self.walk_node(target, &transform, depth + 1)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The matrix of a transform element, or `None` for other elements.
    fn transform_element(&self, elem: usize, node: usize) -> Result<Option<Matrix4<f64>>, String> {
        let doc = self.doc;
        let name = doc.name(elem);
        if !matches!(
            name,
            "matrix" | "translate" | "scale" | "rotate" | "lookat" | "skew"
        ) {
            return Ok(None);
        }
        let what = format!("<{name}> of {}", doc.describe(node));
        let numbers = |expected: usize| -> Result<Vec<f64>, String> {
            let values = parse_numbers(&doc.el(elem).text, &what)?;
            if values.len() != expected {
                return Err(format!(
                    "COLLADA: {what} has {} numbers, expected {expected}",
                    values.len()
                ));
            }
            Ok(values)
        };
        let matrix = match name {
            "matrix" => {
                let v = numbers(16)?;
                Matrix4::from_fn(|r, c| v.get(4 * r + c).copied().unwrap_or(0.0))
            }
            "translate" => match numbers(3)?.as_slice() {
                &[x, y, z] => Matrix4::new_translation(&Vector3::new(x, y, z)),
                _ => Matrix4::identity(),
            },
            "scale" => match numbers(3)?.as_slice() {
                &[x, y, z] => Matrix4::new_nonuniform_scaling(&Vector3::new(x, y, z)),
                _ => Matrix4::identity(),
            },
            "rotate" => match numbers(4)?.as_slice() {
                &[x, y, z, degrees] => match Unit::try_new(Vector3::new(x, y, z), 0.0) {
                    Some(axis) => {
                        Rotation3::from_axis_angle(&axis, degrees.to_radians()).to_homogeneous()
                    }
                    None if degrees == 0.0 => Matrix4::identity(),
                    None => return Err(format!("COLLADA: {what} has a zero rotation axis")),
                },
                _ => Matrix4::identity(),
            },
            "lookat" | "skew" => {
                return Err(format!("COLLADA: {what} is not supported"));
            }
            _ => return Ok(None),
        };
        Ok(Some(matrix))
    }

    fn emit_geometry(&mut self, geometry: usize, transform: &Matrix4<f64>) -> Result<(), String> {
        if !self.geometry_cache.contains_key(&geometry) {
            let positions = self.geometry_positions(geometry)?;
            self.geometry_cache.insert(geometry, positions);
        }
        let positions = self
            .geometry_cache
            .get(&geometry)
            .map(Vec::as_slice)
            .unwrap_or_default();
        if self.out.len().saturating_add(positions.len()) > MAX_VERTICES {
            return Err(format!(
                "COLLADA: the scene instantiates more than {MAX_VERTICES} vertices"
            ));
        }
        self.out.extend(positions.iter().map(|p| {
            let h = transform * Vector4::new(p.x, p.y, p.z, 1.0);
            Vector3::new(h.x, h.y, h.z)
        }));
        Ok(())
    }

    fn geometry_positions(&self, geometry: usize) -> Result<Vec<Vector3<f64>>, String> {
        let doc = self.doc;
        let here = doc.describe(geometry);
        let Some(mesh) = doc.child(geometry, "mesh") else {
            // Splines, B-reps and convex hulls of other meshes carry no
            // vertex list of their own.
            return Ok(Vec::new());
        };
        let vertices = doc
            .child(mesh, "vertices")
            .ok_or_else(|| format!("COLLADA: the <mesh> of {here} has no <vertices>"))?;
        let input = doc
            .children_named(vertices, "input")
            .find(|&i| doc.attr(i, "semantic") == Some("POSITION"))
            .ok_or_else(|| {
                format!("COLLADA: the <vertices> of {here} has no <input semantic=\"POSITION\">")
            })?;
        let url = doc.attr(input, "source").unwrap_or_default();
        let id = local_reference(url, "<input semantic=\"POSITION\">")?;
        let source = doc
            .children_named(mesh, "source")
            .find(|&s| doc.attr(s, "id") == Some(id))
            .or_else(|| {
                self.ids
                    .get(id)
                    .copied()
                    .filter(|&s| doc.name(s) == "source")
            })
            .ok_or_else(|| {
                format!(
                    "COLLADA: <input semantic=\"POSITION\" source=\"{url}\"> of {here} \
                     names no <source>"
                )
            })?;
        self.source_positions(source)
    }

    fn source_positions(&self, source: usize) -> Result<Vec<Vector3<f64>>, String> {
        let doc = self.doc;
        let here = doc.describe(source);
        let array = doc
            .child(source, "float_array")
            .ok_or_else(|| format!("COLLADA: {here} has no <float_array>"))?;
        let array_name = doc.describe(array);
        let values = parse_numbers(&doc.el(array).text, &array_name)?;
        if let Some(text) = doc.attr(array, "count") {
            let count = parse_count(Some(text), &format!("{array_name} count"), None)?;
            if count != values.len() {
                return Err(format!(
                    "COLLADA: {array_name} count {count} but {} numbers",
                    values.len()
                ));
            }
        }
        let accessor = doc
            .child(source, "technique_common")
            .and_then(|t| doc.child(t, "accessor"));
        let (count, stride, offset, components) = match accessor {
            Some(acc) => {
                let count = parse_count(doc.attr(acc, "count"), "<accessor> count", None)?;
                let stride = parse_count(doc.attr(acc, "stride"), "<accessor> stride", Some(1))?;
                let offset = parse_count(doc.attr(acc, "offset"), "<accessor> offset", Some(0))?;
                let params: Vec<usize> = doc.children_named(acc, "param").collect();
                let named: Vec<usize> = params
                    .iter()
                    .enumerate()
                    .filter(|&(_, &p)| doc.attr(p, "name").is_some_and(|n| !n.is_empty()))
                    .map(|(i, _)| i)
                    .collect();
                let components = if params.is_empty() {
                    vec![0, 1, 2]
                } else {
                    named
                };
                if components.len() < 3 {
                    return Err(format!(
                        "COLLADA: the <accessor> of {here} binds {} values per vertex, \
                         a position needs 3",
                        components.len()
                    ));
                }
                if params.len().max(3) > stride {
                    return Err(format!(
                        "COLLADA: the <accessor> of {here} has stride {stride}, \
                         smaller than its {} values per vertex",
                        params.len().max(3)
                    ));
                }
                (count, stride, offset, components)
            }
            None => {
                if values.len() % 3 != 0 {
                    return Err(format!(
                        "COLLADA: {here} has no <accessor> and {} numbers, not a multiple of 3",
                        values.len()
                    ));
                }
                (values.len() / 3, 3, 0, vec![0, 1, 2])
            }
        };
        // The last vertex needs its values up to the last component used.
        let last = components.iter().copied().max().unwrap_or(2);
        let needed = match count {
            0 => 0,
            _ => (count - 1)
                .checked_mul(stride)
                .and_then(|n| n.checked_add(offset))
                .and_then(|n| n.checked_add(last + 1))
                .unwrap_or(usize::MAX),
        };
        if needed > values.len() {
            return Err(format!(
                "COLLADA: the <accessor> of {here} needs {needed} numbers (count {count}, \
                 stride {stride}, offset {offset}) but {array_name} has {}",
                values.len()
            ));
        }
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            let base = offset + i * stride;
            let get = |k: usize| {
                components
                    .get(k)
                    .and_then(|&c| values.get(base + c))
                    .copied()
                    .unwrap_or(0.0)
            };
            out.push(Vector3::new(get(0), get(1), get(2)));
        }
        Ok(out)
    }
}

// ---------------------------------------------------------------------------
// Bounding shapes

/// A primitive shape containing a point cloud, as returned by
/// [`fit_bounding_shape`].
#[derive(Debug, Clone, PartialEq)]
pub enum FittedShape {
    /// A box: `size` holds the full edge lengths along the box's local x, y
    /// and z axes, which are the columns of `rotation`; `center` is its
    /// centre.
    Box {
        /// Centre of the box.
        center: Vector3<f64>,
        /// Orientation: the columns are the box's local axes.
        rotation: Rotation3<f64>,
        /// Full edge lengths along the local axes.
        size: Vector3<f64>,
    },
    /// A cylinder whose axis is the local z axis (the third column of
    /// `rotation`), centred at `center`.
    Cylinder {
        /// Centre of the cylinder (middle of its axis).
        center: Vector3<f64>,
        /// Orientation: the third column is the cylinder's axis.
        rotation: Rotation3<f64>,
        /// Radius.
        radius: f64,
        /// Full length along the axis.
        length: f64,
    },
}

impl FittedShape {
    /// The shape's volume.
    pub fn volume(&self) -> f64 {
        match self {
            FittedShape::Box { size, .. } => size.x * size.y * size.z,
            FittedShape::Cylinder { radius, length, .. } => {
                std::f64::consts::PI * radius * radius * length
            }
        }
    }

    /// Whether `p` lies inside the shape or within the absolute distance
    /// `tol` of it (measured per axis for a box, radially and axially for a
    /// cylinder).
    pub fn contains(&self, p: &Vector3<f64>, tol: f64) -> bool {
        match self {
            FittedShape::Box {
                center,
                rotation,
                size,
            } => {
                let q = rotation.inverse_transform_vector(&(p - center));
                (0..3).all(|i| q[i].abs() <= size[i] / 2.0 + tol)
            }
            FittedShape::Cylinder {
                center,
                rotation,
                radius,
                length,
            } => {
                let q = rotation.inverse_transform_vector(&(p - center));
                q.xy().norm() <= radius + tol && q.z.abs() <= length / 2.0 + tol
            }
        }
    }

    fn surface_area(&self) -> f64 {
        match self {
            FittedShape::Box { size, .. } => {
                2.0 * (size.x * size.y + size.y * size.z + size.z * size.x)
            }
            FittedShape::Cylinder { radius, length, .. } => {
                2.0 * std::f64::consts::PI * radius * (radius + length)
            }
        }
    }
}

/// Fits a small box or cylinder containing every point.
///
/// Candidates are the axis-aligned box, the box aligned with the principal
/// axes of the points' covariance (symmetric eigen decomposition; planar,
/// collinear and repeated points are handled), and cylinders around each of
/// those six axes, each centred on the smallest enclosing circle of the
/// points projected across its axis and spanning their extent along it. The
/// candidate of least volume wins; on a tie a box is preferred over a
/// cylinder, and between boxes of equal volume the one of smaller surface
/// area. The result therefore never has more volume than the axis-aligned
/// box.
///
/// A single point, or points that are collinear or coplanar, give a
/// degenerate box with zero edge lengths where the points have no extent;
/// that is allowed.
///
/// Returns `None` for an empty set, for a point with a non-finite coordinate,
/// or when the points' extent overflows `f64`. Deterministic: the same input
/// gives the same bits (no randomness; the enclosing-circle search visits
/// points in a fixed pseudo-random order).
pub fn fit_bounding_shape(points: &[Vector3<f64>]) -> Option<FittedShape> {
    if points.is_empty() || !points.iter().all(|p| p.iter().all(|c| c.is_finite())) {
        return None;
    }
    let identity = Matrix3::identity();
    let mut best = box_in_frame(points, &identity)?;
    let principal = principal_frame(points);
    let consider = |candidate: FittedShape, best: &mut FittedShape| {
        let (v, bv) = (candidate.volume(), best.volume());
        let both_boxes =
            matches!(candidate, FittedShape::Box { .. }) && matches!(best, FittedShape::Box { .. });
        if v < bv
            || (v.to_bits() == bv.to_bits()
                && both_boxes
                && candidate.surface_area() < best.surface_area())
        {
            *best = candidate;
        }
    };
    if let Some(frame) = &principal {
        if let Some(candidate) = box_in_frame(points, frame) {
            consider(candidate, &mut best);
        }
    }
    for frame in principal.iter().chain(std::iter::once(&identity)) {
        for axis in 0..3 {
            if let Some(candidate) = cylinder_in_frame(points, frame, axis) {
                consider(candidate, &mut best);
            }
        }
    }
    Some(best)
}

fn finite_vector(v: &Vector3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// The box containing `points` whose axes are the columns of `frame`.
fn box_in_frame(points: &[Vector3<f64>], frame: &Matrix3<f64>) -> Option<FittedShape> {
    let inverse = frame.transpose();
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        let q = inverse * p;
        lo = lo.inf(&q);
        hi = hi.sup(&q);
    }
    let size = hi - lo;
    let mid = lo + size / 2.0;
    let center = frame * mid;
    if !finite_vector(&size) || !finite_vector(&center) {
        return None;
    }
    Some(FittedShape::Box {
        center,
        rotation: Rotation3::from_matrix_unchecked(*frame),
        size,
    })
}

/// A right-handed orthonormal frame whose columns are the principal axes of
/// the points' covariance, largest variance first.
fn principal_frame(points: &[Vector3<f64>]) -> Option<Matrix3<f64>> {
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |acc, p| acc + p / n);
    let scale = points
        .iter()
        .map(|p| (p - mean).amax())
        .fold(0.0_f64, f64::max);
    if !(scale > 0.0 && scale.is_finite() && finite_vector(&mean)) {
        return None;
    }
    let mut covariance = Matrix3::zeros();
    for p in points {
        let d = (p - mean) / scale;
        covariance += d * d.transpose() / n;
    }
    if !covariance.iter().all(|c| c.is_finite()) {
        return None;
    }
    let eigen = SymmetricEigen::try_new(covariance, f64::EPSILON, 1000)?;
    let mut order = [0_usize, 1, 2];
    order.sort_by(|&a, &b| {
        eigen.eigenvalues[b]
            .total_cmp(&eigen.eigenvalues[a])
            .then(a.cmp(&b))
    });
    let first = eigen.eigenvectors.column(order[0]).into_owned();
    let second = eigen.eigenvectors.column(order[1]).into_owned();
    let e0 = first.try_normalize(1e-6)?;
    let e1 = (second - e0 * e0.dot(&second)).try_normalize(1e-6)?;
    let e2 = e0.cross(&e1);
    let frame = Matrix3::from_columns(&[e0, e1, e2]);
    frame.iter().all(|c| c.is_finite()).then_some(frame)
}

/// The cylinder containing `points` whose axis is column `axis` of `frame`.
fn cylinder_in_frame(
    points: &[Vector3<f64>],
    frame: &Matrix3<f64>,
    axis: usize,
) -> Option<FittedShape> {
    let a = frame.column(axis).into_owned();
    let u = frame.column((axis + 1) % 3).into_owned();
    let v = frame.column((axis + 2) % 3).into_owned();
    let mut t_lo = f64::INFINITY;
    let mut t_hi = f64::NEG_INFINITY;
    let mut flat = Vec::with_capacity(points.len());
    for p in points {
        let t = a.dot(p);
        t_lo = t_lo.min(t);
        t_hi = t_hi.max(t);
        flat.push(Vector2::new(u.dot(p), v.dot(p)));
    }
    let centre2 = enclosing_circle_centre(&flat)?;
    let radius = flat
        .iter()
        .map(|q| (q - centre2).norm())
        .fold(0.0_f64, f64::max);
    let length = t_hi - t_lo;
    let center = u * centre2.x + v * centre2.y + a * (t_lo + length / 2.0);
    if !(radius.is_finite() && length.is_finite() && finite_vector(&center)) {
        return None;
    }
    Some(FittedShape::Cylinder {
        center,
        rotation: Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[u, v, a])),
        radius,
        length,
    })
}

/// Centre of the smallest circle enclosing `points` (up to rounding): the
/// convex hull is taken first, then Welzl's incremental algorithm visits the
/// hull in a fixed pseudo-random order.
fn enclosing_circle_centre(points: &[Vector2<f64>]) -> Option<Vector2<f64>> {
    let first = *points.first()?;
    // Work relative to the bounding-box middle, for accuracy.
    let (lo, hi) = points
        .iter()
        .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    let origin = lo + (hi - lo) / 2.0;
    let extent = (hi - lo).amax();
    if !extent.is_finite() {
        return None;
    }
    if extent == 0.0 {
        return Some(origin);
    }
    let mut hull = convex_hull(points.iter().map(|p| p - origin).collect());
    shuffle(&mut hull);
    let slack = extent * 1e-12;
    let inside = |c: &Circle, p: &Vector2<f64>| (p - c.centre).norm() <= c.radius + slack;
    let mut circle = Circle::point(hull.first().copied().unwrap_or_default());
    for (i, &pi) in hull.iter().enumerate().skip(1) {
        if inside(&circle, &pi) {
            continue;
        }
        circle = Circle::point(pi);
        for (j, &pj) in hull[..i].iter().enumerate() {
            if inside(&circle, &pj) {
                continue;
            }
            circle = Circle::diameter(pi, pj);
            for &pk in &hull[..j] {
                if !inside(&circle, &pk) {
                    circle = Circle::through(pi, pj, pk);
                }
            }
        }
    }
    let centre = circle.centre + origin;
    (centre.x.is_finite() && centre.y.is_finite()).then_some(centre)
}

#[derive(Debug, Clone, Copy)]
struct Circle {
    centre: Vector2<f64>,
    radius: f64,
}

impl Circle {
    fn point(p: Vector2<f64>) -> Circle {
        Circle {
            centre: p,
            radius: 0.0,
        }
    }

    fn diameter(a: Vector2<f64>, b: Vector2<f64>) -> Circle {
        Circle {
            centre: (a + b) / 2.0,
            radius: (a - b).norm() / 2.0,
        }
    }

    /// The circle through three points, or the largest of the three diameter
    /// circles when they are (nearly) collinear.
    fn through(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>) -> Circle {
        let ab = b - a;
        let ac = c - a;
        let d = 2.0 * (ab.x * ac.y - ab.y * ac.x);
        let scale = ab.norm_squared().max(ac.norm_squared());
        if d.abs() > 1e-12 * scale {
            let (b2, c2) = (ab.norm_squared(), ac.norm_squared());
            let offset = Vector2::new(ac.y * b2 - ab.y * c2, ab.x * c2 - ac.x * b2) / d;
            let centre = a + offset;
            if centre.x.is_finite() && centre.y.is_finite() {
                let radius = [a, b, c]
                    .iter()
                    .map(|p| (p - centre).norm())
                    .fold(0.0_f64, f64::max);
                return Circle { centre, radius };
            }
        }
        [
            Circle::diameter(a, b),
            Circle::diameter(a, c),
            Circle::diameter(b, c),
        ]
        .into_iter()
        .fold(Circle::point(a), |best, c| {
            if c.radius > best.radius { c } else { best }
        })
    }
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, without
/// duplicates; collinear boundary points are dropped.
fn convex_hull(mut points: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    points.sort_by(|p, q| p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let mut lower = Vec::with_capacity(points.len());
    for p in &points {
        push_hull(&mut lower, *p);
    }
    let mut upper = Vec::with_capacity(points.len());
    for p in points.iter().rev() {
        push_hull(&mut upper, *p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Adds `p` to a monotone chain, first removing the points it makes
/// non-convex.
fn push_hull(chain: &mut Vec<Vector2<f64>>, p: Vector2<f64>) {
    while let [.., o, a] = chain.as_slice() {
        let turn = (a.x - o.x) * (p.y - o.y) - (a.y - o.y) * (p.x - o.x);
        if turn > 0.0 {
            break;
        }
        chain.pop();
    }
    chain.push(p);
}

/// Fisher–Yates shuffle driven by a fixed-seed SplitMix64 sequence, so the
/// order is the same on every run.
fn shuffle<T>(items: &mut [T]) {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for i in (1..items.len()).rev() {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        let j = (z % (i as u64 + 1)) as usize;
        items.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        let err =
            parse_mesh_vertices(b"solid empty\nendsolid empty\n", "stl", "x.stl").unwrap_err();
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
}
