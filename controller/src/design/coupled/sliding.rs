//! Friction-regime gains (`sliding_gains`): the sliding table's share of each drive's
//! feedback by its speed, the table's force maxima by the load mass, and the blend of the
//! stiff and sliding rows the law applies ([`Sliding`] is configured in [`crate::config`]).

use crate::config::Sliding;
use crate::design::coupled::lqr::CoupledGains;

impl Sliding {
    /// The sliding table's share of a drive's feedback at its speed v: tanh²(v/v_s), the
    /// share of its creep slope the friction law F_s tanh(v/v_ε) has lost there when v_s = v_ε
    /// (the slope falls as sech²): the stiffness the rest loop needs goes with the slope that
    /// asks for it.
    pub fn share(&self, v: f64) -> f64 {
        // The friction law's own tanh (two ulps, cheaper than the library's: once per drive
        // and tick).
        let t = crane_friction::tanh(v / self.velocity);
        t * t
    }

    /// The shares of this tick from the drives' speeds and the last tick's shares: the larger
    /// of the share at the speed and the last one decayed over a period. A drive reverses
    /// during a move within tens of milliseconds; at its turning point the stiff rows would
    /// meet a torque delay with their short margin (the friction's creep slope, which lends
    /// them theirs, is there only for that moment), so the sliding rows stay while the last
    /// share decays. With the references at rest the speed scale is `rest_velocity`: the
    /// sliding rows at creep make a loop that is not stable at rest (growth up to 0.5 s⁻¹ at
    /// the table's points), and on the speed scale of the move that loop's own small cycle
    /// keeps them (held tilts with the carriage near its limit: fig6 mismatch ±0.12°, fig7,
    /// envelope-tilt-930); a drive that really slides at rest (settling after a move with a
    /// torque delay) still gets them.
    pub fn shares(&self, speeds: [f64; 2], last: [f64; 2], decay: f64, moving: bool) -> [f64; 2] {
        let scale = if moving { 1.0 } else { self.velocity / self.rest_velocity };
        [0, 1].map(|i| self.share(scale * speeds[i]).max(decay * last[i]))
    }

    /// The sliding table's force maxima at the load mass m_L. Measured why
    /// (examples/delay_margin.rs, the sliding table alone): with the same maxima its delay
    /// margin falls with the load, from 30 ms at 400 kg and 27 ms at 930 kg to 23 ms at
    /// 2000 kg, where a 30 ms torque delay keeps a 5.5 Hz cycle at the torque limits. The
    /// carriage's row sets it (its maximum 250 → 90 N at 2000 kg: 23 → 31 ms; the trolley's
    /// 600 → 300 N: + 1 ms). Falling as 1 / m_L above 1000 kg it gives 27–29 ms at
    /// 1200–2000 kg; the price is the carriage's stiffness against a model error there
    /// (fig8 mismatch at 2000 kg: φ_L max 0.026° → 0.039°).
    pub fn force_at(&self, m_l: f64) -> [f64; 2] {
        let softening = if m_l > self.heavy_mass { (self.heavy_mass / m_l).powf(self.heavy_exponent) } else { 1.0 };
        [self.force[0], self.force[1] * softening]
    }

    /// The decay of a share over one period, e^(−T_s / hold_time) (0 without a hold).
    pub fn decay(&self, period: f64) -> f64 {
        if self.hold_time > 0.0 {
            (-period / self.hold_time).exp()
        } else {
            0.0
        }
    }

    /// The rows of `stiff` and `sliding` as the law blends them: row i from the sliding
    /// table by `shares[i]`.
    pub fn blend(stiff: &CoupledGains, sliding: &CoupledGains, shares: [f64; 2]) -> CoupledGains {
        let mut out = *stiff;
        for (i, w) in shares.into_iter().enumerate() {
            for j in 0..8 {
                out.k[(i, j)] = (1.0 - w) * stiff.k[(i, j)] + w * sliding.k[(i, j)];
            }
            for j in 0..2 {
                out.k_i[(i, j)] = (1.0 - w) * stiff.k_i[(i, j)] + w * sliding.k_i[(i, j)];
            }
        }
        out
    }
}
