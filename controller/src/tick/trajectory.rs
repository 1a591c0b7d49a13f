//! Reference trajectories (the paper's §8, docs/model-and-control.md): a change of target starts a degree-9
//! polynomial transition from the current reference value and its derivatives 1…4 to the
//! target at rest, so the reference has four continuous derivatives — what the flat
//! feedforward needs.

use nalgebra::{SMatrix, SVector};

use crate::config::{reachable, Config};
use crate::MAX_TRANSITION_TIME;

/// w and its time derivatives 0…4.
pub type Derivatives = [f64; 5];

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    start: f64,
    duration: f64,
    /// p(τ) = Σ c_i τ^i, τ = (t − start)/duration ∈ [0, 1].
    coefficients: [f64; 10],
    /// d^k w/dt^k = Σ_j horner[j][k] τ^j with horner[j][k] = c_{j+k} (j+k)!/j! / duration^k
    /// (zero where j + k > 9): all five derivatives advance together in one Horner loop over
    /// j, five lanes wide. The zero padding leaves the lanes of the shorter polynomials at
    /// exactly 0 until their leading coefficient, so each lane is the plain Horner scheme.
    horner: [[f64; 5]; 10],
    /// p(1), the value held after the end.
    end_value: f64,
}

/// Peak |ds/dτ| and |d²s/dτ²| of the rest-to-rest polynomial s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ −
/// 315τ⁸ + 70τ⁹, for the duration from speed and acceleration limits.
pub const PEAK_SPEED_FACTOR: f64 = 630.0 / 256.0;
pub const PEAK_ACCELERATION_FACTOR: f64 = 9.371976218;

fn falling(i: usize, k: usize) -> f64 {
    (0..k).map(|j| (i - j) as f64).product()
}

impl Transition {
    /// From `from` (value and derivatives at `start`) to rest at `target` in `duration`.
    pub fn new(start: f64, duration: f64, from: &Derivatives, target: f64) -> Option<Self> {
        let mut c = [0.0; 10];
        let mut scale = 1.0;
        for (k, &w) in from.iter().enumerate() {
            c[k] = w * scale / falling(k, k);
            scale *= duration;
        }
        // End conditions p(1) = target, p^(k)(1) = 0 for k = 1…4, on c_5…c_9.
        let mut a = SMatrix::<f64, 5, 5>::zeros();
        let mut rhs = SVector::<f64, 5>::zeros();
        for k in 0..5 {
            let mut known = 0.0;
            for (i, &ci) in c.iter().enumerate().take(5).skip(k) {
                known += falling(i, k) * ci;
            }
            rhs[k] = if k == 0 { target } else { 0.0 } - known;
            for i in 5..10 {
                a[(k, i - 5)] = falling(i, k);
            }
        }
        let tail = a.lu().solve(&rhs)?;
        c[5..].copy_from_slice(tail.as_slice());
        Some(Self::from_coefficients(start, duration, c))
    }

    fn from_coefficients(start: f64, duration: f64, coefficients: [f64; 10]) -> Self {
        let mut horner = [[0.0; 5]; 10];
        let mut scale = 1.0;
        for k in 0..5 {
            for i in k..10 {
                horner[i - k][k] = falling(i, k) * coefficients[i] / scale;
            }
            scale *= duration;
        }
        Transition { start, duration, coefficients, horner, end_value: coefficients.iter().sum() }
    }

    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// w at t alone (as `evaluate(t)[0]`, a fifth of the work).
    pub fn value(&self, t: f64) -> f64 {
        if t >= self.end() {
            return self.end_value;
        }
        let tau = ((t - self.start) / self.duration).max(0.0);
        self.horner.iter().rev().fold(0.0, |w, row| w * tau + row[0])
    }

    /// w, ẇ, …, w⁽⁴⁾ at t (held at the end value after the end).
    pub fn evaluate(&self, t: f64) -> Derivatives {
        if t >= self.end() {
            return [self.end_value, 0.0, 0.0, 0.0, 0.0];
        }
        let tau = ((t - self.start) / self.duration).max(0.0);
        let mut out = [0.0; 5];
        for row in self.horner.iter().rev() {
            for k in 0..5 {
                out[k] = out[k] * tau + row[k];
            }
        }
        out
    }
}

/// A [`Reference`] as plain numbers: its target, the value held at rest, and the transition
/// in progress (`active`) by start, duration and polynomial coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parts {
    pub target: f64,
    pub rest: f64,
    pub active: bool,
    pub start: f64,
    pub duration: f64,
    pub coefficients: [f64; 10],
}

