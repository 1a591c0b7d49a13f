//! How the plant reports its velocities (`velocity_output`): exact, as a drive differencing
//! its encoder counts, or exact plus seeded Gaussian noise.
//!
//! FMI semantics. The velocity outputs after fmi2DoStep(t, h) are
//! - `exact`: q̇(t + h), the state itself (the default; unchanged bit for bit);
//! - `differenced`: (count(q(t + h)) − count(q(t))) / h, the difference of the position and
//!   angle outputs of this and of the previous communication point over the step, as a drive
//!   computing velocity from its encoder counts (quantised as `encoder_resolution_*`
//!   configures, so a count step of 0.1 mm over 1 ms reads 0.1 m/s). At initialisation no
//!   previous count exists: the outputs are the initial velocities;
//! - `noisy`: q̇(t + h) + σᵢ nᵢ with nᵢ standard Gaussian from a generator seeded with
//!   `velocity_noise_seed`, one draw per signal and communication point (also at
//!   initialisation). The generator's state is part of the FMU state: fmi2Reset starts the
//!   same sequence again, and a restored FMU state continues the sequence it was saved with.

use fmu::{EnumerationItem, EnumerationType, StateError, StateReader, StateWriter};

/// The declared type of `velocity_output`.
pub const VELOCITY_OUTPUT_TYPE: EnumerationType = EnumerationType {
    name: "VelocityOutput",
    description: "What the velocity outputs v_T, omega_R, v_C, omega_L report",
    items: &[
        EnumerationItem { name: "exact", value: 0, description: "The exact velocities of the state" },
        EnumerationItem {
            name: "differenced",
            value: 1,
            description: "Differences of the (quantised) position and angle outputs over the communication step, as a drive computing velocity from its encoder counts",
        },
        EnumerationItem {
            name: "noisy",
            value: 2,
            description: "Exact velocities plus Gaussian noise (velocity_noise_*, seeded by velocity_noise_seed)",
        },
    ],
};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Exact = 0,
    Differenced = 1,
    Noisy = 2,
}

impl Mode {
    pub fn from_integer(i: i32) -> Option<Mode> {
        match i {
            0 => Some(Mode::Exact),
            1 => Some(Mode::Differenced),
            2 => Some(Mode::Noisy),
            _ => None,
        }
    }
}

