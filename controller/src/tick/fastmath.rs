//! Trigonometry of small angles for the tick (`Config::fast_math`, on by default), cheaper
//! than the library's and within a stated, tested bound of it.
//!
//! The tick's angles (the measured φ_R and φ_L, the reference φ_L) stay below 0.5 rad in
//! operation: the supervision's `angle_max` faults a larger reading. There sin and cos are
//! their Taylor polynomials in z = x², evaluated side by side (two independent chains, no
//! call, no branch but the range test):
//!
//!   sin x = x + x z (−1/3! + z (1/5! − … + z/15!)),   cos x = 1 + z (−1/2! + z (1/4! − … + z/14!)),
//!
//! truncated where the next term is below 3·10⁻²⁰ relative at |x| = 0.5 (x¹⁷/17!, x¹⁶/16!).
//! What is left is the rounding of the evaluation: within [`SIN_COS_ULPS`] units in the last
//! place of the library's result (the tests sweep the range and its edges). Beyond 0.5 rad, and
//! for a value that is not finite, the library's functions are used. tan x, where sin and cos
//! of x are at hand, is their quotient: within [`TAN_ULPS`] of the library's.

/// |x| up to which [`sin_cos`] evaluates its polynomials.
pub const SMALL_ANGLE: f64 = 0.5;

/// 2⁻²⁷: below it sin x rounds to x and cos x to 1.
const TINY: f64 = 1.0 / 134_217_728.0;

/// The bound of [`sin_cos`] against `f64::sin_cos`, in units in the last place.
pub const SIN_COS_ULPS: u64 = 2;

/// The bound of sin x / cos x (both from [`sin_cos`]) against `f64::tan`, in units in the
/// last place, for |x| ≤ [`SMALL_ANGLE`].
pub const TAN_ULPS: u64 = 4;

/// 1/n! as the compiler rounds it.
const fn inverse_factorial(n: u32) -> f64 {
    let mut f = 1.0;
    let mut k = 2;
    while k <= n {
        f *= k as f64;
        k += 1;
    }
    1.0 / f
}

/// The coefficients of z¹ … z⁷ in (sin x − x)/x and of z¹ … z⁷ in cos x − 1.
const SIN: [f64; 7] = [
    -inverse_factorial(3),
    inverse_factorial(5),
    -inverse_factorial(7),
    inverse_factorial(9),
    -inverse_factorial(11),
    inverse_factorial(13),
    -inverse_factorial(15),
];
const COS: [f64; 7] = [
    -inverse_factorial(2),
    inverse_factorial(4),
    -inverse_factorial(6),
    inverse_factorial(8),
    -inverse_factorial(10),
    inverse_factorial(12),
    -inverse_factorial(14),
];

/// (sin x, cos x): by the polynomials for |x| ≤ [`SMALL_ANGLE`], else the library's.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let a = x.abs();
    if a.is_nan() || a > SMALL_ANGLE {
        return x.sin_cos();
    }
    if a < TINY {
        // x³/6 is below half an ulp of x and x²/2 below half an ulp of 1 (this keeps −0).
        return (x, 1.0);
    }
    let z = x * x;
    let (mut s, mut c) = (SIN[6], COS[6]);
    for k in (0..6).rev() {
        s = s * z + SIN[k];
        c = c * z + COS[k];
    }
    (x + x * z * s, 1.0 + z * c)
}