/// One reference signal: at rest at its target, or in a transition towards it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    target: f64,
    transition: Option<Transition>,
    rest: f64,
}

impl Reference {
    pub fn at_rest(value: f64) -> Self {
        Reference { target: value, transition: None, rest: value }
    }

    pub fn target(&self) -> f64 {
        self.target
    }

    pub fn evaluate(&self, t: f64) -> Derivatives {
        match &self.transition {
            Some(tr) => tr.evaluate(t),
            None => [self.rest, 0.0, 0.0, 0.0, 0.0],
        }
    }

    /// The reference value at t alone.
    pub fn value(&self, t: f64) -> f64 {
        match &self.transition {
            Some(tr) => tr.value(t),
            None => self.rest,
        }
    }

    /// A new target at t starts a transition from the current reference state.
    pub fn retarget(&mut self, t: f64, target: f64, duration: f64) -> bool {
        let from = self.evaluate(t);
        match Reference::planned(t, &from, target, duration) {
            Some(r) => {
                *self = r;
                true
            }
            None => false,
        }
    }

    /// A transition from any state `from` (value and derivatives 1…4 at t, e.g. the measured
    /// one after a saturation) to rest at `target`.
    pub fn planned(t: f64, from: &Derivatives, target: f64, duration: f64) -> Option<Self> {
        Transition::new(t, duration, from, target).map(|tr| Reference { target, transition: Some(tr), rest: target })
    }

    /// When the transition in progress ends (t itself at rest).
    pub fn end(&self, t: f64) -> f64 {
        self.transition.map_or(t, |tr| tr.end().max(t))
    }

    /// A transition is under way at t.
    pub fn moving(&self, t: f64) -> bool {
        self.end(t) > t
    }

    /// Start and duration of the transition in progress, if any.
    pub fn transition_timing(&self) -> Option<(f64, f64)> {
        self.transition.map(|t| (t.start, t.duration))
    }

    /// The reference as plain numbers (for a saved state); without a transition, start 0,
    /// duration 1 and zero coefficients.
    pub fn parts(&self) -> Parts {
        let tr = self.transition.unwrap_or_else(|| Transition::from_coefficients(0.0, 1.0, [0.0; 10]));
        Parts {
            target: self.target,
            rest: self.rest,
            active: self.transition.is_some(),
            start: tr.start,
            duration: tr.duration,
            coefficients: tr.coefficients,
        }
    }

    /// The reference of `parts` if they are consistent and every derivative stays
    /// reachable; else why not.
    pub fn from_parts(p: &Parts) -> Result<Self, String> {
        let Parts { target, rest, active, start, duration, coefficients } = *p;
        if rest.to_bits() != target.to_bits() {
            return Err(format!("the value held at rest {rest} is not the target {target}"));
        }
        if !reachable(target) {
            return Err(format!("target {target} is not finite or too large"));
        }
        if !active {
            // What `parts` gives for no transition.
            if start.to_bits() != 0
                || duration.to_bits() != 1f64.to_bits()
                || coefficients.iter().any(|c| c.to_bits() != 0)
            {
                return Err("an inactive transition carries data".into());
            }
            return Ok(Reference { target, rest, transition: None });
        }
        if !start.is_finite() || !duration.is_finite() || duration <= 0.0 {
            return Err(format!("transition from t = {start} s lasting {duration} s"));
        }
        let tr = Transition::from_coefficients(start, duration, coefficients);
        // |d^k w/dt^k| on the transition is at most the sum of the magnitudes of its Horner
        // coefficients (τ ∈ [0, 1]): bounded, so nothing derived from it overflows.
        for k in 0..5 {
            let bound: f64 = tr.horner.iter().map(|row| row[k].abs()).sum();
            if !reachable(bound) || !reachable(tr.end_value) {
                return Err(format!("derivative {k} of the transition reaches {bound:e}: not finite or too large"));
            }
        }
        Ok(Reference { target, rest, transition: Some(tr) })
    }
}

