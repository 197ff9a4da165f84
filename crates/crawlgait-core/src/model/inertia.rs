//! Inertia tensors: whether one is physically valid, the nearest valid one, and the box of
//! uniform density that has it (what `model::urdf` checks, repairs and falls back on).

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, SymmetricEigen, Translation3, Vector3};

use super::robot::Shape;

/// The physically valid inertia tensor nearest to `inertia` in the Frobenius norm: the same
/// principal axes, with the principal moments projected onto the set that a body of non-negative
/// density can have (`I_a <= I_b + I_c` for every ordering, which implies `I >= 0`). That set is
/// the cone `M s, s >= 0` with `M = [[0,1,1],[1,0,1],[1,1,0]]` (`s` the second moments of the mass
/// along the principal axes), so the projection is the nearest of the seven face projections
/// with non-negative coefficients.
pub fn nearest_valid_inertia(inertia: &Matrix3<f64>) -> Matrix3<f64> {
    let symmetric = (inertia + inertia.transpose()) * 0.5;
    let eigen = SymmetricEigen::new(symmetric);
    let lambda = eigen.eigenvalues;
    let generators = [
        Vector3::new(0.0, 1.0, 1.0),
        Vector3::new(1.0, 0.0, 1.0),
        Vector3::new(1.0, 1.0, 0.0),
    ];
    let mut best = Vector3::zeros();
    let mut best_distance = lambda.norm_squared();
    for subset in 1u32..8 {
        let columns: Vec<Vector3<f64>> = (0..3)
            .filter(|i| subset & (1 << i) != 0)
            .map(|i| generators[i])
            .collect();
        let a = nalgebra::DMatrix::from_fn(3, columns.len(), |r, c| columns[c][r]);
        let normal = a.transpose() * &a;
        let rhs = a.transpose() * nalgebra::DVector::from_column_slice(lambda.as_slice());
        let Some(coefficients) = normal.lu().solve(&rhs) else {
            continue;
        };
        if coefficients.iter().any(|&c| c < 0.0) {
            continue;
        }
        let point = &a * coefficients;
        let candidate = Vector3::new(point[0], point[1], point[2]);
        let distance = (candidate - lambda).norm_squared();
        if distance < best_distance {
            best_distance = distance;
            best = candidate;
        }
    }
    let v = eigen.eigenvectors;
    let repaired = v * Matrix3::from_diagonal(&best) * v.transpose();
    (repaired + repaired.transpose()) * 0.5
}

/// Why an inertia tensor is not physically valid, or `None` when it is. Rounding is forgiven:
/// an eigenvalue or triangle gap is an error only beyond `max(1e-9 x the largest entry, 1e-12
/// kg m^2)` (1e-12 kg m^2 is a gram at 30 um; files written with 20 digits carry "zero" tensors
/// with entries of 1e-20).
pub fn inertia_problem(inertia: &Matrix3<f64>) -> Option<String> {
    let tolerance = (1e-9 * inertia.abs().max()).max(1e-12);
    let eigen = SymmetricEigen::new(*inertia).eigenvalues;
    let mut principal: Vec<f64> = eigen.iter().copied().collect();
    principal.sort_by(f64::total_cmp);
    if principal[0] < -tolerance {
        return Some(format!(
            "not positive semi-definite (smallest eigenvalue {:e} kg m^2)",
            principal[0]
        ));
    }
    if principal[0] + principal[1] < principal[2] - tolerance {
        return Some(format!(
            "principal moments {:e} {:e} {:e} kg m^2 break the triangle inequality (no physical \
             body has them)",
            principal[0], principal[1], principal[2]
        ));
    }
    None
}

/// The box of uniform density with mass `mass` and central inertia `inertia` (link axes) at
/// `com`, along the tensor's principal axes: edge `a_i = sqrt(6 (I_j + I_k - I_i) / m)`. `None`
/// for a massless link or a tensor no box has.
pub fn inertia_box(
    mass: f64,
    com: Vector3<f64>,
    inertia: &Matrix3<f64>,
) -> Option<(IsometryMatrix3<f64>, Shape)> {
    if mass.is_nan() || mass <= 0.0 || inertia_problem(inertia).is_some() {
        return None;
    }
    let eigen = SymmetricEigen::new(*inertia);
    let mut axes = eigen.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    let i = eigen.eigenvalues;
    let edge = |a: usize, b: usize, c: usize| (6.0 * (i[b] + i[c] - i[a]).max(0.0) / mass).sqrt();
    let half_extents = [
        edge(0, 1, 2) / 2.0,
        edge(1, 0, 2) / 2.0,
        edge(2, 0, 1) / 2.0,
    ];
    if half_extents.iter().all(|h| *h <= 0.0) {
        return None;
    }
    let rotation = Rotation3::from_matrix_unchecked(axes);
    Some((
        IsometryMatrix3::from_parts(Translation3::from(com), rotation),
        Shape::Box { half_extents },
    ))
}
