//! The fixed-rope plant's classical Runge–Kutta step, the hot path of every communication
//! step: four evaluations of q̈ = M(q)⁻¹ (Q − h) per substep.
//!
//! What does not depend on the state is computed once per step ([`Stages::new`]): the
//! entries M₀₀ = m_T + J_MT k_GT² + m_L, M₁₁ = m_L l_R0², M₂₂ = m_L + J_MC k_GC²,
//! M₂₃ = m_L s_L, the factor m_L l_R0 of the rope row and the first pivot's reciprocal 1/M₀₀
//! of the L D Lᵀ factorisation, whose first column then costs three products and no
//! division. The state-dependent entries are factored unrolled. Each operation is the one of
//! the general path (`CraneParameters::mass_matrix_with`, `Ldl4::of`) on the same operands
//! in the same order, so a step's result is the same to the bit (tested against the general
//! path and against the step as it was before).

use crate::dynamics::{Angles, Contacts, Crane, CraneState, DriveForces, EvaluatedState, Ldl4, StateTerms};
use crate::dynamics::{B_C, PHI_L, PHI_R, STOP_COORDS};

/// One step's constants: the crane, its inputs and the state-independent part of M.
pub(crate) struct Stages<'a> {
    crane: &'a Crane,
    u: &'a DriveForces,
    /// m_L l_R0.
    ml: f64,
    /// M₁₁, M₂₂, M₂₃ (see the module's text; M₀₀ enters by its reciprocal).
    m11: f64,
    m22: f64,
    m23: f64,
    /// s_L².
    ss: f64,
    /// 1 / M₀₀, the first pivot's reciprocal.
    inv_d0: f64,
}

impl<'a> Stages<'a> {
    /// None if the first pivot M₀₀ is not positive (M is not positive definite anywhere).
    pub(crate) fn new(crane: &'a Crane, u: &'a DriveForces) -> Option<Self> {
        let p = &crane.p;
        let (m, l, s) = (p.m_L, p.l_R0, p.s_L);
        // The expressions of `mass_matrix_with`, evaluated as it does: m l l is (m l) l.
        let m00 = p.trolley_mass() + m;
        if m00.is_nan() || m00 <= 0.0 {
            return None;
        }
        Some(Stages {
            crane,
            u,
            ml: m * l,
            m11: m * l * l,
            m22: m + p.carriage_mass(),
            m23: m * s,
            ss: s * s,
            inv_d0: 1.0 / m00,
        })
    }

    /// L D Lᵀ of M at angles `a` and carriage displacement b, as `Ldl4::of` computes it.
    #[inline(always)]
    fn factor(&self, a: &Angles, b: f64) -> Option<Ldl4> {
        let (m, s) = (self.crane.p.m_L, self.crane.p.s_L);
        // The state-dependent entries of M, the lower triangle by rows.
        let a10 = self.ml * a.cos_r;
        let a20 = m * a.cos_l;
        let a30 = m * (s * a.cos_l - b * a.sin_l);
        let a21 = self.ml * a.cos_rl;
        let a31 = self.ml * (s * a.cos_rl + b * a.sin_rl);
        let a33 = self.crane.p.J_Lx + m * (self.ss + b * b);
        let positive = |d: f64| !(d.is_nan() || d <= 0.0);
        // Column 0: d₀ = M₀₀, w_i0 = M_i0, l_i0 = w_i0 / d₀.
        let inv0 = self.inv_d0;
        let (l10, l20, l30) = (a10 * inv0, a20 * inv0, a30 * inv0);
        // Column 1.
        let d1 = self.m11 - a10 * l10;
        if !positive(d1) {
            return None;
        }
        let inv1 = 1.0 / d1;
        let w21 = a21 - a20 * l10;
        let w31 = a31 - a30 * l10;
        let (l21, l31) = (w21 * inv1, w31 * inv1);
        // Column 2.
        let d2 = self.m22 - a20 * l20 - w21 * l21;
        if !positive(d2) {
            return None;
        }
        let inv2 = 1.0 / d2;
        let w32 = self.m23 - a30 * l20 - w31 * l21;
        let l32 = w32 * inv2;
        // Column 3.
        let d3 = a33 - a30 * l30 - w31 * l31 - w32 * l32;
        if !positive(d3) {
            return None;
        }
        Some(Ldl4 {
            l: [[0.0; 4], [l10, 0.0, 0.0, 0.0], [l20, l21, 0.0, 0.0], [l30, l31, l32, 0.0]],
            inv: [inv0, inv1, inv2, 1.0 / d3],
        })
    }

