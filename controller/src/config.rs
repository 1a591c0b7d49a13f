//! The configuration, the measurements and the log: the plain types every stage shares.
//! [`Config`] holds every parameter fixed after initialisation, with the tuning types of its
//! parts ([`AxisTuning`], [`CoupledTuning`], [`Sliding`], [`Robustness`], [`EstimatorTuning`],
//! [`Limits`]) and the limits on the values it admits ([`MAX_GRID_POINTS`],
//! [`LARGEST_REACHABLE`]). Depends on the model alone: the stages' behaviour is theirs
//! (`Config::from_values` in [`crate::interfaces::params`], `Config::duration` in
//! [`crate::tick::trajectory`], the sliding shares and blend in [`crate::design::coupled::sliding`]).

use crane_friction::Friction;

use crate::model::{ModelParameters, OperatingPoint};

/// Where the law reports: the FMU sends it to the FMI logger, the C API nowhere.
pub trait Log {
    /// The outcome of a gain design and its stability certificate.
    fn design(&self, message: &str);
    /// Something the user should know; the computation goes on.
    fn warn(&self, message: &str);
}

/// Everything fixed after initialisation.
#[derive(Clone, Debug)]
pub struct Config {
    pub model: ModelParameters,
    pub trolley_friction: Friction,
    pub carriage_friction: Friction,
    pub mode: Mode,
    pub friction_feedforward: bool,
    pub observer: bool,
    /// Beyond the paper: [`crate::design::rest_loop`], [`crate::tick::feedforward::statics`],
    /// [`crate::estimation::load_observer`].
    pub friction_aware_observer: bool,
    pub exact_static_feedforward: bool,
    /// The tick's sin and cos of small angles by polynomial and the tangent as their
    /// quotient ([`crate::tick::fastmath`]: within two ulps of the library's); false: the
    /// library's functions. Not a parameter: on, and off in the tests that bound the difference.
    pub fast_math: bool,
    pub load_moment_observer: bool,
    pub alpha_0: f64,
    pub y: AxisTuning,
    pub b: AxisTuning,
    pub rope: Grid,
    pub mass: Grid,
    pub certificate_margin: f64,
    pub force_limit: [f64; 2],
    pub period: f64,
    pub transition_time: [f64; 2],
    pub speed_limit: [f64; 2],
    pub acceleration_limit: [f64; 2],
    /// `design`: the paper's per-axis LQR or the coupled one ([`crate::design::coupled`]).
    pub scheme: Scheme,
    pub coupled: CoupledTuning,
    /// The load-data errors the whole-loop certificate covers ([`crate::design::certificate`]).
    pub robust: Robustness,
    /// τ of the positions between encoder counts ([`crate::estimation::encoder_filter`]); 0: the counts.
    pub encoder_filter_time: f64,
    /// The encoders' counts [position, angle] (0: exact): the filter keeps its positions within
    /// half a count of the reading ([`crate::estimation::encoder_filter`]).
    pub encoder_resolution: [f64; 2],
    /// The certificate's rest loop covers drive friction up to this multiple of the model's
    /// ([`crate::design::certificate::certify_friction`]); 0: not checked.
    pub certificate_friction: f64,
    /// Velocities measured or estimated from the encoders ([`crate::estimation::velocity_estimator`]).
    pub velocity_source: VelocitySource,
    pub estimator: EstimatorTuning,
    /// The operating envelope ([`crate::tick::envelope`]).
    pub envelope: Limits,
    /// The references start at the measured load pose ([`crate::tick::envelope::start_pose`]).
    pub bumpless_start: bool,
    /// Starts and recoveries carry the measured swing (`catch_swing`).
    pub catch_swing: bool,
    /// Friction-regime gains (`sliding_gains`; coupled design only).
    pub sliding: Option<Sliding>,
    /// The hoist axis (`hoist`; None: the rope length is fixed, [`crate::tick::hoist`]).
    pub hoist: Option<Hoist>,
    /// Whether the feedback is designed in continuous time or for the sampled plant
    /// (`feedback_design`, [`crate::design::dare`]).
    pub feedback_design: FeedbackDesign,
    /// The plausibility checks of the measurements and the safe stop
    /// ([`crate::tick::supervision`]).
    pub supervision: Supervision,
    /// The holding brakes at rest (`standstill_enabled`; [`crate::tick::standstill`]).
    pub standstill: Option<StandstillTolerances>,
}

