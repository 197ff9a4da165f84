//! Exact active set with *sliding* contacts, certified by a duality-gap bound, before falling
//! back to the conic solver.
//!
//! # Why
//!
//! In most of the Nao's crawl poses (about three quarters of Table 1) friction binds at some toe
//! or forearm point: the optimum puts that contact on the surface of its friction cone. The
//! lift-off active set ([`super::active_set`]) cannot represent that state, and an interior-point
//! solve costs about ten times more than a handful of small dense solves.
//!
//! # The working set
//!
//! With `H = B^T B + eps I` and `q = B^T c` (the same objective as [`super::conic`]), every
//! contact is in one of three states:
//!
//! * *free*: `f_c` unconstrained (3 unknowns), its cone inactive;
//! * *dropped*: `f_c = 0` (the apex: the contact lifts off);
//! * *sliding* with unit slip direction `d` in the tangent plane: `f_c` restricted to the plane
//!   `(mu n - d) . f_c = 0` that touches the cone along the ray `n + mu d` (2 unknowns, along
//!   `u1 = (n + mu d) / |n + mu d|` and `u2 = n x d`).
//!
//! For a fixed working set the problem is an equality-constrained least-squares problem in the
//! `k` remaining unknowns `y` (`f = P y`, `P` orthonormal and block diagonal), solved in
//! `reduced` by the range-space method on the block structure of `H` (a contact's force moves
//! only its own limb's motors), with one step of refinement on the balance. The constraint
//! `||f_t|| <= mu f_n` is curved, so the slip directions are found by Newton's method on the
//! Lagrangian (sequential quadratic programming): each step solves the *tangent-plane* problem,
//! a sliding contact restricted to the plane `(mu n - d) . f_c = 0` with the cone's curvature
//! `gamma / ||f_t||` along `u2` in the reduced Hessian (`gamma >= 0` the plane's multiplier), and
//! reads the next `d = f_t / ||f_t||`, slip size and `gamma` off that answer alone; one small
//! solve per step, quadratic convergence. When the steps have converged (a rotation below
//! 3e-6 rad) or stop converging, one solve *on the cones* (each sliding contact on its ray
//! `n + mu d`) gives the feasible iterate, which must lower the objective (else a backtracking
//! search along the first step's rotation) and is then certified. Along a grid row the first
//! Newton step starts from the neighbour's directions, slip sizes and multipliers, each
//! extrapolated linearly from the two poses before, so a pose whose working set is unchanged
//! costs a few tangent-plane solves and one solve on the cones (3.1 solves a pose over Table 1,
//! 4.1 before the steps skipped their solves on the cones and started from the neighbour's
//! multipliers). States change as in a primal active-set method: a free or sliding contact that
//! pulls is dropped; a free contact outside its cone starts sliding; when the primal state is
//! settled, a sliding contact with `gamma < 0` is freed and a dropped contact whose multiplier is
//! outside the dual cone is added back. Iterations are capped; an uncertified run falls back to
//! Clarabel, so the heuristic parts can cost time, never correctness.
//!
//! The Newton steps are in the private module `newton`, the certificate in `certificate`, the
//! small solve in `reduced`.

use nalgebra::Vector3;

pub use super::certificate::CERTIFICATE_TOLERANCE_RELATIVE;
use super::certificate::certificate;
use super::newton::newton_directions;
use super::reduced::{Column, Problem, Reduced, solve_reduced};
use super::{Contact, EQUILIBRIUM_TOLERANCE, StaticsScratch};

/// Largest number of reduced solves in one working-set run.
pub const MAX_WORKING_SET_SOLVES: usize = 30;

/// Relative tolerance on the dual conditions that trigger a state change (`gamma < 0` of a
/// sliding contact, a dropped contact's multiplier outside the dual cone), against the size of
/// the gradient terms.
const DUAL_TRIGGER_RELATIVE: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum State {
    Free,
    Sliding,
    Dropped,
}

pub(super) fn force(f: &[f64], c: usize) -> Vector3<f64> {
    Vector3::new(f[3 * c], f[3 * c + 1], f[3 * c + 2])
}

