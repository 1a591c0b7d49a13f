//! Positions and angles between encoder counts, from the measured velocities.
//!
//! A quantised position moves the feedback force by a whole count's worth when the true
//! position crosses a count boundary. At rest, the loop settles where the error sits on
//! such a boundary and the count flips every few periods: the torques chatter by one count
//! times the position gains (measured on fig8 with the mismatch variant and the coupled
//! design: ±0.56 N·m on the trolley, ±0.5 N·m on the carriage every 3 ms, from the
//! carriage count). The drives measure velocity, so the controller knows how the position
//! moves between counts: a complementary filter integrates the measured velocity and pulls
//! the result towards the counts with the time constant τ (`encoder_filter_time`),
//!
//!   x̂⁻ = x̂ + T (v_{k−1} + v_k)/2,   x̂ = x̂⁻ + (T/τ)(q_k − x̂⁻).
//!
//! With the measured velocity equal to the true one, the filter's error e = x̂ − x obeys
//! e⁺ = (1 − T/τ)(e + trapezoid error) + (T/τ)·(quantisation error), independently of the
//! loop: the loop's linearisation (the whole-loop certificate) is that of the exact
//! positions, and the counts reach the feedback low-passed at 1/τ. τ = 0 passes the counts
//! through (the paper).

/// The filter's state: the four positions q̂ and the last measured velocities.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EncoderFilter {
    pub position: [f64; 4],
    pub velocity: [f64; 4],
}

impl EncoderFilter {
    /// Starts at the measured positions.
    pub fn reset(&mut self, q: &[f64; 4], qd: &[f64; 4]) {
        self.position = *q;
        self.velocity = *qd;
    }

    /// One period T with the counts q and velocities q̇; returns the positions the law uses.
    /// τ = 0 (or τ ≤ T) returns the counts.
    pub fn update(&mut self, q: &[f64; 4], qd: &[f64; 4], period: f64, time_constant: f64) -> [f64; 4] {
        if time_constant <= period {
            self.reset(q, qd);
            return *q;
        }
        let k = period / time_constant;
        for i in 0..4 {
            let predicted = self.position[i] + 0.5 * period * (self.velocity[i] + qd[i]);
            self.position[i] = predicted + k * (q[i] - predicted);
        }
        self.velocity = *qd;
        self.position
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(x: f64, resolution: f64) -> f64 {
        (x / resolution).round() * resolution
    }

    #[test]
    fn the_counts_pass_through_without_a_time_constant() {
        let mut f = EncoderFilter::default();
        let q = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(f.update(&q, &[0.5; 4], 1e-3, 0.0), q);
    }

    #[test]
    fn a_ramp_between_counts_is_followed_within_a_small_part_of_a_count() {
        // 1 mm/s over 0.1 mm counts: the counts step every 0.1 s, the filter follows the ramp.
        let (res, v, t_s) = (1e-4, 1e-3, 1e-3);
        let mut f = EncoderFilter::default();
        f.reset(&[0.0; 4], &[v; 4]);
        let (mut worst_filter, mut worst_count) = (0.0f64, 0.0f64);
        for k in 1..=5000 {
            let x = v * k as f64 * t_s;
            let q = count(x, res);
            let out = f.update(&[q; 4], &[v; 4], t_s, 0.1);
            if k > 1000 {
                worst_filter = worst_filter.max((out[0] - x).abs());
                worst_count = worst_count.max((q - x).abs());
            }
        }
        assert!(worst_count >= 0.49 * res, "{worst_count}");
        assert!(worst_filter < 0.1 * res, "filter {worst_filter} vs count {worst_count}");
    }

    #[test]
    fn a_position_dithering_across_a_boundary_barely_moves_the_output() {
        // The true position oscillates ±0.01 mm around a count boundary at 150 Hz.
        let (res, t_s) = (1e-4, 1e-3);
        let mut f = EncoderFilter::default();
        let w = 2.0 * std::f64::consts::PI * 150.0;
        let x0 = 0.5 * res;
        f.reset(&[count(x0, res); 4], &[0.0; 4]);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 1..=4000 {
            let t = k as f64 * t_s;
            let (x, v) = (x0 + 1e-5 * (w * t).sin(), 1e-5 * w * (w * t).cos());
            let out = f.update(&[count(x, res); 4], &[v; 4], t_s, 0.1)[0];
            if k > 2000 {
                (lo, hi) = (lo.min(out), hi.max(out));
            }
        }
        // The counts jump by a whole count; the filter's output moves by a fraction of it.
        assert!(hi - lo < 0.35 * res, "{lo} {hi}");
        assert!((0.5 * (hi + lo) - x0).abs() < 0.3 * res, "{lo} {hi}");
    }
}