impl Config {
    /// The creep slopes F_s / v_ε of the model's trolley and carriage friction.
    pub fn creep_slopes(&self) -> [f64; 2] {
        [self.trolley_friction.creep_slope(), self.carriage_friction.creep_slope()]
    }
}

/// The measured state and scheduling inputs of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    pub q: [f64; 4],
    pub qd: [f64; 4],
    pub op: OperatingPoint,
    pub targets: [f64; 2],
}

/// Which feedforward (the FMU's `feedforward` parameter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// No model feedforward: the feedback alone tracks the static reference state.
    None = 0,
    /// Each axis from its own reference only (the paper's Fig. 7).
    Decentralised = 1,
    /// Both references in both axes, compensating the coupling (the paper's Fig. 8).
    Central = 2,
}

impl Mode {
    pub fn from_integer(i: i32) -> Option<Self> {
        match i {
            0 => Some(Mode::None),
            1 => Some(Mode::Decentralised),
            2 => Some(Mode::Central),
            _ => None,
        }
    }
}

/// Bryson scaling: the largest acceptable value of each state and of the force; the
/// weights are their inverse squares ("to avoid hidden weightings", the paper's §4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bryson {
    pub state: [f64; 4],
    pub force: f64,
}

/// Design of one axis: Bryson maxima and prescribed stability α.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisTuning {
    pub bryson: Bryson,
    pub alpha: f64,
}

/// Equidistant grid points min, …, max.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub min: f64,
    pub max: f64,
    pub points: usize,
}

impl Grid {
    pub fn value(&self, i: usize) -> f64 {
        if self.points == 1 {
            self.min
        } else {
            self.min + (self.max - self.min) * i as f64 / (self.points - 1) as f64
        }
    }

    /// Cell index and fraction in it, and whether x had to be clamped into the grid.
    pub fn locate(&self, x: f64) -> (usize, f64, bool) {
        if self.points == 1 {
            return (0, 0.0, x != self.min);
        }
        let clamped = !(self.min..=self.max).contains(&x);
        let u = ((x.clamp(self.min, self.max) - self.min) / (self.max - self.min)) * (self.points - 1) as f64;
        let i = (u.floor() as usize).min(self.points - 2);
        (i, u - i as f64, clamped)
    }
}

/// The most points per grid axis (the declared max of `m_L_points`, `l_R0_points`): the
/// tables then hold at most 200 × 200 gains (1.3 MB), checked before anything is allocated.
pub const MAX_GRID_POINTS: usize = 200;

/// A bound on every quantity of a real run (references and their derivatives, forces,
/// estimates): legitimate values stay many orders of magnitude below (a 2·10⁴ m move in
/// 0.01 s peaks near 10¹⁷ m/s⁴), and anything derived from values below it by the
/// controller's few products stays far from overflow. A restored state beyond it is refused.
pub const LARGEST_REACHABLE: f64 = 1e100;

/// |x| ≤ [`LARGEST_REACHABLE`] (false for NaN).
pub fn reachable(x: f64) -> bool {
    x.abs() <= LARGEST_REACHABLE
}

/// Which feedback design runs (the FMU's `design` Enumeration).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// The paper's decentralised per-axis LQR (its §4).
    Paper = 0,
    /// One LQR on the full linear model with both inputs.
    Coupled = 1,
}

impl Scheme {
    pub fn from_integer(i: i32) -> Option<Self> {
        match i {
            0 => Some(Scheme::Paper),
            1 => Some(Scheme::Coupled),
            _ => None,
        }
    }
}

/// How the feedback (either [`Scheme`]) is designed for the loop sampled at T_s (the FMU's
/// `feedback_design` Enumeration).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeedbackDesign {
    /// In continuous time, then sampled (the paper's way).
    Continuous = 0,
    /// For the plant sampled at T_s: the discrete-time LQR with the same weights
    /// ([`crate::design::dare`]).
    Discrete = 1,
    /// The continuous design where its sampled loop is certified, else the discrete one.
    Auto = 2,
}

impl FeedbackDesign {
    pub fn from_integer(i: i32) -> Option<Self> {
        match i {
            0 => Some(FeedbackDesign::Continuous),
            1 => Some(FeedbackDesign::Discrete),
            2 => Some(FeedbackDesign::Auto),
            _ => None,
        }
    }
}

