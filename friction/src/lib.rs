//! Drive friction F(v) = (F_c + (F_s − F_c) e^{−(v/v_s)²}) · tanh(v/v_ε).
//!
//! The plant simulates it and the controller's friction feedforward compensates it, so the
//! law is defined once. The tanh regularisation keeps the force continuous so that the
//! plant's integrator needs no stick/slip events; below v_ε a drive creeps instead of
//! sticking. Evaluated several times per plant step and once per axis per controller tick,
//! so the shortcuts below are chosen to change no bit of the result.

/// The friction parameters of one drive (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// F_c, sliding (Coulomb) friction (N).
    pub coulomb: f64,
    /// F_s ≥ F_c, breakaway (static) friction (N).
    pub static_: f64,
    /// v_s, Stribeck velocity (m/s).
    pub stribeck_velocity: f64,
    /// v_ε, velocity of the tanh regularisation (m/s).
    pub regularisation_velocity: f64,
}

impl Friction {
    /// The slope dF/dv at rest, F_s / v_ε: what a creeping drive feels as viscous damping.
    pub fn creep_slope(&self) -> f64 {
        self.static_ / self.regularisation_velocity
    }

    /// The friction force at velocity v, with the sign of v.
    #[inline]
    pub fn force(&self, v: f64) -> f64 {
        if v == 0.0 {
            // tanh(±0) = ±0 and the level is finite and ≥ 0: the product is v itself.
            return v;
        }
        self.level(v) * tanh(v / self.regularisation_velocity)
    }

    /// The Stribeck level F_c + (F_s − F_c) e^{−(v/v_s)²} at speed |v|.
    #[inline]
    pub fn level(&self, v: f64) -> f64 {
        let stribeck = (v / self.stribeck_velocity).powi(2);
        let excess = self.static_ - self.coulomb;
        // Above the Stribeck range the hump is below half an ulp of F_c whenever
        // (F_s − F_c) e^{−40} < F_c 2^{−54}, i.e. F_s − F_c < 13 F_c: the sum rounds to F_c
        // exactly, so the exponential is skipped without changing a bit.
        if stribeck > 40.0 && excess < 13.0 * self.coulomb {
            self.coulomb
        } else {
            self.coulomb + excess * (-stribeck).exp()
        }
    }

    /// The breakaway force of true stiction: what a drive at rest holds before it slips.
    pub fn breakaway(&self) -> f64 {
        self.static_.max(self.coulomb)
    }

    /// Stick-slip friction of a sliding drive: the Stribeck level against the direction of
    /// sliding `direction` (±1), without the tanh regularisation. At rest the force is the
    /// constraint's, up to [`Friction::breakaway`]; the plant switches between the two
    /// (plant/src/hold.rs), so a drive sticks instead of creeping.
    pub fn sliding_force(&self, v: f64, direction: f64) -> f64 {
        self.level(v) * direction
    }
}

