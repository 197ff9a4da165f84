//! The small solve of the working-set method ([`super::sliding`]): the equality-constrained
//! least-squares problem of one working set, by the null-space method.

use nalgebra::Vector3;

use super::conic::tangent_basis;
use super::{Contact, StaticsScratch};
use crate::kinematics::jacobian::BASE_DOF;

/// The problem data of one pose, dense and row major (`m = 3 n`). Kept in [`StaticsScratch`]
/// and refilled per pose, so that its buffers are allocated once per thread.
///
/// A contact's force moves only the motors between the root and its body, so `H = B^T B` is
/// block diagonal over *groups* of contacts whose motors overlap (the Nao: both legs, through
/// the shared hip yaw-pitch motor; each forearm alone). Every product below keeps to the
/// blocks; the entries between groups are exact zeros.
#[derive(Debug, Clone, Default)]
pub(crate) struct Problem {
    pub(super) m: usize,
    pub(super) mu: f64,
    /// `H = B^T B + eps I`, m x m (zero between groups).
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
    /// Each contact's group (contacts of one group share a motor, directly or through others).
    pub(super) groups: Vec<usize>,
    /// The number of groups.
    pub(super) group_count: usize,
    /// The force components (rows of `H`) in group order, and where each group's start
    /// (`group_count + 1` offsets).
    pub(super) group_rows: Vec<usize>,
    pub(super) group_offsets: Vec<usize>,
    /// Per group, the Cholesky factor of its block of `H` (lower, row major, one block after the
    /// other in group order), computed on the first certificate.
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
        let n = contacts.len();
        let m = 3 * n;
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
        // Each column's rows from its first to its last nonzero (empty: (0, 0)), and each
        // contact's hull of its three.
        let work = &mut self.work;
        work.support.clear();
        work.support.extend((0..m).map(|k| {
            let col = column(k);
            match col.iter().position(|v| *v != 0.0) {
                Some(lo) => {
                    let hi = col.iter().rposition(|v| *v != 0.0).map_or(lo, |i| i + 1);
                    (lo, hi)
                }
                None => (0, 0),
            }
        }));
        let hull = |c: usize| {
            let s = &work.support[3 * c..3 * c + 3];
            let lo = s.iter().filter(|r| r.0 < r.1).map(|r| r.0).min();
            let hi = s.iter().map(|r| r.1).max().unwrap_or(0);
            lo.map_or((0, 0), |lo| (lo, hi))
        };
        let contact_rows: Vec<(usize, usize)> = (0..n).map(hull).collect();
        // Groups: contacts joined when their motor rows overlap (union-find).
        let parent = &mut work.parent;
        parent.clear();
        parent.extend(0..n);
        fn root(parent: &mut [usize], mut c: usize) -> usize {
            while parent[c] != c {
                parent[c] = parent[parent[c]];
                c = parent[c];
            }
            c
        }
        for c in 0..n {
            for d in 0..c {
                // Overlapping row ranges (a superset of sharing a nonzero row: grouping more
                // than needed costs time, never exactness).
                let ((lc, hc), (ld, hd)) = (contact_rows[c], contact_rows[d]);
                if lc.max(ld) < hc.min(hd) {
                    let (rc, rd) = (root(parent, c), root(parent, d));
                    parent[rc.max(rd)] = rc.min(rd);
                }
            }
        }
        self.groups.clear();
        self.group_count = 0;
        let mut label = vec![usize::MAX; n];
        for c in 0..n {
            let r = root(parent, c);
            if label[r] == usize::MAX {
                label[r] = self.group_count;
                self.group_count += 1;
            }
            self.groups.push(label[r]);
        }
        self.group_rows.clear();
        self.group_offsets.clear();
        for g in 0..self.group_count {
            self.group_offsets.push(self.group_rows.len());
            self.group_rows
                .extend((0..m).filter(|&i| self.groups[i / 3] == g));
        }
        self.group_offsets.push(m);
        // H within the groups (zero between them), q.
        self.hessian.fill(0.0);
        let support = &self.work.support;
        for g in 0..self.group_count {
            let rows = &self.group_rows[self.group_offsets[g]..self.group_offsets[g + 1]];
            for (a, &i) in rows.iter().enumerate() {
                let bi = column(i);
                let (li, hi) = support[i];
                for &j in &rows[..=a] {
                    let (lj, hj) = support[j];
                    let (lo, up) = (li.max(lj), hi.min(hj));
                    if lo < up {
                        let v = dot(&bi[lo..up], &column(j)[lo..up]);
                        self.hessian[i * m + j] = v;
                        self.hessian[j * m + i] = v;
                    }
                }
                self.hessian[i * m + i] += eps;
            }
        }
        let gravity = scratch.weighted_gravity.as_slice();
        for (i, qi) in self.linear.iter_mut().enumerate() {
            let (li, hi) = support[i];
            *qi = if li < hi {
                dot(&column(i)[li..hi], &gravity[li..hi])
            } else {
                0.0
            };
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

    /// The contacts in group order (the order of [`super::sliding`]'s basis columns).
    pub(super) fn contacts_by_group(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.group_count)
            .flat_map(move |g| (0..self.groups.len()).filter(move |&c| self.groups[c] == g))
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

/// What a reduced solve leaves besides the forces: the balance multiplier of its optimality
/// conditions, `P^T (H f - q) + C y = (A P)^T lambda`.
#[derive(Debug, Clone)]
pub(super) struct Reduced {
    pub(super) k: usize,
    /// The balance multiplier `lambda` (6).
    pub(super) lambda: [f64; BASE_DOF],
}

/// `a += s u v^T` on the lower triangle.
#[inline]
fn outer_add(
    a: &mut [[f64; BASE_DOF]; BASE_DOF],
    u: &[f64; BASE_DOF],
    v: &[f64; BASE_DOF],
    s: f64,
) {
    for i in 0..BASE_DOF {
        let ui = s * u[i];
        for j in 0..=i {
            a[i][j] += ui * v[j];
        }
    }
}

#[inline]
fn dot_6(a: &[f64; BASE_DOF], b: &[f64; BASE_DOF]) -> f64 {
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5])
}