    /// (q̇, q̈) at `x` with its state-only terms.
    #[inline(always)]
    fn derivative(&self, x: &CraneState, terms: &StateTerms) -> Option<CraneState> {
        let m = self.factor(&terms.angles, x.q[B_C])?;
        let free = m.solve(&self.crane.rhs(x, self.u, terms));
        let crane = self.crane;
        // Both drives strictly inside their travel (the common case): no stop holds one, as
        // `with_stop_reactions` finds first; checked here without the call.
        let inside = |k: usize| {
            let (v, t) = (x.q[STOP_COORDS[k]], crane.travel(k));
            v > t.min && v < t.max
        };
        let qdd = if inside(0) && inside(1) { free } else { crane.with_stop_reactions(&m, x, free)?.0 };
        Some(CraneState { q: x.qd, qd: qdd })
    }

    /// One classical Runge–Kutta step of length h from `e`, then the end stops.
    pub(crate) fn rk4_step(&self, e: &EvaluatedState, h: f64) -> Option<(CraneState, Contacts)> {
        let crane = self.crane;
        let x = e.state();
        // Each stage's angles are the step's start angles turned by the stage offset s k.q.
        let stage = |k: &CraneState, s: f64| {
            let xs = CraneState { q: x.q + k.q * s, qd: x.qd + k.qd * s };
            let angles = e.terms().angles.turned(s * k.q[PHI_R], s * k.q[PHI_L]);
            self.derivative(&xs, &StateTerms { angles, friction: crane.friction(&xs.qd) })
        };
        let k1 = self.derivative(x, e.terms())?;
        let k2 = stage(&k1, 0.5 * h)?;
        let k3 = stage(&k2, 0.5 * h)?;
        let k4 = stage(&k3, h)?;
        let mut next = rk4_combination(x, [&k1, &k2, &k3, &k4], h);
        let hit = crane.clamp_to_stops(&mut next);
        if hit[0] || hit[1] {
            next.qd = crane.impact(&next, self.u, hit, h)?;
        }
        let contacts =
            Contacts { trolley: crane.at_stop(0, &next).is_some(), carriage: crane.at_stop(1, &next).is_some() };
        let finite = next.q.iter().chain(next.qd.iter()).all(|v| v.is_finite());
        finite.then_some((next, contacts))
    }
}

/// x + (k₁ + 2 k₂ + 2 k₃ + k₄) h/6, the classical Runge–Kutta combination of the stages'
/// derivatives (evaluated as (k₁ + (k₂ + k₃)·2 + k₄)·(h/6)).
pub(crate) fn rk4_combination(x: &CraneState, [k1, k2, k3, k4]: [&CraneState; 4], h: f64) -> CraneState {
    CraneState {
        q: x.q + (k1.q + (k2.q + k3.q) * 2.0 + k4.q) * (h / 6.0),
        qd: x.qd + (k1.qd + (k2.qd + k3.qd) * 2.0 + k4.qd) * (h / 6.0),
    }
}

impl Crane {
    /// Puts a drive that crossed its stop back on it; returns which of them hit it moving
    /// outwards ([`crate::end_stops::clamp_at_stops`]).
    pub(crate) fn clamp_to_stops(&self, next: &mut CraneState) -> [bool; 2] {
        let stops = std::array::from_fn(|k| (STOP_COORDS[k], self.travel(k)));
        crate::end_stops::clamp_at_stops(next.q.as_mut_slice(), next.qd.as_slice(), stops)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Vec4, Y_T};

    fn crane() -> Crane {
        crate::CranePlant::crane_from(&fmu::Values::from_start(crate::variables::VARIABLES))
    }

    /// The step as it was before the unrolled stages: every stage through the general
    /// `Crane::acceleration_with`, the combination and the stops written out.
    fn general_step(c: &Crane, e: &EvaluatedState, u: &DriveForces, h: f64) -> Option<(CraneState, Contacts)> {
        let x = e.state();
        let derivative = |xs: &CraneState, terms: &StateTerms| {
            c.acceleration_with(xs, terms, u).map(|(qdd, _)| CraneState { q: xs.qd, qd: qdd })
        };
        let stage = |k: &CraneState, s: f64| {
            let xs = CraneState { q: x.q + k.q * s, qd: x.qd + k.qd * s };
            let angles = e.terms().angles.turned(s * k.q[PHI_R], s * k.q[PHI_L]);
            derivative(&xs, &StateTerms { angles, friction: c.friction(&xs.qd) })
        };
        let k1 = derivative(x, e.terms())?;
        let k2 = stage(&k1, 0.5 * h)?;
        let k3 = stage(&k2, 0.5 * h)?;
        let k4 = stage(&k3, h)?;
        let mut next = CraneState {
            q: x.q + (k1.q + (k2.q + k3.q) * 2.0 + k4.q) * (h / 6.0),
            qd: x.qd + (k1.qd + (k2.qd + k3.qd) * 2.0 + k4.qd) * (h / 6.0),
        };
        let mut hit = [false; 2];
        for (k, &j) in STOP_COORDS.iter().enumerate() {
            let t = c.travel(k);
            if next.q[j] >= t.max {
                next.q[j] = t.max;
                hit[k] = next.qd[j] > 0.0;
            } else if next.q[j] <= t.min {
                next.q[j] = t.min;
                hit[k] = next.qd[j] < 0.0;
            }
        }
        if hit[0] || hit[1] {
            next.qd = c.impact(&next, u, hit, h)?;
        }
        let contacts = Contacts { trolley: c.at_stop(0, &next).is_some(), carriage: c.at_stop(1, &next).is_some() };
        let finite = next.q.iter().chain(next.qd.iter()).all(|v| v.is_finite());
        finite.then_some((next, contacts))
    }

