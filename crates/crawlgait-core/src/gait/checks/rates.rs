//! The generalized velocity and acceleration of a sampled motion by finite differences, for the
//! inverse dynamics of each frame ([`crate::kinematics::inverse_dynamics`]).

use nalgebra::Vector3;

use crate::gait::frames::MotionFrame;
use crate::kinematics::jacobian::BASE_DOF;

/// The slope of frame `k` to frame `k + 1` of every generalized coordinate: the base origin's
/// world velocity, the base's world angular velocity (from the relative rotation), the joints'
/// rates. `out` has 6 + nq entries.
fn slope(frames: &[MotionFrame], k: usize, out: &mut [f64]) {
    let (a, b) = (&frames[k], &frames[k + 1]);
    let h = b.time_s - a.time_s;
    let linear = (b.base.translation.vector - a.base.translation.vector) / h;
    let angular: Vector3<f64> = (b.base.rotation * a.base.rotation.inverse()).scaled_axis() / h;
    out[..3].copy_from_slice(linear.as_slice());
    out[3..6].copy_from_slice(angular.as_slice());
    for (o, (qb, qa)) in out[BASE_DOF..].iter_mut().zip(b.q.iter().zip(&a.q)) {
        *o = (qb - qa) / h;
    }
}

/// Writes the generalized velocity `v` and acceleration `a` (6 + nq entries each, the
/// convention of [`crate::kinematics::jacobian`]) of frame `i` of `frames` (times strictly
/// increasing, every frame the same joint count `nq`).
///
/// Inside, with the neighbours' spacings `h1`, `h2` and slopes `d1`, `d2` (the rotation's
/// slope from the relative rotation of two frames, so it is exact for a turn about a fixed axis
/// at constant rate): `v = (h2 d1 + h1 d2) / (h1 + h2)` and `a = 2 (d2 - d1) / (h1 + h2)`, both
/// second-order accurate for uneven spacing as well. At the ends, the one-sided slope and the
/// neighbouring frame's acceleration; a single frame is at rest. `scratch` needs 6 + nq entries.
pub fn generalized_rates_into(
    frames: &[MotionFrame],
    i: usize,
    v: &mut [f64],
    a: &mut [f64],
    scratch: &mut [f64],
) {
    let n = frames.len();
    v.fill(0.0);
    a.fill(0.0);
    if n < 2 {
        return;
    }
    if n == 2 {
        slope(frames, 0, v);
        return;
    }
    // The interior frame whose stencil is used for the acceleration.
    let centre = i.clamp(1, n - 2);
    let h1 = frames[centre].time_s - frames[centre - 1].time_s;
    let h2 = frames[centre + 1].time_s - frames[centre].time_s;
    slope(frames, centre - 1, v);
    slope(frames, centre, scratch);
    for ((vk, ak), d2) in v.iter_mut().zip(a.iter_mut()).zip(scratch.iter()) {
        let d1 = *vk;
        *ak = 2.0 * (d2 - d1) / (h1 + h2);
        *vk = if i == 0 {
            d1
        } else if i + 1 == n {
            *d2
        } else {
            (h2 * d1 + h1 * d2) / (h1 + h2)
        };
    }
}