/// SplitMix64: tiny, full period, and its whole state is one u64 (saved with the FMU state).
fn next_u64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform in (0, 1]: never 0, so that the logarithm of Box–Muller stays finite.
fn uniform(state: &mut u64) -> f64 {
    ((next_u64(state) >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
}

/// A standard Gaussian by Box–Muller (the cosine branch only: one draw, two uniforms).
pub(crate) fn gaussian(state: &mut u64) -> f64 {
    let (u1, u2) = (uniform(state), uniform(state));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The velocity sensor: configuration, generator state and the velocities last reported.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocitySensor {
    pub mode: Mode,
    pub noise_std: [f64; 4],
    pub seed: u64,
    rng: u64,
    /// The velocity outputs of the current communication point (not used with `exact`).
    pub output: [f64; 4],
}

impl VelocitySensor {
    pub fn new(mode: Mode, noise_std: [f64; 4], seed: i32) -> VelocitySensor {
        // The seed's bits, so that every Integer gives its own sequence.
        let seed = u64::from(seed as u32);
        VelocitySensor { mode, noise_std, seed, rng: seed, output: [0.0; 4] }
    }

    fn noisy(&mut self, qd: &[f64; 4]) -> [f64; 4] {
        std::array::from_fn(|i| qd[i] + self.noise_std[i] * gaussian(&mut self.rng))
    }

    /// At initialisation (and fmi2Reset): the generator starts from the seed again.
    pub fn start(&mut self, qd: &[f64; 4]) {
        self.rng = self.seed;
        self.output = match self.mode {
            Mode::Exact | Mode::Differenced => *qd,
            Mode::Noisy => self.noisy(qd),
        };
    }

    /// After a communication step of length h: the counts before and after, the exact
    /// velocities after.
    pub fn after_step(&mut self, counts_before: &[f64; 4], counts_after: &[f64; 4], qd: &[f64; 4], h: f64) {
        self.output = match self.mode {
            Mode::Exact => *qd,
            Mode::Differenced => std::array::from_fn(|i| (counts_after[i] - counts_before[i]) / h),
            Mode::Noisy => self.noisy(qd),
        };
    }

    /// The velocity outputs: the exact ones themselves in `exact` mode (bit for bit).
    pub fn velocities(&self, qd: &[f64; 4]) -> [f64; 4] {
        match self.mode {
            Mode::Exact => *qd,
            Mode::Differenced | Mode::Noisy => self.output,
        }
    }

    pub fn save(&self, w: &mut StateWriter) {
        w.u64(self.rng);
        w.f64s(&self.output);
    }

    pub fn load(&mut self, r: &mut StateReader) -> Result<(), StateError> {
        let rng = r.u64()?;
        let mut output = [0.0; 4];
        r.f64s(&mut output)?;
        if let Some(v) = output.iter().find(|v| !v.is_finite()) {
            return Err(StateError::Invalid(format!("plant state: a velocity output {v} is not finite")));
        }
        self.rng = rng;
        self.output = output;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_has_the_requested_spread_and_repeats_from_the_seed() {
        let mut s = VelocitySensor::new(Mode::Noisy, [0.01, 0.0, 0.02, 1e-3], 7);
        s.start(&[0.0; 4]);
        let n = 20_000;
        let (mut sum, mut sq) = ([0.0; 4], [0.0; 4]);
        let mut first = Vec::new();
        for k in 0..n {
            s.after_step(&[0.0; 4], &[0.0; 4], &[1.0; 4], 1e-3);
            if k < 5 {
                first.push(s.output);
            }
            for i in 0..4 {
                sum[i] += s.output[i] - 1.0;
                sq[i] += (s.output[i] - 1.0).powi(2);
            }
        }
        for i in 0..4 {
            let std = (sq[i] / n as f64 - (sum[i] / n as f64).powi(2)).sqrt();
            assert!((std - s.noise_std[i]).abs() <= 0.03 * s.noise_std[i] + 1e-15, "signal {i}: std {std}");
            assert!((sum[i] / n as f64).abs() < 0.03 * s.noise_std[i] + 1e-15, "signal {i}: mean");
        }
        // The same seed after a restart: the same sequence; another seed: another one.
        s.start(&[0.0; 4]);
        s.after_step(&[0.0; 4], &[0.0; 4], &[1.0; 4], 1e-3);
        assert_eq!(s.output, first[0]);
        let mut other = VelocitySensor::new(Mode::Noisy, [0.01, 0.0, 0.02, 1e-3], 8);
        other.start(&[0.0; 4]);
        other.after_step(&[0.0; 4], &[0.0; 4], &[1.0; 4], 1e-3);
        assert_ne!(other.output[0], first[0][0]);
    }

    #[test]
    fn differenced_velocities_are_count_steps_over_the_step() {
        let mut s = VelocitySensor::new(Mode::Differenced, [0.0; 4], 0);
        s.start(&[0.3; 4]);
        assert_eq!(s.velocities(&[9.0; 4]), [0.3; 4]);
        s.after_step(&[0.0, 1e-4, 0.0, 0.0], &[1e-4, 1e-4, -2e-4, 0.0], &[9.0; 4], 1e-3);
        let v = s.velocities(&[9.0; 4]);
        assert!((v[0] - 0.1).abs() < 1e-12 && v[1] == 0.0 && (v[2] + 0.2).abs() < 1e-12 && v[3] == 0.0, "{v:?}");
        let exact = VelocitySensor::new(Mode::Exact, [0.0; 4], 0);
        assert_eq!(exact.velocities(&[0.25; 4]), [0.25; 4]);
    }
}
