//! Supervision of the measurements: plausibility checks per reading ([`checks`]) and the
//! reaction to a fault, the safe stop ([`reaction`]). Shared by the FMU and the C API
//! through the law ([`crate::tick::law`]); allocation-free like the rest of the tick.
//!
//! Until a fault the checks only observe: the law gets the measurement unchanged, bit for
//! bit. A fault latches (one warning each, with the value and the threshold) until an
//! explicit reset (`fault_reset`, `fmi2Reset`, `crane_controller_fault_reset`).

pub mod checks;
pub mod drum;
pub mod reaction;
pub mod switch;

#[cfg(test)]
mod tests;

pub use reaction::{hold, safe_stop_targets};
pub use switch::{start_filter, velocities_estimated};

/// The supervised signals: q = [y_T, φ_R, b_C, φ_L], q̇, and the load mass m_L.
pub const SIGNALS: usize = 9;
/// The index of the load mass among the [`SIGNALS`].
pub const MASS: usize = 8;
/// Their names (the plant's outputs, the controller's inputs) and units.
pub const NAMES: [&str; SIGNALS] = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L", "m_L"];
pub const UNITS: [&str; SIGNALS] = ["m", "rad", "m", "rad", "m/s", "rad/s", "m/s", "rad/s", "kg"];

/// What is wrong with a reading (the `fault_*` outputs carry the code).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fault {
    #[default]
    None = 0,
    /// The caller said the value is stale or missing, or it is not a number.
    Missing = 1,
    /// Beyond the travel, the stroke, the largest angle or speed, or the mass table.
    Range = 2,
    /// A change between two readings that no drive can make.
    Jump = 3,
    /// The reading stands still while its velocity says it moves.
    Frozen = 4,
    /// The velocity disagrees with the differenced position.
    Inconsistent = 5,
    /// The velocity changes faster than any drive, again and again: differenced counts.
    Differenced = 6,
}

impl Fault {
    pub const ALL: [Fault; 7] = [
        Fault::None,
        Fault::Missing,
        Fault::Range,
        Fault::Jump,
        Fault::Frozen,
        Fault::Inconsistent,
        Fault::Differenced,
    ];

    pub fn code(self) -> i32 {
        self as i32
    }

    pub fn from_code(code: i32) -> Option<Fault> {
        Fault::ALL.into_iter().find(|f| f.code() == code)
    }

    pub(crate) fn what(self) -> &'static str {
        match self {
            Fault::None => "no fault",
            Fault::Missing => "missing (not valid or not a number)",
            Fault::Range => "out of range",
            Fault::Jump => "a jump no drive can make",
            Fault::Frozen => "frozen while its velocity moves it",
            Fault::Inconsistent => "inconsistent with the differenced position",
            Fault::Differenced => "differenced positions, not a measured velocity (use velocity_source = estimated)",
        }
    }
}

/// What the supervision keeps between ticks (part of the FMU state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SupervisionState {
    /// The first reading has been seen.
    pub started: bool,
    pub faults: [Fault; SIGNALS],
    /// The readings of the last tick.
    pub previous: [f64; SIGNALS],
    /// When each reading last changed (s).
    pub changed_at: [f64; SIGNALS],
    /// How far the velocity has carried each position since its reading last changed.
    pub travelled: [f64; 4],
    /// The differenced positions, filtered: what the velocities are compared with and what
    /// replaces a faulty one.
    pub differenced: [f64; 4],
    /// The measured velocities through the same filter.
    pub filtered: [f64; 4],
    /// Velocity changes beyond the drives, each counted 1, decaying by 1/s.
    pub jumps: [f64; 4],
    /// The last trusted value of each signal, and while it is faulty its prediction.
    pub trusted: [f64; SIGNALS],
    /// A fault of a reading the law feeds back: the references go to rest.
    pub safe_stop: bool,
    /// No stop is possible with the remaining readings: the torques ramp to holding values.
    pub holding: bool,
    /// The targets the safe stop brings the load to rest at [y_L, φ_L].
    pub stop_targets: [f64; 2],
    /// When the holding ramp started (s) and the torques it started from.
    pub ramp_start: f64,
    pub ramp_from: [f64; 2],
    /// The drum encoder's checks while hoisting ([`drum`]).
    pub drum: drum::DrumState,
}

