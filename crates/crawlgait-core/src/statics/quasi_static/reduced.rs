//! The small solve of the working-set method ([`super::sliding`]): the equality-constrained
//! least-squares problem of one working set, by the null-space method.

use nalgebra::Vector3;

use super::conic::tangent_basis;
use super::{Contact, StaticsScratch};
use crate::kinematics::jacobian::BASE_DOF;

/// The problem data of one pose, dense and row major (`m = 3 n`). Kept in [`StaticsScratch`]
/// and refilled per pose, so that its buffers are allocated once per thread.
#[derive(Debug, Clone, Default)]
pub(crate) struct Problem {
    pub(super) m: usize,
    pub(super) mu: f64,
    /// `H = B^T B + eps I`, m x m.
    pub(super) hessian: Vec<f64>,
    /// `q = B^T c`, m.
    pub(super) linear: Vec<f64>,
    /// `A`, 6 x m.
    pub(super) balance: Vec<f64>,
    /// `b`, 6.
    pub(super) rhs: [f64; BASE_DOF],
    /// `||c||^2`.
    pub(super) constant: f64,
    pub(super) normals: Vec<Vector3<f64>>,
    pub(super) tangents: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Lower Cholesky factor of `H` (row major), computed on the first certificate.
    pub(super) factor: Vec<f64>,
    /// Whether `factor` holds this pose's factor (`Some(false)`: `H` is not positive definite).
    pub(super) factored: Option<bool>,
    /// Buffers of [`solve_reduced`], reused across the solves of one pose.
    pub(super) work: ReducedWork,
}

impl Problem {
    /// Fills the problem of `contacts` from the assembled `scratch` (its own buffers resized if
    /// the size changed).
    pub(super) fn fill(&mut self, contacts: &[Contact], mu: f64, scratch: &StaticsScratch) {
        let m = 3 * contacts.len();
        let nq = scratch.nq;
        if self.m != m || self.hessian.len() != m * m {
            *self = Self {
                m,
                hessian: vec![0.0; m * m],
                linear: vec![0.0; m],
                balance: vec![0.0; BASE_DOF * m],
                factor: vec![0.0; m * m],
                work: ReducedWork::new(m),
                ..Self::default()
            };
        }
        self.mu = mu;
        self.factored = None;
        let eps = scratch.regularization;
        // B is column major: column k (the torques of force component k) is contiguous.
        let b = scratch.weighted_map.as_slice();
        let column = |k: usize| &b[k * nq..(k + 1) * nq];
        for i in 0..m {
            let bi = column(i);
            for j in 0..=i {
                let v = dot(bi, column(j));
                self.hessian[i * m + j] = v;
                self.hessian[j * m + i] = v;
            }
            self.hessian[i * m + i] += eps;
            self.linear[i] = dot(bi, scratch.weighted_gravity.as_slice());
        }
        for i in 0..BASE_DOF {
            for k in 0..m {
                self.balance[i * m + k] = scratch.balance[(i, k)];
            }
        }
        for (i, r) in self.rhs.iter_mut().enumerate() {
            *r = scratch.gravity[i];
        }
        self.constant = scratch.weighted_gravity.norm_squared();
        self.normals.clear();
        self.normals
            .extend(contacts.iter().map(|c| c.normal.into_inner()));
        self.tangents.clear();
        self.tangents
            .extend(contacts.iter().map(|c| tangent_basis(&c.normal)));
    }
}

/// One column of the working-set basis: contact `contact`, world direction `u` (unit).
#[derive(Debug, Clone, Copy)]
pub(super) struct Column {
    pub(super) contact: usize,
    pub(super) u: Vector3<f64>,
    /// Curvature added to the reduced Hessian's diagonal (sliding contacts' `u2`).
    pub(super) curvature: f64,
}

/// The reduced solve's factorisation, kept to read the balance multiplier off a gradient.
#[derive(Debug, Clone)]
pub(super) struct Reduced {
    pub(super) k: usize,
    /// Householder vectors, `k` entries each (zero above their index), one after the other.
    reflectors: Vec<f64>,
    /// Their `beta = 2 / v.v`.
    betas: [f64; BASE_DOF],
    /// R (6 x 6 upper, row major) of `(A P)^T = Q R`.
    r: [[f64; BASE_DOF]; BASE_DOF],
}

impl Reduced {
    fn reflector(&self, j: usize) -> &[f64] {
        &self.reflectors[j * self.k..(j + 1) * self.k]
    }

    /// `x <- Q^T x`.
    fn apply_qt(&self, x: &mut [f64]) {
        for j in 0..BASE_DOF {
            reflect(self.reflector(j), self.betas[j], j, x);
        }
    }

    /// `x <- Q x`.
    fn apply_q(&self, x: &mut [f64]) {
        for j in (0..BASE_DOF).rev() {
            reflect(self.reflector(j), self.betas[j], j, x);
        }
    }

