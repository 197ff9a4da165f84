//! Newton's method on the slip directions of a working set ([`super::sliding`]): sequential
//! quadratic programming on the tangent-plane problem, one small solve per step.

use nalgebra::Vector3;

use super::reduced::{Problem, solve_reduced};
use super::sliding::{MAX_WORKING_SET_SOLVES, State, basis, force};

/// Largest number of tangent-plane solves in one run of [`newton_directions`].
const NEWTON_STEPS: usize = 6;

/// [`newton_directions`] stops after a step that turns no slip direction by more than this
/// (rad): Newton's error after it is about its square.
const NEWTON_ROTATION_TOLERANCE: f64 = 3e-6;

/// Where [`newton_directions`] ended: the directions and slip sizes, and the directions its
/// first step proposed (for the backtracking when the end does not lower the objective).
pub(super) struct NewtonStep {
    pub(super) directions: Vec<Vector3<f64>>,
    pub(super) slip: Vec<f64>,
    pub(super) first: Vec<Vector3<f64>>,
}

/// Newton's method on the slip directions of the working set `states` (sequential quadratic
/// programming): each step solves the tangent-plane problem, every sliding contact restricted
/// to the plane touching its cone along `n + mu d` with the cone's curvature `gamma / ||f_t||`
/// along `n x d`, and reads the next directions, slip sizes and multipliers `gamma` off that
/// answer alone (the plane's multiplier is the cone's). It converges quadratically, one small
/// solve per step; the answer is not on the cones (second order off them) until the caller's
/// solve at the directions it returns. `None` when the first solve fails; later failures (or a
/// sliding contact's force leaving the cone's side, which only a change of state resolves)
/// end it at the last good step.
pub(super) fn newton_directions(
    problem: &mut Problem,
    states: &[State],
    directions: &[Vector3<f64>],
    slip: &[f64],
    gammas: &[f64],
    hessian_scale: f64,
    solves: &mut usize,
) -> Option<NewtonStep> {
    let n = states.len();
    let m = problem.m;
    let mut step = NewtonStep {
        directions: directions.to_vec(),
        slip: slip.to_vec(),
        first: Vec::new(),
    };
    let mut gammas = gammas.to_vec();
    let mut gradient = vec![0.0; m];
    let mut last_rotation = f64::INFINITY;
    let mut plane = Vec::with_capacity(m);
    let (mut next, mut next_slip) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..NEWTON_STEPS {
        if *solves >= MAX_WORKING_SET_SOLVES {
            break;
        }
        basis(
            problem,
            states,
            &step.directions,
            Some(&gammas),
            &step.slip,
            hessian_scale,
            &mut plane,
        );
        *solves += 1;
        let Some((f, reduced)) = solve_reduced(problem, &plane) else {
            break;
        };
        next.clone_from(&step.directions);
        next_slip.clone_from(&step.slip);
        let mut rotation = 0.0f64;
        let mut usable = true;
        for c in 0..n {
            if states[c] != State::Sliding {
                continue;
            }
            let fc = force(&f, c);
            let nn = problem.normals[c];
            let normal = fc.dot(&nn);
            let tangential = fc - normal * nn;
            let size = tangential.norm();
            if !(normal > 0.0 && size > 0.0 && size.is_finite()) {
                usable = false;
                break;
            }
            next[c] = tangential / size;
            next_slip[c] = size;
            rotation = rotation.max((next[c] - step.directions[c]).norm());
        }
        if !usable {
            break;
        }
        // The multipliers of this answer: the balance's from the reduced stationarity
        // `P^T (H f - q) + C y = (A P)^T lambda` (the solve's own), then each plane's (the
        // cone's gamma).
        problem.gradient_into(&f, &mut gradient);
        for c in 0..n {
            if states[c] == State::Sliding {
                let (g, _) = problem.contact_dual_gradient(&gradient, &reduced.lambda, c);
                gammas[c] = problem.cone_multiplier(&g, c, &step.directions[c]).max(0.0);
            }
        }
        if step.first.is_empty() {
            step.first.clone_from(&next);
        }
        std::mem::swap(&mut step.directions, &mut next);
        std::mem::swap(&mut step.slip, &mut next_slip);
        // Converged, or not converging (outside Newton's region: the caller's solve on the
        // cones and its line search take over).
        if rotation < NEWTON_ROTATION_TOLERANCE || rotation > 0.5 * last_rotation {
            break;
        }
        last_rotation = rotation;
    }
    (!step.first.is_empty()).then_some(step)
}