/// `target -= sum_j weights[j] columns[j]`.
fn subtract_combination(
    target: &mut [f64; BASE_DOF],
    columns: &[[f64; BASE_DOF]],
    weights: &[f64],
) {
    for (column, weight) in columns.iter().zip(weights) {
        for (t, c) in target.iter_mut().zip(column) {
            *t -= c * weight;
        }
    }
}

/// In-place lower Cholesky factor of a 6 x 6 matrix given by its lower triangle; false if a
/// pivot is not positive and finite.
fn cholesky_6(a: &mut [[f64; BASE_DOF]; BASE_DOF]) -> bool {
    for j in 0..BASE_DOF {
        let mut d = a[j][j];
        for l in 0..j {
            d -= a[j][l] * a[j][l];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[j][j] = d;
        for i in (j + 1)..BASE_DOF {
            let mut s = a[i][j];
            for l in 0..j {
                s -= a[i][l] * a[j][l];
            }
            a[i][j] = s / d;
        }
    }
    true
}

/// `x <- (L L^T)^{-1} x` with `L` from [`cholesky_6`].
fn solve_6(l: &[[f64; BASE_DOF]; BASE_DOF], x: &mut [f64; BASE_DOF]) {
    for i in 0..BASE_DOF {
        let mut s = x[i];
        for j in 0..i {
            s -= l[i][j] * x[j];
        }
        x[i] = s / l[i][i];
    }
    for i in (0..BASE_DOF).rev() {
        let mut s = x[i];
        for j in (i + 1)..BASE_DOF {
            s -= l[j][i] * x[j];
        }
        x[i] = s / l[i][i];
    }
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

/// Buffers of [`solve_reduced`] and [`Problem::fill`] for up to `m` columns (no allocation
/// inside a solve but the returned forces and `X`).
#[derive(Debug, Clone, Default)]
pub(super) struct ReducedWork {
    /// The reduced Hessian `K`, k x k row major, its groups' diagonal blocks only (lower
    /// triangle), then their Cholesky factors.
    hessian: Vec<f64>,
    /// `W = L^{-1} X^T`, k rows of 6.
    w: Vec<[f64; BASE_DOF]>,
    /// `X^T = (A P)^T`, k rows of 6.
    x: Vec<[f64; BASE_DOF]>,
    /// A scratch vector of `m` (the certificate's triangular solve).
    pub(super) p: Vec<f64>,
    /// The reduced linear term, then the solution `y`, k.
    y: Vec<f64>,
    /// A correction of `y`, k.
    t: Vec<f64>,
    /// The certificate's gradient and residual, m.
    pub(super) gradient: Vec<f64>,
    pub(super) residual: Vec<f64>,
    /// Each force component's first and last-plus-one nonzero row of `B`.
    support: Vec<(usize, usize)>,
    /// Union-find parents of the contacts while grouping.
    parent: Vec<usize>,
}

impl ReducedWork {
    pub(super) fn new(m: usize) -> Self {
        Self {
            hessian: vec![0.0; m * m],
            w: vec![[0.0; BASE_DOF]; m],
            x: vec![[0.0; BASE_DOF]; m],
            p: vec![0.0; m],
            y: vec![0.0; m],
            t: vec![0.0; m],
            gradient: vec![0.0; m],
            residual: vec![0.0; m],
            support: Vec::with_capacity(m),
            parent: Vec::with_capacity(m / 3),
        }
    }
}

/// The groups of `columns` as index ranges (columns come in group order).
fn group_ranges<'a>(
    groups: &'a [usize],
    columns: &'a [Column],
) -> impl Iterator<Item = (usize, usize)> + 'a {
    let k = columns.len();
    let mut start = 0;
    std::iter::from_fn(move || {
        if start >= k {
            return None;
        }
        let g = groups[columns[start].contact];
        let mut end = start + 1;
        while end < k && groups[columns[end].contact] == g {
            end += 1;
        }
        let range = (start, end);
        start = end;
        Some(range)
    })
}