/// Runs the working-set method from the closed-form forces in `scratch.forces` (assembled
/// problem, unmasked maps). On success writes the certified forces into `scratch.forces` and
/// returns the number of reduced solves; `None` (and `scratch.forces` untouched) otherwise.
/// `tolerance` is the cone tolerance in N.
///
/// Each accepted iterate is feasible for its working set: sliding contacts sit exactly on their
/// cone (the ray `n + mu d`). Newton steps on the slip directions (the tangent-plane problem with
/// the cone's curvature) propose new directions; the objective must decrease, else a
/// backtracking search on the first step's rotation.
///
/// With `start` and `record` holding a working set (of `contacts.len()` contacts), the run
/// starts from it instead of the closed-form forces (which then need not be computed).
/// `record`, if given, receives the final working set of a certified run and is cleared by a
/// failed one. `solves` counts the reduced solves (certified or not).
pub(crate) fn solve_working_set(
    contacts: &[Contact],
    mu: f64,
    tolerance: f64,
    scratch: &mut StaticsScratch,
    start: bool,
    record: Option<&mut WarmStart>,
    solves: &mut usize,
) -> Option<usize> {
    let n = contacts.len();
    if n == 0 {
        return None;
    }
    let mut problem = std::mem::take(&mut scratch.problem);
    problem.fill(contacts, mu, scratch);
    // The run's own working set, in buffers kept across poses.
    let mut set = std::mem::take(&mut scratch.working_set);
    match record.as_deref().filter(|w| start && w.fits(n)) {
        Some(warm) => {
            set.assign(warm);
            set.extrapolate();
        }
        None => {
            set.set_all_free(n);
            let f0: Vec<f64> = scratch.forces.as_slice().to_vec();
            for c in 0..n {
                classify(
                    &problem,
                    c,
                    &force(&f0, c),
                    tolerance,
                    &mut set.states,
                    &mut set.directions,
                    &mut set.slip,
                );
            }
        }
    }
    // Each run has its own budget of MAX_WORKING_SET_SOLVES; `solves` sums them.
    let mut run_solves = 0;
    let outcome = iterate(
        contacts,
        tolerance,
        scratch,
        &mut problem,
        &mut set,
        &mut run_solves,
    );
    *solves += run_solves;
    if let Some(record) = record {
        match outcome {
            Some(_) => record.advance(&set),
            None => record.clear(),
        }
    }
    scratch.problem = problem;
    scratch.working_set = set;
    outcome
}

/// A working set (each contact's state, slip direction and slip size) carried from one pose to
/// the next by [`super::solve_quasi_static_warm`]: neighbouring poses of a grid mostly share
/// their lifting and sliding contacts, and their slip directions differ little, so the
/// working-set method starts close to its answer. Empty (no start) after [`WarmStart::new`],
/// [`WarmStart::clear`] and a pose Clarabel could not solve; after one Clarabel solved, the
/// working set read off its forces (so that one hard pose does not send the next ones cold).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WarmStart {
    states: Vec<State>,
    directions: Vec<Vector3<f64>>,
    slip: Vec<f64>,
    /// Each contact's cone multiplier `gamma` (N m per N, zero unless sliding) at the certified
    /// answer, or empty when unknown (a start read off forces, or the closed form's): with it
    /// the next pose's first step is a Newton step on its slip directions, not a solve at the
    /// extrapolated ones.
    gammas: Vec<f64>,
    /// The slip directions of the pose before, when it had the same states (else empty): the
    /// next start extrapolates the directions linearly along the row.
    previous_directions: Vec<Vector3<f64>>,
    /// The slip sizes and multipliers of the pose before, with `previous_directions`.
    previous_slip: Vec<f64>,
    previous_gammas: Vec<f64>,
}

impl WarmStart {
    /// No start: the next solve begins from the closed form.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the working set (e.g. at the start of a grid row, so that a row's results do not
    /// depend on which row a thread solved before).
    pub fn clear(&mut self) {
        self.states.clear();
        self.directions.clear();
        self.slip.clear();
        self.gammas.clear();
        self.previous_directions.clear();
        self.previous_slip.clear();
        self.previous_gammas.clear();
    }

