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

use std::fmt;
use std::path::Path;

use nalgebra::Vector3;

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

mod collada;
mod fit;
mod obj;
mod stl;
#[cfg(test)]
mod tests;

use collada::parse_collada;
pub use fit::{FittedShape, fit_bounding_shape};
use obj::parse_obj;
use stl::parse_stl;