/// `x <- L^{-1} x` on the block `[s, e)` of the blockwise factor `l` (k x k row major).
#[inline]
fn forward(l: &[f64], k: usize, s: usize, e: usize, x: &mut [f64]) {
    for i in s..e {
        let v = x[i] - dot(&l[i * k + s..i * k + i], &x[s..i]);
        x[i] = v / l[i * k + i];
    }
}

/// `x <- L^{-T} x` on the block `[s, e)`.
#[inline]
fn backward(l: &[f64], k: usize, s: usize, e: usize, x: &mut [f64]) {
    for i in (s..e).rev() {
        let xi = x[i] / l[i * k + i];
        x[i] = xi;
        for j in s..i {
            x[j] -= l[i * k + j] * xi;
        }
    }
}

/// Minimises `1/2 y^T (P^T H P + C) y - (P^T q)^T y` subject to `A P y = b` (`columns` in
/// group order, see [`Problem::contacts_by_group`]); returns `f = P y` and `X = A P`, or `None`
/// when `A P` is rank deficient or the reduced Hessian is not positive definite.
///
/// The range-space method on the block structure: `K = P^T H P + C` is block diagonal over the
/// contact groups, so it is factored block by block (`K = L L^T`), then `W = L^{-1} X^T`, the
/// 6 x 6 Schur complement `S = W^T W`, the multiplier `S lambda = b - X K^{-1} g` and
/// `y = K^{-1} (g + X^T lambda)`, with one step of refinement on the balance. The directions
/// that only the tiny Tikhonov term sees (two contacts of one body squeezing each other) are
/// nearly singular in `K` but carry no wrench (`X s = 0`) and no torque, so neither the balance
/// nor the torques inherit `K`'s conditioning; the refinement takes up the rest of the
/// cancellation that makes the closed form ([`super::closed_form`]) use the null-space method,
/// and every accepted answer has its balance checked below
/// [`super::EQUILIBRIUM_TOLERANCE`] (the tests compare this solve with a dense one of the KKT
/// system). Half the instructions of the null-space method with a Householder QR of `(A P)^T`
/// that it replaces (24 k against 50 k a solve by callgrind on a Table 1 row), which updated
/// the whole reduced Hessian on both sides.
pub(super) fn solve_reduced(
    problem: &mut Problem,
    columns: &[Column],
) -> Option<(Vec<f64>, Reduced)> {
    let k = columns.len();
    let m = problem.m;
    if k < BASE_DOF || k > m {
        return None;
    }
    let ReducedWork {
        hessian: k_buffer,
        w: w_buffer,
        x: x_buffer,
        y: y_buffer,
        t: t_buffer,
        ..
    } = &mut problem.work;
    let hessian = &problem.hessian;
    let groups = &problem.groups;
    let kk = &mut k_buffer[..k * k];
    // K's diagonal blocks (lower triangle), factored in place.
    for (s, e) in group_ranges(groups, columns) {
        for a in s..e {
            let ca = columns[a];
            let c3 = 3 * ca.contact;
            let rows = [
                &hessian[c3 * m..(c3 + 1) * m],
                &hessian[(c3 + 1) * m..(c3 + 2) * m],
                &hessian[(c3 + 2) * m..(c3 + 3) * m],
            ];
            for b in s..=a {
                let cb = columns[b];
                let d3 = 3 * cb.contact;
                let along =
                    |row: &[f64]| row[d3] * cb.u.x + row[d3 + 1] * cb.u.y + row[d3 + 2] * cb.u.z;
                kk[a * k + b] =
                    ca.u.x * along(rows[0]) + ca.u.y * along(rows[1]) + ca.u.z * along(rows[2]);
            }
            kk[a * k + a] += ca.curvature;
        }
        for j in s..e {
            let d = kk[j * k + j] - dot(&kk[j * k + s..j * k + j], &kk[j * k + s..j * k + j]);
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let d = d.sqrt();
            kk[j * k + j] = d;
            for i in (j + 1)..e {
                let (upper, lower) = kk.split_at_mut(i * k);
                let v = lower[j] - dot(&lower[s..j], &upper[j * k + s..j * k + j]);
                lower[j] = v / d;
            }
        }
    }
    let kk = &k_buffer[..k * k];
    // X^T = (A P)^T (k rows of 6), and W = L^{-1} X^T.
    let x = &mut x_buffer[..k];
    let mut scale = 0.0f64;
    for (xj, col) in x.iter_mut().zip(columns) {
        let c3 = 3 * col.contact;
        for (i, xji) in xj.iter_mut().enumerate() {
            let row = &problem.balance[i * m + c3..i * m + c3 + 3];
            *xji = row[0] * col.u.x + row[1] * col.u.y + row[2] * col.u.z;
            scale = scale.max(xji.abs());
        }
    }
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let w = &mut w_buffer[..k];
    let mut schur = [[0.0; BASE_DOF]; BASE_DOF];
    for (s, e) in group_ranges(groups, columns) {
        for i in s..e {
            let mut v = x[i];
            let row = &kk[i * k..i * k + i];
            for j in s..i {
                let (lij, wj) = (row[j], &w[j]);
                for r in 0..BASE_DOF {
                    v[r] -= lij * wj[r];
                }
            }
            let d = 1.0 / kk[i * k + i];
            for vr in v.iter_mut() {
                *vr *= d;
            }
            w[i] = v;
            outer_add(&mut schur, &v, &v, 1.0);
        }
    }
    // S = W^T W (6 x 6), factored.
    let diagonal: [f64; BASE_DOF] = std::array::from_fn(|i| schur[i][i]);
    let largest = diagonal.iter().fold(0.0f64, |a, b| a.max(*b));
    if !cholesky_6(&mut schur) {
        return None;
    }
    // A pivot far below its diagonal: the balance rows are (nearly) dependent on this basis.
    for i in 0..BASE_DOF {
        if schur[i][i] * schur[i][i] <= 1e-24 * diagonal[i].max(1e-300 * largest) {
            return None;
        }
    }
    // z = L^{-1} g, lambda = S^{-1} (b - W^T z), y = L^{-T} (z + W lambda).
    let y = &mut y_buffer[..k];
    for (yj, col) in y.iter_mut().zip(columns) {
        let c3 = 3 * col.contact;
        *yj = col.u.x * problem.linear[c3]
            + col.u.y * problem.linear[c3 + 1]
            + col.u.z * problem.linear[c3 + 2];
    }
    for (s, e) in group_ranges(groups, columns) {
        forward(kk, k, s, e, y);
    }
    let mut lambda = problem.rhs;
    subtract_combination(&mut lambda, w, y);
    solve_6(&schur, &mut lambda);
    for (yj, wj) in y.iter_mut().zip(w.iter()) {
        *yj += dot_6(wj, &lambda);
    }
    for (s, e) in group_ranges(groups, columns) {
        backward(kk, k, s, e, y);
    }
    // One step of refinement on the balance: y += K^{-1} X^T S^{-1} (b - X y).
    let mut residual = problem.rhs;
    subtract_combination(&mut residual, x, y);
    solve_6(&schur, &mut residual);
    for (l, r) in lambda.iter_mut().zip(&residual) {
        *l += r;
    }
    let t = &mut t_buffer[..k];
    for (tj, wj) in t.iter_mut().zip(w.iter()) {
        *tj = dot_6(wj, &residual);
    }
    for (s, e) in group_ranges(groups, columns) {
        backward(kk, k, s, e, t);
    }
    for (yj, tj) in y.iter_mut().zip(t.iter()) {
        *yj += tj;
    }
    let mut f = vec![0.0; m];
    for (col, yj) in columns.iter().zip(y.iter()) {
        for l in 0..3 {
            f[3 * col.contact + l] += yj * col.u[l];
        }
    }
    f.iter()
        .all(|v| v.is_finite())
        .then_some((f, Reduced { k, lambda }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::nao;
    use nalgebra::{DMatrix, DVector, Point3, Unit};

    /// A deterministic uniform generator on [-1, 1).
    fn generator(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// Eight contacts on three limbs with the Nao's motor rows: the legs share one row (the
    /// folded hip yaw-pitch), the arms none. Each contact's columns are nonzero on its limb's
    /// rows only; contacts 2-3 (and 6-7) sit on one rigid body, so their squeeze is free for the
    /// objective, as on the Nao's forearms.
    fn problem(seed: u64, eps: f64) -> (Problem, StaticsScratch, DMatrix<f64>) {
        let model = nao::nao();
        let n = 8;
        let m = 3 * n;
        let nq = model.nq();
        let mut uniform = generator(seed);
        let mut scratch = StaticsScratch::new(&model, n);
        let rows = |c: usize| match c {
            0 | 1 => 2..8,
            4 | 5 => 2..14,
            2 | 3 => 14..19,
            _ => 20..25,
        };
        let mut b = DMatrix::zeros(nq, m);
        for c in 0..n {
            for k in 3 * c..3 * c + 3 {
                for r in rows(c) {
                    // The right leg's columns skip the left leg's own rows (2 is shared).
                    if (4..6).contains(&c) && (3..8).contains(&r) {
                        continue;
                    }
                    b[(r, k)] = uniform();
                }
            }
        }
        // Contacts 3 and 7 are 2 and 6 moved along x on the same body: their x columns differ
        // from their partners' by nothing, so pushing one and pulling the other costs no torque.
        for (a, c) in [(2, 3), (6, 7)] {
            let column = b.column(3 * a).clone_owned();
            b.set_column(3 * c, &column);
        }
        scratch.weighted_map.copy_from(&b);
        for j in 0..nq {
            scratch.weighted_gravity[j] = uniform();
        }
        for i in 0..BASE_DOF {
            scratch.gravity[i] = 10.0 * uniform();
            for k in 0..m {
                scratch.balance[(i, k)] = uniform();
            }
        }
        // The squeeze carries no wrench either: the balance columns agree like the maps'.
        for (a, c) in [(2, 3), (6, 7)] {
            let column = scratch.balance.column(3 * a).clone_owned();
            scratch.balance.set_column(3 * c, &column);
        }
        scratch.regularization = eps;
        let contacts: Vec<Contact> = (0..n)
            .map(|c| Contact {
                name: format!("c{c}"),
                body: 0,
                point: Point3::origin(),
                normal: Unit::new_normalize(Vector3::z()),
            })
            .collect();
        let mut problem = Problem::default();
        problem.fill(&contacts, 0.7, &scratch);
        (problem, scratch, b)
    }

    /// The groups are the limbs (the legs together through their shared row), and `H` is
    /// `B^T B + eps I` within them and exactly zero between them.
    #[test]
    fn the_hessian_is_block_diagonal_over_the_limbs() {
        let eps = 1e-6;
        let (problem, _, b) = problem(7, eps);
        assert_eq!(problem.group_count, 3);
        assert_eq!(problem.groups, [0, 0, 1, 1, 0, 0, 2, 2]);
        let dense = b.transpose() * &b + eps * DMatrix::identity(24, 24);
        let m = problem.m;
        for i in 0..m {
            for j in 0..m {
                let h = problem.hessian[i * m + j];
                if problem.groups[i / 3] == problem.groups[j / 3] {
                    assert!((h - dense[(i, j)]).abs() <= 1e-14 * (1.0 + dense[(i, j)].abs()));
                } else {
                    assert_eq!(h.to_bits(), 0.0f64.to_bits());
                    assert!(dense[(i, j)].abs() < 1e-15);
                }
            }
        }
    }

    /// The range-space solve meets the optimality conditions of the reduced problem
    /// (`K y - P^T q = (A P)^T lambda`, `A P y = b`) and agrees with a dense solve of its KKT
    /// system, for free and sliding contacts (with the cone's curvature), a dropped one, and a
    /// Tikhonov weight from moderate down to the default's 1e-10 (the squeeze nearly singular).
    #[test]
    fn the_range_space_solve_meets_the_kkt_conditions() {
        for (seed, eps) in [(1, 1e-4), (2, 1e-8), (3, 1e-10), (4, 1e-10), (5, 1e-12)] {
            let (mut problem, _, bmap) = problem(seed, eps);
            let mut uniform = generator(100 + seed);
            let mut columns = Vec::new();
            for c in problem.contacts_by_group().collect::<Vec<_>>() {
                match c % 4 {
                    // Free.
                    0 | 3 => {
                        for u in [Vector3::x(), Vector3::y(), Vector3::z()] {
                            columns.push(Column {
                                contact: c,
                                u,
                                curvature: 0.0,
                            });
                        }
                    }
                    // Sliding, with the tangent-plane column on every other contact.
                    1 => {
                        let angle = 3.0 * uniform();
                        let d = Vector3::new(angle.cos(), angle.sin(), 0.0);
                        let n = Vector3::z();
                        columns.push(Column {
                            contact: c,
                            u: (n + 0.7 * d).normalize(),
                            curvature: 0.0,
                        });
                        if c % 2 == 1 {
                            columns.push(Column {
                                contact: c,
                                u: n.cross(&d),
                                curvature: 0.5 * (1.0 + uniform()),
                            });
                        }
                    }
                    // Dropped.
                    _ => {}
                }
            }
            let k = columns.len();
            let m = problem.m;
            let (f, reduced) = solve_reduced(&mut problem, &columns).expect("solvable");
            // Dense reference: P (m x k), K, X, g.
            let mut p = DMatrix::zeros(m, k);
            for (j, col) in columns.iter().enumerate() {
                for l in 0..3 {
                    p[(3 * col.contact + l, j)] = col.u[l];
                }
            }
            let h = DMatrix::from_row_slice(m, m, &problem.hessian);
            let mut kk = p.transpose() * &h * &p;
            for (j, col) in columns.iter().enumerate() {
                kk[(j, j)] += col.curvature;
            }
            let a = DMatrix::from_row_slice(BASE_DOF, m, &problem.balance);
            let x = &a * &p;
            let g = p.transpose() * DVector::from_column_slice(&problem.linear);
            let b = DVector::from_column_slice(&problem.rhs);
            let y = p.transpose() * DVector::from_column_slice(&f);
            let lambda = DVector::from_column_slice(&reduced.lambda);
            let balance = (&x * &y - &b).norm();
            assert!(
                balance <= 1e-12 * b.norm(),
                "seed {seed}: balance residual {balance:e}"
            );
            let stationarity = (&kk * &y - &g - x.transpose() * &lambda).norm();
            let scale = g.norm() + (x.transpose() * &lambda).norm();
            assert!(
                stationarity <= 1e-9 * scale,
                "seed {seed}, eps {eps:e}: stationarity residual {stationarity:e} of {scale:e}"
            );
            // The dense KKT system, solved by LU: the same weighted torques (B P y), whatever
            // the nearly free squeeze does.
            let mut kkt = DMatrix::zeros(k + BASE_DOF, k + BASE_DOF);
            kkt.view_mut((0, 0), (k, k)).copy_from(&kk);
            kkt.view_mut((0, k), (k, BASE_DOF))
                .copy_from(&(-x.transpose()));
            kkt.view_mut((k, 0), (BASE_DOF, k)).copy_from(&x);
            let mut rhs = DVector::zeros(k + BASE_DOF);
            rhs.rows_mut(0, k).copy_from(&g);
            rhs.rows_mut(k, BASE_DOF).copy_from(&b);
            let reference = kkt.lu().solve(&rhs).expect("regular KKT system");
            let y_ref = reference.rows(0, k).clone_owned();
            let torques = &bmap * (&p * &y);
            let torques_ref = &bmap * (&p * &y_ref);
            let difference = (&torques - &torques_ref).norm();
            assert!(
                difference <= 1e-8 * (1.0 + torques_ref.norm()),
                "seed {seed}, eps {eps:e}: torques differ by {difference:e}"
            );
        }
    }
}