    /// This pose's certified working set replaces the held one, which becomes the history for
    /// the extrapolation if the states agree (in the held buffers: no allocation once sized).
    fn advance(&mut self, next: &WarmStart) {
        if self.fits(next.states.len()) && self.states == next.states {
            std::mem::swap(&mut self.previous_directions, &mut self.directions);
            std::mem::swap(&mut self.previous_slip, &mut self.slip);
            std::mem::swap(&mut self.previous_gammas, &mut self.gammas);
        } else {
            self.previous_directions.clear();
            self.previous_slip.clear();
            self.previous_gammas.clear();
        }
        self.states.clone_from(&next.states);
        self.directions.clone_from(&next.directions);
        self.slip.clone_from(&next.slip);
        self.gammas.clone_from(&next.gammas);
    }

    /// A copy of `other` in this one's buffers.
    fn assign(&mut self, other: &WarmStart) {
        self.states.clone_from(&other.states);
        self.directions.clone_from(&other.directions);
        self.slip.clone_from(&other.slip);
        self.gammas.clone_from(&other.gammas);
        self.previous_directions
            .clone_from(&other.previous_directions);
        self.previous_slip.clone_from(&other.previous_slip);
        self.previous_gammas.clone_from(&other.previous_gammas);
    }

    /// Each sliding contact's direction extrapolated linearly from the last two poses
    /// (`2 d - d_previous`, normalised), when both had the same working set.
    fn extrapolate(&mut self) {
        if self.previous_directions.len() != self.directions.len() {
            return;
        }
        for (c, state) in self.states.iter().enumerate() {
            if *state != State::Sliding {
                continue;
            }
            let d = 2.0 * self.directions[c] - self.previous_directions[c];
            let size = d.norm();
            if size > 0.5 && size.is_finite() {
                self.directions[c] = d / size;
            }
            if self.previous_slip.len() == self.slip.len() {
                let s = 2.0 * self.slip[c] - self.previous_slip[c];
                self.slip[c] = s.max(0.5 * self.slip[c]);
            }
            if self.previous_gammas.len() == self.gammas.len()
                && self.gammas.len() == self.states.len()
            {
                let g = 2.0 * self.gammas[c] - self.previous_gammas[c];
                self.gammas[c] = g.max(0.5 * self.gammas[c]);
            }
        }
        self.previous_directions.clear();
        self.previous_slip.clear();
        self.previous_gammas.clear();
    }

    /// The working set of a solution given by its forces (3 per contact, e.g. Clarabel's): a
    /// contact whose normal force is below `tolerance` (N) is dropped, one within `tolerance` of
    /// its cone's surface slides along its tangential force, the others are free. Only a
    /// start: the next pose's answer is certified whatever it is.
    pub(crate) fn seed_from_forces(
        &mut self,
        contacts: &[Contact],
        forces: &[f64],
        mu: f64,
        tolerance: f64,
    ) {
        self.set_all_free(contacts.len());
        for (c, contact) in contacts.iter().enumerate() {
            let fc = force(forces, c);
            let n = contact.normal.into_inner();
            let normal = fc.dot(&n);
            let tangential = fc - normal * n;
            let size = tangential.norm();
            if normal < tolerance {
                self.states[c] = State::Dropped;
            } else if mu * normal - size < tolerance && size > 0.0 {
                self.states[c] = State::Sliding;
                self.directions[c] = tangential / size;
                self.slip[c] = size;
            }
        }
    }

    /// Every one of `n` contacts free (the closed form's answer).
    pub(crate) fn set_all_free(&mut self, n: usize) {
        self.states.clear();
        self.states.resize(n, State::Free);
        self.directions.clear();
        self.directions.resize(n, Vector3::zeros());
        self.slip.clear();
        self.slip.resize(n, 1.0);
        self.gammas.clear();
        self.previous_directions.clear();
        self.previous_slip.clear();
        self.previous_gammas.clear();
    }

    /// Whether it holds a working set of `n` contacts.
    pub fn fits(&self, n: usize) -> bool {
        n > 0 && self.states.len() == n && self.directions.len() == n && self.slip.len() == n
    }
}

/// An accepted iterate: forces, factorisation, basis, objective and its rounding bound.
type Iterate = (Vec<f64>, Reduced, Vec<Column>, f64, f64);

