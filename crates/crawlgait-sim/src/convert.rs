//! nalgebra (crawlgait-core) <-> glam (rapier) conversions, in one place.

use nalgebra::{IsometryMatrix3, Point3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};

/// A core placement as a rapier pose.
pub fn to_pose(placement: &IsometryMatrix3<f64>) -> Pose {
    let t = placement.translation.vector;
    let q = UnitQuaternion::from_rotation_matrix(&placement.rotation);
    Pose::from_parts(
        Vector::new(t.x, t.y, t.z),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize(),
    )
}

/// A rapier pose as a core placement.
pub fn to_isometry(pose: &Pose) -> IsometryMatrix3<f64> {
    let r = pose.rotation;
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
    IsometryMatrix3::from_parts(
        nalgebra::Translation3::new(pose.translation.x, pose.translation.y, pose.translation.z),
        q.to_rotation_matrix(),
    )
}

/// A core vector as a rapier vector.
pub fn to_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A rapier vector as a core point.
pub fn to_point(v: Vector) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}

/// A rapier vector as a core vector.
pub fn to_vector3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}