/// Bryson maxima of the coupled design, its prescribed stability and the integral action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledTuning {
    /// Largest acceptable [y_L, φ_L, φ_R, b_C] (m, rad, rad, m).
    pub position: [f64; 4],
    /// Largest acceptable [ẏ_T, φ̇_R, ḃ_C, φ̇_L] (m/s, rad/s, m/s, rad/s).
    pub velocity: [f64; 4],
    /// Largest acceptable integrals of the y_L and φ_L errors (m·s, rad·s).
    pub integral: [f64; 2],
    /// Largest acceptable feedback forces F_MT, F_MC (N).
    pub force: [f64; 2],
    /// All poles of the design model left of −alpha.
    pub alpha: f64,
    /// With the error integrators (`integral_action`).
    pub integral_action: bool,
    /// With integral action: also the y_L error's integrator (`integral_y_L`), else the
    /// φ_L error's alone.
    pub integral_y_l: bool,
}

impl CoupledTuning {
    /// Which error integrators run: [∫(y_L − y_L,ref), ∫(φ_L − φ_L,ref)].
    pub fn integrators(&self) -> [bool; 2] {
        [self.integral_action && self.integral_y_l, self.integral_action]
    }
}

/// Friction-regime gains (`sliding_gains`): a drive that slides gets the feedback row of a
/// softer table (its own force maxima), blended in by its speed. Measured why (README, the
/// delay margin): the stiff table's delay margin is ≥ 60 ms where the drives creep (the
/// friction's creep slope damps the loop) but 5 ms where they slide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sliding {
    /// Largest acceptable feedback forces F_MT, F_MC of the sliding table (N).
    pub force: [f64; 2],
    /// The speed scale v_s of the blend (m/s).
    pub velocity: f64,
    /// The time constant of the shares' decay once a drive slows down (s; 0: none).
    pub hold_time: f64,
    /// The speed scale of the share while the references are at rest (m/s).
    pub rest_velocity: f64,
    /// Largest acceptable y_L error of the sliding table (m): what the smaller force maxima
    /// give up in the move (the load's centre of gravity off its model) it takes back.
    pub y_l: f64,
    /// Above this load mass (kg) the carriage's force maximum falls as
    /// (heavy_mass / m_L)^heavy_exponent: see [`Sliding::force_at`].
    pub heavy_mass: f64,
    pub heavy_exponent: f64,
}

/// The hoist axis ([`crate::tick::hoist`]): its drive as the controller models it, its share
/// of the operating envelope and its feedback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hoist {
    pub drive: crane_interface::HoistDrive,
    /// The drive's friction law at the rope (regularised like the other drives').
    pub friction: Friction,
    /// k_GH τ_MH,max (N at the rope).
    pub force_limit: f64,
    /// The rope lengths the hoist may reach [l_R,min, l_R,max] (m): the gain table's too.
    pub rope: [f64; 2],
    /// Peak rope speed and acceleration of a hoist transition (m/s, m/s²); the speed is
    /// at most [`crate::tick::hoist::SPEED_BOUND`], under which the scheduled loop is stable.
    pub speed_limit: f64,
    pub acceleration_limit: f64,
    /// The shortest hoist transition (s).
    pub transition_time: f64,
    /// ω_H of the hoist feedback: a triple closed-loop pole at −ω_H (1/s).
    pub bandwidth: f64,
    /// The y/b feedforward runs along the planned rope length (false: the constant-rope flat
    /// inverse at the measured length, for comparison).
    pub varying_rope_feedforward: bool,
}

/// Relative errors of the load data the loop must tolerate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robustness {
    /// |m_L,plant / m_L − 1| up to this.
    pub mass: f64,
    /// |l_R0,plant / l_R0 − 1| up to this.
    pub rope: f64,
}

/// Where the law takes its velocities from (the FMU's `velocity_source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocitySource {
    Measured = 0,
    Estimated = 1,
}

impl VelocitySource {
    pub fn from_integer(i: i32) -> Option<Self> {
        match i {
            0 => Some(VelocitySource::Measured),
            1 => Some(VelocitySource::Estimated),
            _ => None,
        }
    }
}