impl SupervisionState {
    /// The drives y_T and b_C are held by their brakes (the standstill's closing, holding
    /// and opening): their readings stand still by right while the law's velocity, which
    /// knows no brake, may carry them on, so the frozen-reading check starts afresh for them.
    pub fn pause_held_drives(&mut self) {
        for i in [0, 2] {
            self.travelled[i] = 0.0;
        }
    }

    /// Before the first reading, with the load mass the law was started with: it stays the
    /// trusted mass if the first reading is none (a dead load cell's 0).
    pub fn starting_with(m_l: f64) -> SupervisionState {
        let mut s = SupervisionState::default();
        s.trusted[MASS] = m_l;
        s
    }

    /// Any reading is faulty.
    pub fn any(&self) -> bool {
        self.faults.iter().any(|f| *f != Fault::None)
    }

    pub fn codes(&self) -> [i32; SIGNALS] {
        self.faults.map(Fault::code)
    }
}

/// The numbers of a saved [`SupervisionState`] (flags and codes as numbers).
pub const SAVED_NUMBERS: usize = 1 + 9 * 4 + 4 * 4 + 1 + 1 + 2 + 1 + 2 + drum::SAVED_NUMBERS;

impl SupervisionState {
    /// As plain numbers, for an FMU state: [`SupervisionState::from_numbers`] reads them.
    pub fn to_numbers(&self) -> [f64; SAVED_NUMBERS] {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let mut out = [0.0; SAVED_NUMBERS];
        let drum = self.drum.to_numbers();
        let parts: [&[f64]; 14] = [
            &[flag(self.started)],
            &self.faults.map(|f| f.code() as f64),
            &self.previous,
            &self.changed_at,
            &self.trusted,
            &self.travelled,
            &self.differenced,
            &self.filtered,
            &self.jumps,
            &[flag(self.safe_stop), flag(self.holding)],
            &self.stop_targets,
            &[self.ramp_start],
            &self.ramp_from,
            &drum,
        ];
        let mut k = 0;
        for part in parts {
            out[k..k + part.len()].copy_from_slice(part);
            k += part.len();
        }
        out
    }

    /// The state saved by [`SupervisionState::to_numbers`]; a flag that is not 0 or 1 or a
    /// code that is none of [`Fault::ALL`] is refused.
    pub fn from_numbers(x: &[f64; SAVED_NUMBERS]) -> Result<SupervisionState, String> {
        let flag = |v: f64| match v {
            0.0 => Ok(false),
            1.0 => Ok(true),
            _ => Err(format!("supervision flag {v} is not 0 or 1")),
        };
        let mut s = SupervisionState::default();
        let mut rest: &[f64] = x;
        let mut take = |n: usize| {
            let (a, b) = rest.split_at(n);
            rest = b;
            a
        };
        s.started = flag(take(1)[0])?;
        for (f, v) in s.faults.iter_mut().zip(take(SIGNALS)) {
            *f = Fault::ALL
                .into_iter()
                .find(|f| f.code() as f64 == *v)
                .ok_or_else(|| format!("fault code {v} is none of 0 to 6"))?;
        }
        s.previous.copy_from_slice(take(SIGNALS));
        s.changed_at.copy_from_slice(take(SIGNALS));
        s.trusted.copy_from_slice(take(SIGNALS));
        s.travelled.copy_from_slice(take(4));
        s.differenced.copy_from_slice(take(4));
        s.filtered.copy_from_slice(take(4));
        s.jumps.copy_from_slice(take(4));
        let flags = take(2);
        (s.safe_stop, s.holding) = (flag(flags[0])?, flag(flags[1])?);
        s.stop_targets.copy_from_slice(take(2));
        s.ramp_start = take(1)[0];
        s.ramp_from.copy_from_slice(take(2));
        s.drum = drum::DrumState::from_numbers(take(drum::SAVED_NUMBERS))?;
        Ok(s)
    }
}
