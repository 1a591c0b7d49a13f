//! Which end stops hold, shared by the fixed-rope model (two stops) and the hoisting one
//! (three): a stop whose coordinate sits on it and whose free acceleration pushes into it
//! takes part; the stops' reactions λ then come from one projection through M, and a stop
//! can only push, so one whose reaction would pull drops out and the rest are solved again.
//! (Dropping all of them cannot happen: with the outward directions D, the pressing free
//! accelerations w = D·a > 0 and μ = D·λ = −(D S D)⁻¹ w satisfy μ·w < 0, so some μ_k < 0 —
//! a stop that pushes — remains.)

/// The accelerations with the stops' reactions and which stops hold: `free` the free
/// accelerations, `dir` per stop the outward direction (±1) of a coordinate sitting on it
/// and not moving away, `along` the free acceleration of each stop's coordinate, `project`
/// the accelerations and reactions with a set of active stops (None: singular).
pub(crate) fn hold_at_stops<V, const N: usize>(
    free: V,
    dir: [Option<f64>; N],
    along: [f64; N],
    mut project: impl FnMut([bool; N]) -> Option<(V, [f64; N])>,
) -> Option<(V, [bool; N])> {
    let mut active: [bool; N] = std::array::from_fn(|k| dir[k].is_some_and(|d| along[k] * d > 0.0));
    // Each round drops at least one stop: at most N rounds.
    while active.contains(&true) {
        let (a, lambda) = project(active)?;
        let pulling: [bool; N] = std::array::from_fn(|k| active[k] && lambda[k] * dir[k].unwrap_or(0.0) > 0.0);
        if !pulling.contains(&true) {
            return Some((a, active));
        }
        for k in 0..N {
            active[k] &= !pulling[k];
        }
    }
    Some((free, [false; N]))
}

/// Puts each stop's coordinate of `q` (`stops`: the coordinate and its travel) back on the
/// stop a step carried it onto or beyond, and says which stops the step hit moving outwards
/// (their velocity in `qd` is for the impact to remove). `>=`: a coordinate resting on its
/// stop that picked up an outward velocity of rounding size is stopped again rather than
/// creeping through.
pub(crate) fn clamp_at_stops<const N: usize>(
    q: &mut [f64],
    qd: &[f64],
    stops: [(usize, crate::dynamics::Travel); N],
) -> [bool; N] {
    let mut hit = [false; N];
    for (k, (j, t)) in stops.into_iter().enumerate() {
        if q[j] >= t.max {
            q[j] = t.max;
            hit[k] = qd[j] > 0.0;
        } else if q[j] <= t.min {
            q[j] = t.min;
            hit[k] = qd[j] < 0.0;
        }
    }
    hit
}

/// +1 if a coordinate at `q` (velocity `qd`) sits on the upper end of its travel and does
/// not move away, −1 for the lower end, None elsewhere.
pub(crate) fn side_of_stop(q: f64, qd: f64, t: crate::dynamics::Travel) -> Option<f64> {
    if q >= t.max && qd >= 0.0 {
        Some(1.0)
    } else if q <= t.min && qd <= 0.0 {
        Some(-1.0)
    } else {
        None
    }
}