/// sin and cos of x, the library's or [`sin_cos`] as the configuration says.
#[inline]
pub fn sin_cos_as(fast: bool, x: f64) -> (f64, f64) {
    if fast {
        sin_cos(x)
    } else {
        x.sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// Every angle of a dense sweep of ±0.5 rad (and its edges, the subnormals, ±0) within the
    /// stated bounds of the library's sin, cos and tan; the signs and zero kept exactly.
    #[test]
    fn small_angles_are_within_the_stated_ulps_of_the_library() {
        let (mut worst_sin, mut worst_cos, mut worst_tan) = (0, 0, 0);
        let edges = [0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e-9, -1e-9, SMALL_ANGLE, -SMALL_ANGLE];
        let sweep = (-500_000..=500_000).map(|k| k as f64 * 1e-6 * (1.0 + 1e-9 * (k % 7) as f64));
        for x in edges.into_iter().chain(sweep).filter(|x| x.abs() <= SMALL_ANGLE) {
            let (s, c) = sin_cos(x);
            worst_sin = worst_sin.max(ulps(s, x.sin()));
            worst_cos = worst_cos.max(ulps(c, x.cos()));
            worst_tan = worst_tan.max(ulps(s / c, x.tan()));
            assert_eq!(s.is_sign_negative(), x.is_sign_negative(), "{x:e}");
        }
        assert!(worst_sin <= SIN_COS_ULPS && worst_cos <= SIN_COS_ULPS, "sin {worst_sin}, cos {worst_cos} ulps");
        assert!(worst_tan <= TAN_ULPS, "tan {worst_tan} ulps");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    /// Beyond the small angles, and for values that are not finite, the library's bits.
    #[test]
    fn large_angles_and_non_finite_values_are_the_librarys() {
        for x in [0.500_000_000_000_001, -0.6, 1.0, 3.0, -100.0, 1e300, f64::INFINITY] {
            let (s, c) = sin_cos(x);
            assert_eq!((s.to_bits(), c.to_bits()), (x.sin().to_bits(), x.cos().to_bits()), "{x}");
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!(sin_cos_as(false, 0.3), 0.3f64.sin_cos());
        assert_eq!(sin_cos_as(true, 0.3), sin_cos(0.3));
    }

    /// The law with these functions against the law with the library's, on the same
    /// measurements: moves of both axes to held tilts of ±0.04 rad and back, a sway on the
    /// readings, the load mass ramped from 930 to 1500 kg in between (the coupled and sliding
    /// gains, the exact statics, the observers and the integrators all on, as by default).
    /// Every tick's torques agree within 1e-12 of the torque limit and the estimates within
    /// 1e-12 of the force limit (measured: 6e-15 both; the trigonometry differs by two ulps, some 4e-16 relative; the
    /// observers and integrators carry it on, they do not grow it).
    #[test]
    fn the_law_with_fast_trigonometry_stays_within_its_bound_of_the_library() {
        use crate::config::{Config, Measurement};
        use crate::interfaces::variables::VARIABLES;
        use crate::model::OperatingPoint;
        use crate::tick::law::Controller;
        let cfg = Config::from_values(&fmu::Values::from_start(VARIABLES)).unwrap();
        assert!(cfg.fast_math, "on by default");
        let limits = cfg.force_limit;
        let k_g = [cfg.model.k_GT, cfg.model.k_GC];
        let mut fast = Controller::designed(cfg.clone(), None).unwrap();
        let mut library = Controller::designed(Config { fast_math: false, ..cfg }, None).unwrap();
        let mut m = Measurement {
            q: [0.0; 4],
            qd: [0.0; 4],
            op: OperatingPoint { l_R0: 4.85, m_L: 930.0 },
            targets: [0.0, 0.0],
        };
        fast.start(&m, 0.0);
        library.start(&m, 0.0);
        let (mut worst_torque, mut worst_estimate, mut differing) = (0.0f64, 0.0f64, 0);
        for k in 0..24_000 {
            let t = k as f64 * 1e-3;
            m.targets = [[1.5, 0.04], [0.0, 0.0], [-1.0, -0.04]][(k / 4000) % 3];
            // The load mass ramps over 3 s (a step would be a fault).
            m.op.m_L = 930.0 + 570.0 * ((k as f64 - 12_000.0) / 3000.0).clamp(0.0, 1.0);
            let r = fast.last().reference;
            let (s, c) = (7.0 * t).sin_cos();
            let sway = [2e-5, 4e-5, -3e-5, 5e-5];
            m.q = std::array::from_fn(|i| r.q[i] + sway[i] * s);
            m.qd = std::array::from_fn(|i| r.qd[i] + 7.0 * sway[i] * c);
            let (a, b) = (fast.tick(&m, t, None), library.tick(&m, t, None));
            differing += (a.torque != b.torque) as usize;
            for i in 0..2 {
                worst_torque = worst_torque.max((a.torque[i] - b.torque[i]).abs() * k_g[i] / limits[i]);
                worst_estimate = worst_estimate.max((a.estimate[i] - b.estimate[i]).abs() / limits[i]);
            }
        }
        assert!(!fast.state().supervision.any(), "the readings stay plausible: {:?}", fast.state().supervision.faults);
        // The functions differ somewhere: the comparison compares something.
        assert!(differing > 1000, "{differing} ticks with other torques");
        println!("worst torque {worst_torque:e}, estimate {worst_estimate:e} of the limits, {differing} ticks differ");
        assert!(
            worst_torque <= 1e-12 && worst_estimate <= 1e-12,
            "torque {worst_torque:e}, estimate {worst_estimate:e}"
        );
    }
}