/// The working-set iteration from `states`, `directions` and `slip` (see [`solve_working_set`]).
fn iterate(
    contacts: &[Contact],
    tolerance: f64,
    scratch: &mut StaticsScratch,
    problem: &mut Problem,
    set: &mut WarmStart,
    solves: &mut usize,
) -> Option<usize> {
    let WarmStart {
        states,
        directions,
        slip,
        gammas: warm_gammas,
        ..
    } = set;
    let n = contacts.len();
    let mu = problem.mu;
    let hessian_scale = (0..problem.m)
        .map(|i| problem.hessian[i * problem.m + i])
        .fold(0.0f64, f64::max);
    // A neighbour's multipliers: Newton steps on the slip directions before the first solve
    // on the cones (the start's directions are only extrapolated).
    if warm_gammas.len() == n && states.contains(&State::Sliding) {
        if let Some(step) = newton_directions(
            problem,
            states,
            directions,
            slip,
            warm_gammas,
            hessian_scale,
            solves,
        ) {
            *directions = step.directions;
            *slip = step.slip;
        }
    }
    warm_gammas.clear();
    let mut current: Option<Iterate> = None;
    while *solves < MAX_WORKING_SET_SOLVES {
        let (f, reduced, columns, objective, rounding) = match current.take() {
            Some(iterate) => iterate,
            None => on_cones(problem, states, directions, slip, hessian_scale, solves)?,
        };
        // Primal step: drop pulling contacts, start sliding those outside their cone.
        let mut changed = false;
        for c in 0..n {
            if states[c] == State::Dropped {
                continue;
            }
            let fc = force(&f, c);
            let normal = fc.dot(&problem.normals[c]);
            if normal < -tolerance || (states[c] == State::Sliding && fc.norm() <= tolerance) {
                states[c] = State::Dropped;
                changed = true;
            } else if states[c] == State::Free {
                let tangential = (fc - normal * problem.normals[c]).norm();
                if tangential > mu * normal + tolerance {
                    classify(problem, c, &fc, tolerance, states, directions, slip);
                    changed = true;
                }
            }
        }
        if changed {
            continue;
        }
        let (gap, readings) = certificate(problem, &columns, &reduced, states, directions, &f);
        let certified = gap.is_finite()
            && (2.0 * gap.max(0.0)).sqrt()
                <= scratch.certificate_tolerance * objective.max(1.0).sqrt();
        if certified && primal_feasible(problem, contacts, &f, tolerance, scratch) {
            scratch.forces.as_mut_slice().copy_from_slice(&f);
            warm_gammas.clear();
            warm_gammas.extend(readings.iter().zip(states.iter()).map(|(r, s)| {
                if *s == State::Sliding {
                    r.gamma.max(0.0)
                } else {
                    0.0
                }
            }));
            return Some(*solves);
        }
        // Dual step: free the sliding contact whose cone pushes outward most, or add back the
        // dropped contact whose multiplier is most outside the dual cone.
        let mut worst: Option<(usize, f64)> = None;
        for (c, reading) in readings.iter().enumerate() {
            let violation = match states[c] {
                State::Sliding => -reading.gamma,
                State::Dropped => reading.violation,
                State::Free => continue,
            };
            if violation > DUAL_TRIGGER_RELATIVE * reading.scale.max(f64::MIN_POSITIVE)
                && worst.is_none_or(|(_, v)| violation > v)
            {
                worst = Some((c, violation));
            }
        }
        if let Some((c, _)) = worst {
            // A dropped contact comes back sliding along its steepest-descent ray when its
            // tangential multiplier is what violates the dual cone, free otherwise.
            let descent = readings[c].descent;
            if states[c] == State::Dropped && descent.norm() > 0.5 {
                states[c] = State::Sliding;
                directions[c] = descent;
                slip[c] = f64::MIN_POSITIVE;
            } else {
                states[c] = State::Free;
            }
            continue;
        }
        if !states.contains(&State::Sliding) {
            return None;
        }
        // Newton's method on the slip directions (the tangent-plane problem with the cone's
        // curvature gamma / ||f_t||, repeated), then one solve on the cones at its answer.
        let gammas: Vec<f64> = readings.iter().map(|r| r.gamma.max(0.0)).collect();
        let step = newton_directions(
            problem,
            states,
            directions,
            slip,
            &gammas,
            hessian_scale,
            solves,
        )?;
        // The solve on the cones at the steps' end, else along the first step's rotation from
        // the whole step down by halves: the first that lowers the objective is the next iterate.
        let (end, first) = (step.directions, step.first);
        let mut fraction: Option<f64> = None;
        let mut accepted = false;
        while *solves < MAX_WORKING_SET_SOLVES {
            let trial: Vec<Vector3<f64>> = match fraction {
                None => end.clone(),
                Some(t) => (0..n)
                    .map(|c| {
                        if states[c] != State::Sliding {
                            return directions[c];
                        }
                        let d = directions[c] + t * (first[c] - directions[c]);
                        let size = d.norm();
                        if size > 1e-12 {
                            d / size
                        } else {
                            directions[c]
                        }
                    })
                    .collect(),
            };
            let lower = on_cones_if_lower(
                problem,
                states,
                &trial,
                slip,
                hessian_scale,
                (objective, rounding),
                solves,
            );
            if let Some(iterate) = lower {
                *directions = trial;
                current = Some(iterate);
                accepted = true;
                break;
            }
            fraction = match fraction {
                None => Some(1.0),
                Some(t) if 0.5 * t > 1e-3 => Some(0.5 * t),
                Some(_) => break,
            };
        }
        if !accepted {
            return None;
        }
    }
    None
}