/// tanh x to within two ulps, cheaper than the library call over the range a drive passes
/// through when it starts, stops or creeps: from one exponential, 1 − 2/(e^{2|x|} + 1),
/// where that is accurate (|x| ≥ 0.55, so tanh |x| ≥ 1/2 and the subtraction loses
/// nothing); nearer 0 from e^{−2|x|} − 1 computed without cancellation (exp_m1), as −t/(t + 2).
#[inline]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    if a >= 20.0 {
        // 1 − tanh 20 = 8.5e-18, below half an ulp of 1.
        1.0f64.copysign(x)
    } else if a >= 0.55 {
        (1.0 - 2.0 / ((2.0 * a).exp() + 1.0)).copysign(x)
    } else {
        // Also NaN, which propagates.
        let t = (-2.0 * a).exp_m1();
        (-t / (t + 2.0)).copysign(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TROLLEY: Friction =
        Friction { coulomb: 250.0, static_: 350.0, stribeck_velocity: 0.02, regularisation_velocity: 1e-3 };
    const CARRIAGE: Friction =
        Friction { coulomb: 150.0, static_: 250.0, stribeck_velocity: 0.005, regularisation_velocity: 1e-3 };

    /// The law as written, without the Stribeck shortcuts (and with this crate's tanh).
    fn law(f: &Friction, v: f64) -> f64 {
        (f.coulomb + (f.static_ - f.coulomb) * (-(v / f.stribeck_velocity).powi(2)).exp())
            * tanh(v / f.regularisation_velocity)
    }

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn tanh_is_within_two_ulps_of_the_library_odd_and_monotonic() {
        let mut worst = 0;
        let mut previous = -1.0;
        // Down to the subnormals near 0, where −t/(t + 2) must still give x.
        let tiny = [-1e-300, -1e-20, -1e-9, 1e-9, 1e-20, 1e-300, 5e-324];
        for x in tiny {
            assert!(ulps(tanh(x), x.tanh()) <= 2, "{x:e}");
        }
        for k in -300_000..=300_000 {
            let x = k as f64 * 1e-4;
            let t = tanh(x);
            worst = worst.max(ulps(t, x.tanh()));
            assert_eq!(tanh(-x).to_bits(), (-t).to_bits(), "odd at {x}");
            assert!(t >= previous, "monotonic at {x}: {t} after {previous}");
            previous = t;
        }
        assert!(worst <= 2, "worst {worst} ulps");
        for x in [0.55, 20.0] {
            // Either side of each switch.
            for y in [x - 1e-15, x, x + 1e-15] {
                assert!(ulps(tanh(y), y.tanh()) <= 2, "{y}");
            }
        }
        assert!(tanh(f64::INFINITY) == 1.0 && tanh(f64::NEG_INFINITY) == -1.0 && tanh(f64::NAN).is_nan());
    }

    #[test]
    fn the_shortcuts_change_no_bit() {
        let hump_dominant = Friction { coulomb: 1.0, static_: 13.9, ..TROLLEY };
        let no_coulomb = Friction { coulomb: 0.0, static_: 100.0, ..CARRIAGE };
        let none = Friction { coulomb: 0.0, static_: 0.0, ..CARRIAGE };
        for f in [TROLLEY, CARRIAGE, hump_dominant, no_coulomb, none] {
            let mut above = 0;
            for k in -20_000..=20_000 {
                let v = k as f64 * 1e-5 * (1.0 + 1e-9 * k as f64);
                assert_eq!(f.force(v).to_bits(), law(&f, v).to_bits(), "{f:?} at v = {v}");
                above += ((v / f.stribeck_velocity).powi(2) > 40.0) as usize;
            }
            assert!(above > 1000, "the sweep covers the region above the Stribeck range: {above}");
            for v in [0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e3, -1e3] {
                assert_eq!(f.force(v).to_bits(), law(&f, v).to_bits(), "{f:?} at v = {v:e}");
            }
        }
    }

    #[test]
    fn stick_slip_slides_at_the_level_without_regularisation_and_breaks_away_at_the_static_force() {
        let f = TROLLEY;
        assert_eq!(f.breakaway(), 350.0);
        // Sliding: the level with the direction's sign, even at creep speed, where the
        // regularised law has almost nothing (0.35 N at 1 um/s).
        assert_eq!(f.sliding_force(1e-6, 1.0), f.level(1e-6));
        assert!((f.sliding_force(1e-6, -1.0) + 350.0).abs() < 1e-6);
        assert!(f.force(1e-6).abs() < 0.36);
        // Well above the Stribeck range the level is F_c, and the two laws agree there.
        assert_eq!(f.sliding_force(0.5, 1.0), 250.0);
        assert_eq!(f.force(0.5), f.sliding_force(0.5, 1.0));
        // A breakaway below the Coulomb level is read as the Coulomb level.
        assert_eq!(Friction { static_: 100.0, ..f }.breakaway(), 250.0);
    }

    #[test]
    fn friction_opposes_motion_breaks_away_at_the_static_force_and_slides_at_coulomb() {
        let f = TROLLEY;
        assert_eq!(f.force(0.0), 0.0);
        assert!(f.force(-0.1) < 0.0 && f.force(0.1) > 0.0);
        // Near breakaway the law by hand, with the library's exp and tanh: (250 + 100 e^{-1/16})
        // tanh 5 = 343.91 N; the crate's tanh is within two ulps, so 1e-12 relative holds.
        let by_hand = (250.0 + 100.0 * (-0.0625f64).exp()) * 5.0f64.tanh();
        assert!((f.force(0.005) - by_hand).abs() <= 1e-12 * by_hand, "near breakaway: {}", f.force(0.005));
        // Breakaway at F_s: the level force / tanh(v/v_eps) at v -> 0 is F_s less the Stribeck
        // term's first order, (F_s - F_c)(v/v_s)^2 (0.25 N at 1 mm/s, 0.1 mN at 20 um/s).
        for v in [1e-3, 2e-5] {
            let level = f.force(v) / (v / f.regularisation_velocity).tanh();
            let first_order = (f.static_ - f.coulomb) * (v / f.stribeck_velocity).powi(2);
            assert!(level <= 350.0 && 350.0 - level <= first_order * (1.0 + 1e-6), "{v}: {level}");
        }
        assert!((f.force(1.0) - 250.0).abs() < 1e-6);
        assert_eq!(f.force(0.3), -f.force(-0.3));
    }
}