impl Config {
    /// Transition duration for a move of `distance` on axis 0 (y_L) or 1 (φ_L).
    pub fn duration(&self, axis: usize, distance: f64) -> f64 {
        let mut t = self.transition_time[axis];
        if self.speed_limit[axis] > 0.0 {
            t = t.max(PEAK_SPEED_FACTOR * distance.abs() / self.speed_limit[axis]);
        }
        if self.acceleration_limit[axis] > 0.0 {
            t = t.max((PEAK_ACCELERATION_FACTOR * distance.abs() / self.acceleration_limit[axis]).sqrt());
        }
        // A tiny speed or acceleration limit would make the duration overflow.
        t.min(MAX_TRANSITION_TIME)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_to_rest_is_the_papers_degree_9_polynomial() {
        let tr = Transition::new(0.0, 1.0, &[0.0; 5], 1.0).unwrap();
        let expected = [0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0];
        for (c, e) in tr.coefficients.iter().zip(expected) {
            assert!((c - e).abs() < 1e-9, "{c} vs {e}");
        }
    }

    #[test]
    fn the_value_alone_is_the_first_lane_bit_for_bit() {
        let tr = Transition::new(0.3, 2.5, &[0.1, 0.2, -0.3, 0.4, 0.0], 1.7).unwrap();
        for k in 0..400 {
            let t = k as f64 * 0.01;
            assert_eq!(tr.value(t).to_bits(), tr.evaluate(t)[0].to_bits(), "t = {t}");
        }
    }

    #[test]
    fn the_five_lane_horner_loop_is_each_derivatives_own_horner_scheme() {
        let from = [0.3, -0.2, 0.05, 0.4, -1.5];
        let tr = Transition::new(2.0, 3.7, &from, 1.25).unwrap();
        for n in 0..=370 {
            let t = 2.0 + n as f64 * 0.01;
            let tau = ((t - 2.0) / 3.7_f64).max(0.0);
            let got = tr.evaluate(t);
            let mut scale = 1.0;
            for (k, got_k) in got.iter().enumerate() {
                // d^k w/dt^k by Horner over c_9 … c_k alone.
                let own = (k..10).rev().fold(0.0, |acc, i| acc * tau + falling(i, k) * tr.coefficients[i] / scale);
                if t < tr.end() {
                    assert_eq!(got_k.to_bits(), own.to_bits(), "derivative {k} at t = {t}");
                }
                scale *= 3.7;
            }
        }
        assert_eq!(tr.evaluate(10.0), [tr.coefficients.iter().sum::<f64>(), 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn peak_factors_match_the_polynomial() {
        let tr = Transition::new(0.0, 1.0, &[0.0; 5], 1.0).unwrap();
        let (mut v, mut a) = (0.0f64, 0.0f64);
        for i in 0..=10000 {
            let d = tr.evaluate(i as f64 / 10000.0);
            v = v.max(d[1].abs());
            a = a.max(d[2].abs());
        }
        assert!((v - PEAK_SPEED_FACTOR).abs() < 1e-9);
        assert!((a - PEAK_ACCELERATION_FACTOR).abs() < 1e-6, "{a}");
        // 2 m in 8 s peaks at 0.62 m/s and 0.29 m/s².
        assert!((2.0 / 8.0 * v - 0.615).abs() < 1e-3 && (2.0 / 64.0 * a - 0.293).abs() < 1e-3);
    }

    #[test]
    fn retargeting_mid_move_keeps_four_derivatives_continuous() {
        let mut r = Reference::at_rest(0.0);
        r.retarget(0.0, 2.0, 8.0);
        let before = r.evaluate(3.0);
        r.retarget(3.0, -1.0, 5.0);
        let after = r.evaluate(3.0);
        for k in 0..5 {
            assert!((before[k] - after[k]).abs() < 1e-9 * (1.0 + before[k].abs()), "derivative {k}");
        }
        let end = r.evaluate(8.0);
        assert!((end[0] + 1.0).abs() < 1e-12 && end[1..].iter().all(|d| *d == 0.0));
    }

    #[test]
    fn a_reference_comes_back_from_its_parts_and_inconsistent_parts_are_refused() {
        let mut r = Reference::at_rest(0.5);
        assert_eq!(Reference::from_parts(&r.parts()), Ok(r));
        assert!(r.retarget(1.0, 2.0, 4.0));
        assert_eq!(Reference::from_parts(&r.parts()), Ok(r));
        let p = r.parts();
        for (bad, expect) in [
            (Parts { rest: 1.0, ..p }, "held at rest"),
            (Parts { target: f64::NAN, rest: f64::NAN, ..p }, "target NaN"),
            (Parts { duration: 0.0, ..p }, "lasting 0 s"),
            (Parts { active: false, ..p }, "inactive transition carries data"),
            (Parts { coefficients: [1e200; 10], ..p }, "derivative 0"),
        ] {
            let e = Reference::from_parts(&bad).unwrap_err();
            assert!(e.contains(expect), "{e}");
        }
    }
}