/// The filter's weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorTuning {
    /// Standard deviation of the position and angle measurement errors [m, rad].
    pub measurement_noise: [f64; 2],
    /// Standard deviation of the unknown force at each drive per period [N].
    pub force_noise: f64,
    /// Random walk of the drive-force disturbances: standard deviation after 1 s [N].
    pub disturbance_drift: f64,
    /// Random walk of the moments on the rope and on the load: standard deviation after 1 s [N·m].
    pub moment_drift: [f64; 2],
}

/// The thresholds of the plausibility checks and the safe stop (`supervision`, `fault_*`,
/// `safe_stop_time`); how the defaults follow from the drives and the encoders: docs/reliability.md.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supervision {
    pub enabled: bool,
    /// Fastest change a reading can make [positions m/s, angles rad/s] (the rate check).
    pub speed: [f64; 2],
    /// Fastest change of a velocity [m/s², rad/s²] (the velocity's rate check).
    pub acceleration: [f64; 2],
    /// How far [m, rad] the velocity must have carried a reading that has not changed
    /// before it counts as frozen (beyond two counts).
    pub freeze: [f64; 2],
    /// How far beyond the travel and stroke a position may read (m).
    pub range_margin: f64,
    /// The largest |φ_R|, |φ_L| (rad) a reading may show.
    pub angle_max: f64,
    /// The largest relative change of the measured load mass within one tick.
    pub mass_jump: f64,
    /// Time constant (s) of the differenced positions the velocities are compared with.
    pub velocity_filter_time: f64,
    /// How far [m/s, rad/s] a velocity may stay off its differenced position (filtered).
    pub consistency: [f64; 2],
    /// The duration (s) of the safe stop's transitions to rest.
    pub stop_time: f64,
    /// The time (s) the torques take to their holding values when no stop is possible.
    pub ramp_time: f64,
}

/// The envelope's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub enabled: bool,
    /// The trolley travel [y_T,min, y_T,max] and the carriage stroke [b_C,min, b_C,max] (m).
    pub travel: [f64; 2],
    pub stroke: [f64; 2],
    pub travel_margin: f64,
    pub stroke_margin: f64,
    pub holding_share: f64,
    pub transition_share: f64,
    pub recovery_time: f64,
    /// y_L (m) and φ_L (rad) errors that start a recovery.
    pub recovery_error: [f64; 2],
}

impl Limits {
    /// The trolley and carriage ranges the references keep to.
    pub(crate) fn ranges(&self) -> [[f64; 2]; 2] {
        [
            [self.travel[0] + self.travel_margin, self.travel[1] - self.travel_margin],
            [self.stroke[0] + self.stroke_margin, self.stroke[1] - self.stroke_margin],
        ]
    }

    /// Why these limits admit no rest position at 0, if they do not.
    pub fn check(&self) -> Result<(), String> {
        let [t, s] = self.ranges();
        if t[0] >= t[1] {
            return Err(format!(
                "travel_margin = {} leaves nothing of the trolley travel [{}, {}] m",
                self.travel_margin, self.travel[0], self.travel[1]
            ));
        }
        if s[0] >= 0.0 || s[1] <= 0.0 {
            return Err(format!(
                "the carriage stroke [{}, {}] m less stroke_margin = {} m must contain b_C = 0",
                self.stroke[0], self.stroke[1], self.stroke_margin
            ));
        }
        Ok(())
    }
}

/// The standstill's parameters (`standstill_*`, `brake_*_time`; [`crate::tick::standstill`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandstillTolerances {
    /// Rest time before the brakes close (s).
    pub time: f64,
    /// |y_L − y_L,target| and the band of y_T and b_C (m).
    pub position: f64,
    /// The brakes close at a tick where y_T and b_C read within this of the middle of their
    /// bands (m): a hold that hunts is caught where it passes its mean, not at an end.
    pub close: f64,
    /// |φ_L − φ_L,target| and the band of φ_L (rad).
    pub angle: f64,
    /// |φ_R| and its band (rad).
    pub sway: f64,
    /// |φ_R| beyond which the brakes open to damp the sway (rad).
    pub release_sway: f64,
    /// A drive held by its brake that moved farther than this slips (m).
    pub slip: f64,
    /// The torques' ramp to zero and back (s).
    pub ramp_time: f64,
    /// The brakes' closing and opening times (s), as the plant's.
    pub close_time: f64,
    pub open_time: f64,
    /// On encoders: the largest estimated swing of the rope at the load (m) the brakes close
    /// on (0: not checked).
    pub swing: f64,
}
