//! A link's `<collision>` geometry as primitive shapes: URDF primitives as given (capsules as
//! cylinders), meshes read and bounded (`model::mesh`) where their file is found.

use nalgebra::{IsometryMatrix3, Translation3, Vector3};

use super::Builder;
use crate::Result;
use crate::model::mesh_path::resolve_mesh_path;
use crate::model::robot::Shape;

impl Builder<'_> {
    /// The primitive shapes of one `<collision>`, each with its placement in the collision
    /// frame: the primitive itself, or the bounding shape of a mesh that was found and read
    /// (none, with a note, when it was not).
    pub(super) fn shape(
        &self,
        link: &str,
        geometry: &urdf_rs::Geometry,
    ) -> Result<Vec<(IsometryMatrix3<f64>, Shape)>> {
        use urdf_rs::Geometry as G;
        let positive = |field: &str, v: f64| -> Result<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(self.invalid(
                    "link",
                    link,
                    field,
                    v,
                    "collision dimensions must be positive and finite",
                ))
            }
        };
        let at_origin = |shape| Ok(vec![(IsometryMatrix3::identity(), shape)]);
        match geometry {
            G::Box { size } => at_origin(Shape::Box {
                half_extents: [
                    positive("collision/box/size", size.0[0])? / 2.0,
                    positive("collision/box/size", size.0[1])? / 2.0,
                    positive("collision/box/size", size.0[2])? / 2.0,
                ],
            }),
            G::Sphere { radius } => at_origin(Shape::Sphere {
                radius: positive("collision/sphere/radius", *radius)?,
            }),
            G::Cylinder { radius, length } | G::Capsule { radius, length } => {
                at_origin(Shape::Cylinder {
                    radius: positive("collision/cylinder/radius", *radius)?,
                    length: positive("collision/cylinder/length", *length)?,
                })
            }
            G::Mesh { filename, scale } => {
                let scale = match scale {
                    Some(s) => self.finite3("link", link, "collision/mesh/scale", &s.0)?,
                    None => Vector3::new(1.0, 1.0, 1.0),
                };
                Ok(self.mesh_shape(link, filename, scale).into_iter().collect())
            }
        }
    }

    /// The bounding primitive of a collision mesh, or `None` with a note saying why not.
    fn mesh_shape(
        &self,
        link: &str,
        filename: &str,
        scale: Vector3<f64>,
    ) -> Option<(IsometryMatrix3<f64>, Shape)> {
        let note = |what: String| {
            self.notes.borrow_mut().push(format!(
                "link '{link}': collision mesh '{filename}' {what}; the link has no collision \
                 shape from it (give shapes in the profile's [[shapes]], or --shapes-from-inertia)"
            ));
            None
        };
        let path = match resolve_mesh_path(filename, self.folder) {
            Ok(path) => path,
            Err(looked) => {
                self.meshes_missing
                    .borrow_mut()
                    .push((link.to_string(), format!("'{filename}': {looked}")));
                return None;
            }
        };
        let vertices = match crate::model::mesh::read_mesh_vertices_with(
            &path,
            self.options.collada_up_axis,
        ) {
            Ok(v) => v,
            Err(e) => return note(format!("could not be read: {e}")),
        };
        let scaled: Vec<Vector3<f64>> = vertices.iter().map(|v| v.component_mul(&scale)).collect();
        let Some(fitted) = crate::model::mesh::fit_bounding_shape(&scaled) else {
            return note("has no finite vertices".to_string());
        };
        self.meshes_read.set(self.meshes_read.get() + 1);
        // A flat or thin mesh gives a degenerate shape: at least a millimetre thick.
        const THINNEST_M: f64 = 1e-3;
        Some(match fitted {
            crate::model::mesh::FittedShape::Box {
                center,
                rotation,
                size,
            } => (
                IsometryMatrix3::from_parts(Translation3::from(center), rotation),
                Shape::Box {
                    half_extents: [
                        size.x.max(THINNEST_M) / 2.0,
                        size.y.max(THINNEST_M) / 2.0,
                        size.z.max(THINNEST_M) / 2.0,
                    ],
                },
            ),
            crate::model::mesh::FittedShape::Cylinder {
                center,
                rotation,
                radius,
                length,
            } => (
                IsometryMatrix3::from_parts(Translation3::from(center), rotation),
                Shape::Cylinder {
                    radius: radius.max(THINNEST_M / 2.0),
                    length: length.max(THINNEST_M),
                },
            ),
        })
    }
}

/// A shape's size in words, for notes.
pub(super) fn describe_shape(shape: &Shape) -> String {
    match shape {
        Shape::Box { half_extents: h } => format!(
            "box {:.4} x {:.4} x {:.4} m",
            2.0 * h[0],
            2.0 * h[1],
            2.0 * h[2]
        ),
        Shape::Sphere { radius } => format!("sphere of radius {radius:.4} m"),
        Shape::Cylinder { radius, length } => {
            format!("cylinder of radius {radius:.4} m, length {length:.4} m")
        }
    }
}