    /// Least-squares balance multiplier of a reduced gradient `g` (`(A P)^T lambda ~ g`);
    /// `g` is overwritten.
    pub(super) fn multiplier(&self, g: &mut [f64]) -> [f64; BASE_DOF] {
        self.apply_qt(g);
        let mut lambda = [0.0; BASE_DOF];
        for i in (0..BASE_DOF).rev() {
            let mut s = g[i];
            for j in (i + 1)..BASE_DOF {
                s -= self.r[i][j] * lambda[j];
            }
            lambda[i] = s / self.r[i][i];
        }
        lambda
    }
}

/// `x <- (I - beta v v^T) x`, `v` zero above `start`.
fn reflect(v: &[f64], beta: f64, start: usize, x: &mut [f64]) {
    let (v, x) = (&v[start..], &mut x[start..v.len()]);
    let s = beta * dot(v, x);
    axpy(-s, v, x);
}

/// `a . b` over the shorter of the two. Four partial sums, so that the products need not wait
/// for one another: a single running sum makes every addition wait for the one before it, and
/// the compiler may not reorder floating-point additions to avoid that. The result differs from
/// the sequential sum only by rounding.
#[inline]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (a4.remainder(), b4.remainder());
    let mut acc = [0.0f64; 4];
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ar.iter().zip(br) {
        s += x * y;
    }
    s
}

/// `y += a x`.
#[inline]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Buffers of [`solve_reduced`] for up to `m` columns (no allocation inside a solve but the
/// returned forces and factorisation).
#[derive(Debug, Clone, Default)]
pub(super) struct ReducedWork {
    /// `T = H P`, m x k column major.
    t: Vec<f64>,
    /// The reduced Hessian, k x k row major, then `Q^T Hr Q` (the lower triangle only).
    hessian: Vec<f64>,
    /// `(A P)^T`, column major (6 columns of k).
    x: Vec<f64>,
    /// `p` and `w` of the two-sided update, k.
    pub(super) p: Vec<f64>,
    /// The reduced linear term, then the solution `y`, k.
    y: Vec<f64>,
    /// The trailing block's Cholesky factor, (k - 6)^2.
    factor: Vec<f64>,
}

impl ReducedWork {
    pub(super) fn new(m: usize) -> Self {
        Self {
            t: vec![0.0; m * m],
            hessian: vec![0.0; m * m],
            x: vec![0.0; BASE_DOF * m],
            p: vec![0.0; m],
            y: vec![0.0; m],
            factor: vec![0.0; m * m],
        }
    }
}