    fn bits(x: &CraneState) -> [u64; 8] {
        std::array::from_fn(|i| if i < 4 { x.q[i] } else { x.qd[i - 4] }.to_bits())
    }

    #[test]
    fn the_unrolled_factor_is_the_general_one_to_the_bit() {
        // The nominal crane and a lighter load on a shorter rope with its centre of gravity
        // further below the carriage.
        let mut other = crane();
        (other.p.m_L, other.p.l_R0, other.p.mechanics.s_L) = (300.0, 2.0, 0.37);
        for c in [crane(), other] {
            for k in 0..2_000 {
                let t = k as f64;
                let q = Vec4::new(0.0, 1.4 * (0.37 * t).sin(), 0.3 * (0.11 * t).cos(), 1.4 * (0.23 * t).sin());
                let e = c.evaluated(CraneState { q, qd: Vec4::zeros() });
                let general = Ldl4::of(&c.p.mass_matrix_with(&e.terms().angles, q[B_C])).unwrap();
                let u = DriveForces { trolley: 0.0, carriage: 0.0 };
                let unrolled = Stages::new(&c, &u).unwrap().factor(&e.terms().angles, q[B_C]).unwrap();
                assert_eq!(general.l.map(|r| r.map(f64::to_bits)), unrolled.l.map(|r| r.map(f64::to_bits)), "{q}");
                assert_eq!(general.inv.map(f64::to_bits), unrolled.inv.map(f64::to_bits), "{q}");
            }
        }
    }

    /// 60 s of PD tracking of a figure eight on both axes at 1 ms, then 5 s with the carriage
    /// pressed against its stop and the trolley driven into its own: the unrolled step and
    /// the general one agree on every state to the bit.
    #[test]
    fn the_unrolled_step_is_the_general_step_to_the_bit_over_a_closed_loop_and_the_stops() {
        let c = Crane { trolley_travel: crate::dynamics::Travel { min: -1.0, max: 0.6 }, ..crane() };
        let h = 1e-3;
        let mut e = c.evaluated(CraneState { q: Vec4::zeros(), qd: Vec4::zeros() });
        let (mut contacts_seen, mut steps) = ([0usize; 2], 0);
        for k in 0..65_000 {
            let t = k as f64 * h;
            let x = *e.state();
            let u = if t < 60.0 {
                let w = std::f64::consts::TAU / 20.0;
                let (y_ref, b_ref) = (0.5 * (w * t).sin(), 0.2 * (2.0 * w * t).sin());
                DriveForces {
                    trolley: 26_000.0 * (y_ref - x.q[Y_T]) - 12_000.0 * x.qd[Y_T],
                    carriage: 15_000.0 * (b_ref - x.q[B_C]) - 7_000.0 * x.qd[B_C],
                }
            } else {
                DriveForces { trolley: 2_000.0, carriage: 3_000.0 }
            };
            let fast = c.rk4_step_from(&e, &u, h).unwrap();
            let general = general_step(&c, &e, &u, h).unwrap();
            assert_eq!(bits(&fast.0), bits(&general.0), "t = {t}: {:?} vs {:?}", fast.0, general.0);
            assert_eq!(fast.1, general.1, "t = {t}");
            contacts_seen[0] += usize::from(fast.1.trolley);
            contacts_seen[1] += usize::from(fast.1.carriage);
            e = c.evaluated(fast.0);
            steps += 1;
        }
        assert_eq!(steps, 65_000);
        // The stops were exercised: both drives were held on theirs for seconds.
        assert!(contacts_seen.iter().all(|&n| n > 3_000), "{contacts_seen:?}");
    }
}
