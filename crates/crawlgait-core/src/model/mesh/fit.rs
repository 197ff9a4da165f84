//! The smallest bounding primitive of a point set: boxes in the points' own and principal axes, cylinders on those axes.

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector2, Vector3};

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

pub(super) fn finite_vector(v: &Vector3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// The box containing `points` whose axes are the columns of `frame`.
pub(super) fn box_in_frame(points: &[Vector3<f64>], frame: &Matrix3<f64>) -> Option<FittedShape> {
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
pub(super) fn principal_frame(points: &[Vector3<f64>]) -> Option<Matrix3<f64>> {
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
pub(super) fn cylinder_in_frame(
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
pub(super) fn enclosing_circle_centre(points: &[Vector2<f64>]) -> Option<Vector2<f64>> {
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
pub(super) struct Circle {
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
pub(super) fn convex_hull(mut points: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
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
pub(super) fn push_hull(chain: &mut Vec<Vector2<f64>>, p: Vector2<f64>) {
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
pub(super) fn shuffle<T>(items: &mut [T]) {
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
