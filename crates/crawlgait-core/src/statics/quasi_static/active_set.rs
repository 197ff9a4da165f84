//! The lift-off active set: its optimality proof, which [`super::sliding`] generalises to sliding
//! contacts (the working-set method there replaced this module's loop, which only knew free and
//! dropped contacts, so that friction-bound poses no longer need Clarabel).
//!
//! # Why
//!
//! In the Nao's crawl poses the unbounded closed form ([`super::closed_form`]) nearly always
//! asks the two inner toe corners to pull (`f_n < 0`); friction almost never binds. Dropping the
//! pulling contacts and re-solving the equality-constrained problem gives the exact optimum of the
//! cone program in a few closed-form solves instead of one interior-point solve.
//!
//! # The problem and its KKT conditions
//!
//! With `H = B^T B + eps I`, `q = B^T c` (as in [`super::conic`]) and `K_c f_c =
//! (mu n.f_c, t1.f_c, t2.f_c)`, the cone program is
//!
//! ```text
//! minimise  phi(f) = 1/2 f^T H f - q^T f   subject to  A f = b,  K_c f_c in SOC(3) for all c.
//! ```
//!
//! `H` is positive definite (`eps > 0`), so the problem is strictly convex and its optimum, if
//! any, is unique; the KKT conditions are *sufficient* for optimality (no constraint
//! qualification is needed for that direction). With multipliers `lambda` (balance, free sign)
//! and `z_c in SOC(3)` (the second-order cone is self-dual), they read
//!
//! ```text
//! grad phi(f) - A^T lambda - sum_c K_c^T z_c = 0,   A f = b,   K_c f_c in SOC,   z_c . K_c f_c = 0.
//! ```
//!
//! # The active set
//!
//! Each contact is *free* (its force unconstrained) or *dropped* (`f_c = 0`, the apex of its
//! cone, i.e. the contact lifts off: the sign constraint `f_n >= 0` is active, and with it the
//! whole cone, since `||f_t|| <= mu f_n = 0`). For a set `F` of free contacts, the
//! equality-constrained problem `min phi` s.t. `A f = b`, `f_D = 0` is the closed form with the
//! dropped contacts' columns of `A` and `B` zeroed (then `f_D = 0` exactly: only `eps ||f_D||^2`
//! sees them). Its stationarity on the free rows, `grad_F phi = A_F^T lambda`, gives the
//! balance multiplier `lambda = (A_F A_F^T)^{-1} A_F grad_F phi`.
//!
//! Take `z_c = 0` for every free contact and, for a dropped contact, read `z_c` off the dropped
//! rows of stationarity: `g_c := grad_c phi - A_c^T lambda = K_c^T z_c = mu z_0 n + z_1 t1 +
//! z_2 t2`, so `z_c = (g_c.n / mu, g_c.t1, g_c.t2)`. Then
//!
//! * stationarity holds on every row by construction;
//! * complementarity holds: `z_c = 0` (free) or `f_c = 0` (dropped);
//! * dual feasibility `z_c in SOC` is `g_c.n / mu >= ||g_c,t||`, i.e. `g_c` lies in the *dual*
//!   friction cone `g_n >= mu ||g_t||` (`g . f >= f_n (g_n - mu ||g_t||) >= 0` for every `f` in
//!   the primal cone). In particular `g_n >= 0`: the reduced gradient of the objective with
//!   respect to the dropped contact's normal force is non-negative, so pushing on that contact
//!   (while rebalancing through `lambda`) cannot lower the objective to first order. The
//!   tangential part is the stronger condition that a lifted contact cannot usefully carry
//!   friction either;
//! * primal feasibility: `A f = b` (residual below [`super::EQUILIBRIUM_TOLERANCE`]) and every
//!   free contact inside its cone (`f_n >= 0` and `||f_t|| <= mu f_n`, to
//!   [`super::CONE_TOLERANCE_RELATIVE`]; dropped contacts are at the apex).
//!
//! When all four hold, the KKT conditions hold with these multipliers, so `f` is *the* optimum of
//! the cone program: the friction cones of the free contacts are inactive (their multipliers are
//! zero), the sign constraints of the dropped ones are handled by `z_c`. Both paths minimise the
//! same `phi` (same `H`, same `eps`), so the torques agree with Clarabel's to its accuracy.
//!
//! # The loop
//!
//! A primal active-set iteration, like Lawson and Hanson's non-negative least squares (Solving
//! Least Squares Problems, 1974, ch. 23) but over contacts and without their feasibility-keeping
//! line search: start with every contact free; solve; drop every free contact with `f_n < -tol`;
//! once none pulls, add back the dropped contact that violates its dual condition most; stop when
//! neither happens. The iteration is capped and repeated sets end it (the line search is what
//! guarantees Lawson and Hanson's termination); if it stops without the certificate above, or a
//! free contact is outside its friction cone (friction binds: a sliding contact is not a
//! "free or dropped" state), the caller falls back to Clarabel. A result is only ever accepted
//! with the full certificate, so the heuristic parts can cost time, never correctness; an
//! infeasible problem can never pass the primal check.

/// Relative tolerance on the dual condition `g_n >= mu ||g_t||`, against the size of the
/// gradient terms (rounding in `g` is about 1e-15 of them).
pub const DUAL_TOLERANCE_RELATIVE: f64 = 1e-9;

/// Largest number of closed-form solves in one active-set run.
pub const MAX_ACTIVE_SET_SOLVES: usize = 12;