/// The solve on the cones at slip directions `directions` (each sliding contact on its ray):
/// forces, factorisation, basis, objective and its rounding bound.
fn on_cones(
    problem: &mut Problem,
    states: &[State],
    directions: &[Vector3<f64>],
    slip: &[f64],
    hessian_scale: f64,
    solves: &mut usize,
) -> Option<Iterate> {
    let mut columns = Vec::with_capacity(problem.m);
    basis(
        problem,
        states,
        directions,
        None,
        slip,
        hessian_scale,
        &mut columns,
    );
    *solves += 1;
    let (f, reduced) = solve_reduced(problem, &columns)?;
    let (objective, rounding) = objective_of(problem, &f);
    Some((f, reduced, columns, objective, rounding))
}

/// [`on_cones`] at `trial`, accepted when its objective is lower than `current` (objective,
/// rounding bound), or equal to within rounding (then the certificate decides), with `slip`
/// then set from its forces; `None` (and `slip` untouched) otherwise.
fn on_cones_if_lower(
    problem: &mut Problem,
    states: &[State],
    trial: &[Vector3<f64>],
    slip: &mut [f64],
    hessian_scale: f64,
    current: (f64, f64),
    solves: &mut usize,
) -> Option<Iterate> {
    let iterate = on_cones(problem, states, trial, slip, hessian_scale, solves)?;
    if iterate.3 > current.0 + current.1.max(iterate.4) {
        return None;
    }
    update_slip(problem, states, &iterate.0, slip);
    Some(iterate)
}

/// Each sliding contact's slip size `||f_t||` from forces `f`.
fn update_slip(problem: &Problem, states: &[State], f: &[f64], slip: &mut [f64]) {
    for (c, state) in states.iter().enumerate() {
        if *state == State::Sliding {
            let fc = force(f, c);
            let nn = problem.normals[c];
            slip[c] = (fc - fc.dot(&nn) * nn).norm().max(f64::MIN_POSITIVE);
        }
    }
}

/// Sets contact `c`'s state from a force: dropped if it pulls, sliding (with the force's slip
/// direction) if it lies outside the cone, free otherwise.
fn classify(
    problem: &Problem,
    c: usize,
    fc: &Vector3<f64>,
    tolerance: f64,
    states: &mut [State],
    directions: &mut [Vector3<f64>],
    slip: &mut [f64],
) {
    let n = problem.normals[c];
    let normal = fc.dot(&n);
    let tangential = fc - normal * n;
    let size = tangential.norm();
    states[c] = if normal < -tolerance {
        State::Dropped
    } else if size > problem.mu * normal + tolerance {
        directions[c] = tangential / size;
        slip[c] = size;
        State::Sliding
    } else {
        State::Free
    };
}