/// Minimises `1/2 y^T (P^T H P + C) y - (P^T q)^T y` subject to `A P y = b`; returns `f = P y`
/// and the factorisation, or `None` when `A P` is rank deficient or the reduced Hessian is not
/// positive definite.
pub(super) fn solve_reduced(
    problem: &mut Problem,
    columns: &[Column],
) -> Option<(Vec<f64>, Reduced)> {
    let k = columns.len();
    let m = problem.m;
    if k < BASE_DOF || k > m {
        return None;
    }
    let work = &mut problem.work;
    let hessian = &problem.hessian;
    // T = H P (m x k, column major: column b is H's three rows of its contact, H symmetric,
    // combined by u_b), then Hr = P^T T + C (k x k, symmetric), its lower triangle only: the
    // only part the two-sided update below and the trailing Cholesky factor read.
    let t = &mut work.t[..m * k];
    for (t_col, col) in t.chunks_exact_mut(m).zip(columns) {
        let c3 = 3 * col.contact;
        let (h0, h1, h2) = (
            &hessian[c3 * m..(c3 + 1) * m],
            &hessian[(c3 + 1) * m..(c3 + 2) * m],
            &hessian[(c3 + 2) * m..(c3 + 3) * m],
        );
        let u = col.u;
        for (((ti, a), b), c) in t_col.iter_mut().zip(h0).zip(h1).zip(h2) {
            *ti = a * u.x + b * u.y + c * u.z;
        }
    }
    let hr = &mut work.hessian[..k * k];
    for (a, ca) in columns.iter().enumerate() {
        let c3 = 3 * ca.contact;
        for b in 0..=a {
            let tb = &t[b * m + c3..b * m + c3 + 3];
            let v = ca.u.x * tb[0] + ca.u.y * tb[1] + ca.u.z * tb[2];
            hr[a * k + b] = v;
        }
        hr[a * k + a] += ca.curvature;
    }
    let y = &mut work.y[..k];
    for (yj, col) in y.iter_mut().zip(columns) {
        let c3 = 3 * col.contact;
        *yj = col.u.x * problem.linear[c3]
            + col.u.y * problem.linear[c3 + 1]
            + col.u.z * problem.linear[c3 + 2];
    }
    // X = (A P)^T, k x 6, column major.
    let x = &mut work.x[..BASE_DOF * k];
    let mut scale = 0.0f64;
    for (i, x_col) in x.chunks_exact_mut(k).enumerate() {
        let row = &problem.balance[i * m..(i + 1) * m];
        for (xj, col) in x_col.iter_mut().zip(columns) {
            let c3 = 3 * col.contact;
            *xj = row[c3] * col.u.x + row[c3 + 1] * col.u.y + row[c3 + 2] * col.u.z;
            scale = scale.max(xj.abs());
        }
    }
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    // Householder QR of X.
    let mut reduced = Reduced {
        k,
        reflectors: vec![0.0; BASE_DOF * k],
        betas: [0.0; BASE_DOF],
        r: [[0.0; BASE_DOF]; BASE_DOF],
    };
    for j in 0..BASE_DOF {
        let (done, rest) = x.split_at_mut((j + 1) * k);
        let xj = &mut done[j * k..];
        let norm = dot(&xj[j..], &xj[j..]).sqrt();
        if norm <= 1e-12 * scale {
            return None;
        }
        let alpha = if xj[j] > 0.0 { -norm } else { norm };
        let v = &mut reduced.reflectors[j * k..(j + 1) * k];
        v[j] = xj[j] - alpha;
        v[(j + 1)..].copy_from_slice(&xj[(j + 1)..]);
        let vv = dot(&v[j..], &v[j..]);
        let beta = if vv > 0.0 { 2.0 / vv } else { 0.0 };
        reduced.betas[j] = beta;
        reflect(v, beta, j, xj);
        for col in rest.chunks_exact_mut(k) {
            reflect(v, beta, j, col);
        }
        for (i, row) in reduced.r.iter_mut().enumerate().take(j + 1) {
            row[j] = xj[i];
        }
    }
    // M = Q^T Hr Q, two-sided, one reflector at a time (M stays symmetric), on the lower
    // triangle only, the only part read afterwards:
    // p = beta M v; w = p - (beta/2)(v.p) v; M -= v w^T + w v^T.
    let p = &mut work.p[..k];
    for j in 0..BASE_DOF {
        let v = &reduced.reflectors[j * k..(j + 1) * k];
        let beta = reduced.betas[j];
        // p = M v from the lower triangle: row i (i >= j, else v_i = 0 and the row's lower
        // part meets only zeros of v) gives p_i its columns j..=i and, through symmetry,
        // gives every p_c (c < i) the term M_ic v_i.
        p.fill(0.0);
        for i in j..k {
            let row = &hr[i * k..i * k + i + 1];
            let vi = v[i];
            let s = dot(&row[j..], &v[j..=i]);
            axpy(vi, &row[..i], &mut p[..i]);
            p[i] += s;
        }
        for pi in p.iter_mut() {
            *pi *= beta;
        }
        let half = 0.5 * beta * dot(&v[j..], &p[j..]);
        axpy(-half, &v[j..], &mut p[j..]);
        // Rows above j lose nothing on their lower part (v is zero there).
        for i in j..k {
            let row = &mut hr[i * k..i * k + i + 1];
            axpy(-v[i], &p[..=i], row);
            axpy(-p[i], &v[j..=i], &mut row[j..]);
        }
    }
    reduced.apply_qt(y);
    // u = R^{-T} b (R^T lower triangular) into y[..6].
    let mut u = [0.0; BASE_DOF];
    for i in 0..BASE_DOF {
        let mut s = problem.rhs[i];
        for l in 0..i {
            s -= reduced.r[l][i] * u[l];
        }
        u[i] = s / reduced.r[i][i];
    }
    // M22 w = qt2 - M21 u, Cholesky in place on the trailing block.
    let n2 = k - BASE_DOF;
    let (y1, rhs2) = y.split_at_mut(BASE_DOF);
    for (i, ri) in rhs2.iter_mut().enumerate() {
        let row = &hr[(BASE_DOF + i) * k..(BASE_DOF + i) * k + BASE_DOF];
        *ri -= dot(row, &u);
    }
    y1.copy_from_slice(&u);
    // The trailing block's lower triangle (the factorisation reads no other part).
    let l2 = &mut work.factor[..n2 * n2];
    for i in 0..n2 {
        let row = &hr[(BASE_DOF + i) * k + BASE_DOF..(BASE_DOF + i) * k + BASE_DOF + i + 1];
        l2[i * n2..i * n2 + i + 1].copy_from_slice(row);
    }
    for j in 0..n2 {
        let row_j = &mut l2[j * n2..(j + 1) * n2];
        let d = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        row_j[j] = d;
        for i in (j + 1)..n2 {
            let (upper, lower) = l2.split_at_mut(i * n2);
            let lj = &upper[j * n2..j * n2 + j];
            let li = &mut lower[..n2];
            let s = li[j] - dot(&li[..j], lj);
            li[j] = s / d;
        }
    }
    for i in 0..n2 {
        let row = &l2[i * n2..i * n2 + i];
        let s = rhs2[i] - dot(row, &rhs2[..i]);
        rhs2[i] = s / l2[i * n2 + i];
    }
    for i in (0..n2).rev() {
        let mut s = rhs2[i];
        for l in (i + 1)..n2 {
            s -= l2[l * n2 + i] * rhs2[l];
        }
        rhs2[i] = s / l2[i * n2 + i];
    }
    reduced.apply_q(y);
    let mut f = vec![0.0; m];
    for (col, yj) in columns.iter().zip(y.iter()) {
        for l in 0..3 {
            f[3 * col.contact + l] += yj * col.u[l];
        }
    }
    f.iter().all(|v| v.is_finite()).then_some((f, reduced))
}
