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
//!
//! A count says more than where the position is on average: the true position lies within
//! half a count r of it (the plant rounds to the nearest count). With r known
//! (`encoder_resolution_position`, `encoder_resolution_angle`), the pull acts only on what
//! lies beyond that, and the result is kept inside it,
//!
//!   x̂ = clamp(x̂⁻ + (T/τ) dz(q_k − x̂⁻), q_k − r/2, q_k + r/2),  dz(e) = e − clamp(e, −r/2, r/2),
//!
//! so that at rest the positions stay where the measured velocities put them instead of
//! settling on the count. Why: the pull alone hands the law an error of up to half a count
//! at rest, which the integrator and the stiff rest gains answer by moving the drive across
//! the boundary and back: with a held 16° tilt on the mismatch plant (0.1 mm / 0.01° counts)
//! y_T and b_C each toggled by one count at 1.2 Hz, the torques by 0.51 / 0.20 N·m peak to
//! peak. A velocity error can move the estimate only to the interval's edge, so its error
//! stays within one count (half a count from the reading, which lies within half a count
//! of the truth).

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
    /// τ = 0 (or τ ≤ T) returns the counts. `resolution` = [position, angle] counts (on
    /// y_T, b_C and φ_R, φ_L); 0 leaves that coordinate's pull as it is, without the interval.
    pub fn update(
        &mut self,
        q: &[f64; 4],
        qd: &[f64; 4],
        period: f64,
        time_constant: f64,
        resolution: [f64; 2],
    ) -> [f64; 4] {
        self.update_with_gain(q, qd, period, time_constant, period / time_constant, resolution)
    }

    /// [`EncoderFilter::update`] with its gain `k` = period / time_constant already known.
    pub fn update_with_gain(
        &mut self,
        q: &[f64; 4],
        qd: &[f64; 4],
        period: f64,
        time_constant: f64,
        k: f64,
        resolution: [f64; 2],
    ) -> [f64; 4] {
        if time_constant <= period {
            self.reset(q, qd);
            return *q;
        }
        for i in 0..4 {
            let predicted = self.position[i] + 0.5 * period * (self.velocity[i] + qd[i]);
            let half = 0.5 * resolution[i % 2];
            self.position[i] = if half > 0.0 {
                let error = q[i] - predicted;
                let beyond = error - error.clamp(-half, half);
                (predicted + k * beyond).clamp(q[i] - half, q[i] + half)
            } else {
                predicted + k * (q[i] - predicted)
            };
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
        assert_eq!(f.update(&q, &[0.5; 4], 1e-3, 0.0, [0.0; 2]), q);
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
            let out = f.update(&[q; 4], &[v; 4], t_s, 0.1, [0.0; 2]);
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
            let out = f.update(&[count(x, res); 4], &[v; 4], t_s, 0.1, [0.0; 2])[0];
            if k > 2000 {
                (lo, hi) = (lo.min(out), hi.max(out));
            }
        }
        // The counts jump by a whole count; the filter's output moves by a fraction of it.
        assert!(hi - lo < 0.35 * res, "{lo} {hi}");
        assert!((0.5 * (hi + lo) - x0).abs() < 0.3 * res, "{lo} {hi}");
    }

    #[test]
    fn with_the_count_known_a_position_at_rest_between_counts_stays_where_it_is() {
        // At rest 0.3 counts off the reading: the pull alone settles on the count, with the
        // count known the filter keeps the position the velocities put it at.
        let (res, t_s) = (1e-4, 1e-3);
        let x = 2.3 * res;
        let run = |resolution: [f64; 2]| {
            let mut f = EncoderFilter::default();
            f.reset(&[x; 4], &[0.0; 4]);
            let mut out = [0.0; 4];
            for _ in 0..20_000 {
                out = f.update(&[count(x, res); 4], &[0.0; 4], t_s, 1.0, resolution);
            }
            out
        };
        let pulled = run([0.0; 2]);
        assert!((pulled[0] - count(x, res)).abs() < 1e-3 * res, "{pulled:?}");
        let kept = run([res, res]);
        assert!(kept.iter().all(|&p| (p - x).abs() < 1e-12), "{kept:?}");
    }

    #[test]
    fn with_the_count_known_the_positions_never_leave_half_a_count_of_the_reading() {
        // A ramp at 1 mm/s with the velocity read 20 % high, and a start 3 counts off: the
        // output stays inside [q − r/2, q + r/2] of every reading, and follows the ramp
        // within a count.
        let (res, angle, v, t_s) = (1e-4, 1.7e-4, 1e-3, 1e-3);
        let mut f = EncoderFilter::default();
        f.reset(&[3.0 * res, 3.0 * angle, 3.0 * res, 3.0 * angle], &[1.2 * v; 4]);
        let mut worst = 0.0f64;
        for k in 1..=5000 {
            let x = v * k as f64 * t_s;
            let q = [count(x, res), count(x, angle), count(x, res), count(x, angle)];
            let out = f.update(&q, &[1.2 * v; 4], t_s, 0.1, [res, angle]);
            for i in 0..4 {
                let r = if i % 2 == 0 { res } else { angle };
                assert!(
                    (out[i] - q[i]).abs() <= 0.5 * r * (1.0 + 1e-12),
                    "k {k}, coordinate {i}: {} vs {}",
                    out[i],
                    q[i]
                );
            }
            worst = worst.max((out[0] - x).abs());
        }
        assert!(worst <= res, "{worst}");
    }
}