/// The working-set basis into `columns` (cleared first): three world axes per free contact; per
/// sliding one the ray `u1`, and with `gammas` (the tangent-plane problem) also `u2` with the
/// cone's curvature.
pub(super) fn basis(
    problem: &Problem,
    states: &[State],
    directions: &[Vector3<f64>],
    gammas: Option<&[f64]>,
    slip: &[f64],
    hessian_scale: f64,
    columns: &mut Vec<Column>,
) {
    columns.clear();
    for c in problem.contacts_by_group() {
        match &states[c] {
            State::Free => {
                for u in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    columns.push(Column {
                        contact: c,
                        u,
                        curvature: 0.0,
                    });
                }
            }
            State::Sliding => {
                let n = problem.normals[c];
                let d = directions[c];
                columns.push(Column {
                    contact: c,
                    u: (n + problem.mu * d).normalize(),
                    curvature: 0.0,
                });
                if let Some(gammas) = gammas {
                    let curvature =
                        (gammas[c] / slip[c].max(f64::MIN_POSITIVE)).min(1e6 * hessian_scale);
                    columns.push(Column {
                        contact: c,
                        u: n.cross(&d),
                        curvature,
                    });
                }
            }
            State::Dropped => {}
        }
    }
}

/// The objective being minimised, `||c - B f||^2 + eps ||f||^2 = ||c||^2 - 2 q.f + f^T H f`
/// (weighted squared motor torques plus the tiny Tikhonov term, N^2 m^2), for the certificate's
/// scale and the line search, with a bound on its rounding error (N^2 m^2).
///
/// The expanded form cancels: near the optimum two iterates' objectives differ by less than
/// its rounding, and a line search that compared them exactly rejected the full Newton step of
/// most converged slip directions (about 14,000 extra solves and 650 abandoned runs over Table
/// 1), though the certificate, not the objective, was what had still to converge.
fn objective_of(problem: &Problem, f: &[f64]) -> (f64, f64) {
    let m = problem.m;
    let (mut quadratic, mut quadratic_size) = (0.0, 0.0);
    for i in 0..m {
        let row = &problem.hessian[i * m..(i + 1) * m];
        let (mut s, mut s_size) = (0.0, 0.0);
        for (h, x) in row.iter().zip(f) {
            s += h * x;
            s_size += (h * x).abs();
        }
        quadratic += f[i] * s;
        quadratic_size += f[i].abs() * s_size;
    }
    let (mut linear, mut linear_size) = (0.0, 0.0);
    for (q, x) in problem.linear.iter().zip(f) {
        linear += q * x;
        linear_size += (q * x).abs();
    }
    let value = (problem.constant - 2.0 * linear + quadratic).max(0.0);
    // A sum of n rounded products errs by at most about n eps times the sum of their
    // magnitudes; the nested sums here have at most 2 m + 2 terms in a row.
    let size = problem.constant + 2.0 * linear_size + quadratic_size;
    (value, 2.0 * (m as f64 + 1.0) * f64::EPSILON * size)
}

/// Balance below [`EQUILIBRIUM_TOLERANCE`] and every contact inside its cone to `tolerance`.
fn primal_feasible(
    problem: &Problem,
    contacts: &[Contact],
    f: &[f64],
    tolerance: f64,
    scratch: &StaticsScratch,
) -> bool {
    if super::closed_form::balance_residual(scratch, f).norm() >= EQUILIBRIUM_TOLERANCE {
        return false;
    }
    (0..contacts.len()).all(|c| {
        let fc = force(f, c);
        let n = problem.normals[c];
        let normal = fc.dot(&n);
        let tangential = (fc - normal * n).norm();
        normal >= -tolerance && tangential <= problem.mu * normal + tolerance
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A start extrapolates each sliding contact's direction from the last two certified poses
    /// when their working sets agree, and not across a change of state.
    #[test]
    fn the_start_extrapolates_directions_of_an_unchanged_working_set() {
        let at = |angle: f64| Vector3::new(angle.cos(), angle.sin(), 0.0);
        let pose = |states: Vec<State>, angle: f64| WarmStart {
            directions: vec![at(angle); states.len()],
            slip: vec![1.0; states.len()],
            states,
            ..WarmStart::default()
        };
        let sliding = vec![State::Sliding, State::Free];
        let mut warm = WarmStart::new();
        warm.advance(&pose(sliding.clone(), 0.1));
        warm.advance(&pose(sliding.clone(), 0.2));
        let mut start = warm.clone();
        start.extrapolate();
        let expected = (2.0 * at(0.2) - at(0.1)).normalize();
        assert!((start.directions[0] - expected).norm() < 1e-15);
        // The free contact keeps its (unused) direction.
        assert_eq!(start.directions[1], at(0.2));
        // A state change in between: no history, the start is the last pose's set.
        warm.advance(&pose(vec![State::Sliding, State::Dropped], 0.3));
        let mut start = warm.clone();
        start.extrapolate();
        assert_eq!(start.directions[0], at(0.3));
    }

    /// A solution's forces give its working set: no normal force, dropped; on the cone's
    /// surface, sliding along the tangential force; inside, free.
    #[test]
    fn a_working_set_is_read_off_forces() {
        let contact = |name: &str| Contact {
            name: name.into(),
            body: 0,
            point: nalgebra::Point3::origin(),
            normal: nalgebra::Unit::new_normalize(Vector3::z()),
        };
        let contacts = [contact("lifted"), contact("slipping"), contact("holding")];
        let mu = 0.5;
        #[rustfmt::skip]
        let forces = [
            1e-9, 0.0, 1e-9,
            0.3, -0.4, 1.0 + 1e-9,
            0.1, 0.0, 1.0,
        ];
        let mut warm = WarmStart::new();
        warm.seed_from_forces(&contacts, &forces, mu, 1e-6);
        assert!(warm.fits(3));
        assert_eq!(warm.states, [State::Dropped, State::Sliding, State::Free]);
        assert!((warm.directions[1] - Vector3::new(0.6, -0.8, 0.0)).norm() < 1e-12);
        assert!((warm.slip[1] - 0.5).abs() < 1e-12);
    }

    /// The expanded objective's rounding bound holds against the residual form
    /// `||c - B f||^2 + eps ||f||^2` (no cancellation), where the optimum's objective is a tiny
    /// fraction of `||c||^2`, as in the crawl poses; and it is far below the objective's size.
    #[test]
    fn the_objective_rounding_bound_covers_the_cancellation() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (nq, m, eps) = (26, 24, 1e-9);
        for trial in 0..200 {
            let b: Vec<f64> = (0..nq * m).map(|_| uniform()).collect();
            let f: Vec<f64> = (0..m).map(|_| 10.0 * uniform()).collect();
            // c = B f + a small residual: the objective is small against ||c||^2.
            let c: Vec<f64> = (0..nq)
                .map(|r| (0..m).map(|k| b[r * m + k] * f[k]).sum::<f64>() + 1e-4 * uniform())
                .collect();
            let mut problem = Problem {
                m,
                hessian: vec![0.0; m * m],
                linear: vec![0.0; m],
                constant: c.iter().map(|x| x * x).sum(),
                ..Problem::default()
            };
            for i in 0..m {
                for j in 0..m {
                    problem.hessian[i * m + j] = (0..nq).map(|r| b[r * m + i] * b[r * m + j]).sum();
                }
                problem.hessian[i * m + i] += eps;
                problem.linear[i] = (0..nq).map(|r| b[r * m + i] * c[r]).sum();
            }
            let residual_form: f64 = (0..nq)
                .map(|r| {
                    let e = c[r] - (0..m).map(|k| b[r * m + k] * f[k]).sum::<f64>();
                    e * e
                })
                .sum::<f64>()
                + eps * f.iter().map(|x| x * x).sum::<f64>();
            let (value, rounding) = objective_of(&problem, &f);
            // The expanded form errs by about 1e-11 here, the residual form by about 1e-18.
            let slack = 1e-12 * residual_form;
            assert!(
                (value - residual_form).abs() <= rounding + slack,
                "trial {trial}: expanded {value:e}, residual form {residual_form:e}, bound {rounding:e}"
            );
            assert!(
                rounding < 1e-10 * problem.constant,
                "trial {trial}: {rounding:e}"
            );
        }
    }
}
