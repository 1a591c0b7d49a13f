//! The control law (seed §4–7): configuration, measurements, one tick. Plain Rust without
//! FMI types, used by the FMU ([`crate::interfaces::fmi`]) and the C API ([`crate::interfaces::capi`]); whatever it
//! reports goes through [`Log`].
//!
//! u = u_LF + u_NF + u_FB + u_DC (32) per axis, force saturated at its limit, torque u/k_G.

use std::sync::Arc;

use nalgebra::{SVector, Vector2, Vector4};

use crate::model::{AxisTuning, ModelParameters, OperatingPoint, ReducedModel};
use crate::estimation::encoder_filter::EncoderFilter;
use crate::tick::feedforward::flat::{self as feedforward, Mode, ReferenceState};
use crate::estimation::load_observer::{LoadModel, LoadObserver};
use crate::estimation::observer::{self, AxisMeasurement, Observer};
use crate::design::schedule::{GainSchedule, Gains, Grid, ScheduleError};
use crate::tick::trajectory::{Derivatives, Reference, PEAK_ACCELERATION_FACTOR, PEAK_SPEED_FACTOR};
use crate::estimation::velocity_estimator::{self as estimator, EstimatorModel, VelocityEstimator, VelocitySource};
use crate::design::{certificate, coupled};
use crane_friction::Friction;
use crate::MAX_TRANSITION_TIME;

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
    /// `design`: the paper's per-axis LQR or the coupled one ([`coupled`]).
    pub scheme: coupled::Scheme,
    pub coupled: coupled::CoupledTuning,
    /// The load-data errors the whole-loop certificate covers ([`certificate`]).
    pub robust: certificate::Robustness,
    /// τ of the positions between encoder counts ([`crate::estimation::encoder_filter`]); 0: the counts.
    pub encoder_filter_time: f64,
    /// The encoders' counts [position, angle] (0: exact): the filter keeps its positions within
    /// half a count of the reading ([`crate::estimation::encoder_filter`]).
    pub encoder_resolution: [f64; 2],
    /// The certificate's rest loop covers drive friction up to this multiple of the model's
    /// ([`certificate::certify_friction`]); 0: not checked.
    pub certificate_friction: f64,
    /// Velocities measured or estimated from the encoders ([`crate::estimation::velocity_estimator`]).
    pub velocity_source: VelocitySource,
    pub estimator: estimator::EstimatorTuning,
    /// The operating envelope ([`crate::tick::envelope`]).
    pub envelope: crate::tick::envelope::Limits,
    /// The references start at the measured load pose ([`crate::tick::envelope::start_pose`]).
    pub bumpless_start: bool,
    /// Starts and recoveries carry the measured swing (`catch_swing`).
    pub catch_swing: bool,
    /// Friction-regime gains (`sliding_gains`; coupled design only).
    pub sliding: Option<coupled::Sliding>,
}

impl Config {
    /// The creep slopes F_s / v_ε of the model's trolley and carriage friction.
    pub fn creep_slopes(&self) -> [f64; 2] {
        [self.trolley_friction.creep_slope(), self.carriage_friction.creep_slope()]
    }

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

/// The measured state and scheduling inputs of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    pub q: [f64; 4],
    pub qd: [f64; 4],
    pub op: OperatingPoint,
    pub targets: [f64; 2],
}

/// The reduced design models (8)–(15) of both axes at an operating point.
fn design_models(p: &ModelParameters, op: &OperatingPoint) -> [ReducedModel; 2] {
    [p.y_reduced(op), p.b_reduced(op.m_L)]
}

impl Measurement {
    fn observed(&self, p: &ModelParameters, suspension_acceleration: f64) -> [AxisMeasurement; 2] {
        self.observed_with(&design_models(p, &self.op), p, suspension_acceleration)
    }

    fn observed_with(
        &self,
        models: &[ReducedModel; 2],
        p: &ModelParameters,
        suspension_acceleration: f64,
    ) -> [AxisMeasurement; 2] {
        let m = self.op.m_L;
        [
            AxisMeasurement {
                model: models[0],
                q: Vector2::new(self.q[0], self.q[1]),
                qd: Vector2::new(self.qd[0], self.qd[1]),
                coupling: Vector2::zeros(),
            },
            AxisMeasurement {
                model: models[1],
                q: Vector2::new(self.q[2], self.q[3]),
                qd: Vector2::new(self.qd[2], self.qd[3]),
                // F_be [0, ÿ_S]ᵀ of (14): the suspension point's acceleration.
                coupling: Vector2::new(-m, -m * p.s_L) * suspension_acceleration,
            },
        ]
    }
}

/// The reference state of the feedforward: the flat inverse, with the exact static
/// relations when configured.
pub(crate) fn reference_state(cfg: &Config, m: &Measurement, wy: &Derivatives, wphi: &Derivatives) -> ReferenceState {
    let mut r = feedforward::reference(cfg.mode, &cfg.model, &m.op, wy, wphi);
    if cfg.exact_static_feedforward {
        crate::tick::feedforward::statics::apply(&mut r, cfg.mode, &cfg.model, &m.op, wphi);
    }
    r
}

/// The model of the load-moment observer at an operating point.
fn load_model(cfg: &Config, op: &OperatingPoint) -> LoadModel {
    LoadModel::new(&cfg.model, op, cfg.alpha_0)
}

/// What one tick decided, for the outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickOutput {
    pub torque: [f64; 2],
    pub saturated: [bool; 2],
    pub estimate: [f64; 2],
    pub reference: ReferenceState,
    pub y_l_ref: f64,
    pub phi_l_ref: f64,
    pub gains: Option<Gains>,
}

/// A certified gain schedule and the exact parameter values it was computed from.
#[derive(Debug)]
pub struct Design {
    key: DesignKey,
    schedule: Arc<GainSchedule>,
    /// The logDesign messages of the design, replayed when another instance reuses it.
    messages: Vec<String>,
}

/// The designs alive in this process (held by an instance or a snapshot), so that a master
/// creating instance after instance with the same parameters pays for the design and its
/// certificate once (a design is a pure function of its key, so a reused one is
/// bit-identical). Weak: a design lives as long as something uses it, and the list is
/// emptied (its buffer freed) when the last one goes, so nothing outlives the instances.
static RECENT_DESIGNS: std::sync::Mutex<Vec<std::sync::Weak<Design>>> = std::sync::Mutex::new(Vec::new());
const RECENT_DESIGNS_KEPT: usize = 4;

impl Drop for Design {
    fn drop(&mut self) {
        if let Ok(mut r) = RECENT_DESIGNS.lock() {
            r.retain(|d| d.strong_count() > 0);
            if r.is_empty() {
                *r = Vec::new();
            }
        }
    }
}

/// Empties the process's recent designs, so that the next design is computed from scratch.
#[cfg(test)]
pub(crate) fn forget_recent_designs() {
    RECENT_DESIGNS.lock().unwrap().clear();
}

/// Every parameter the gain design and its certificate depend on, as bits: equal keys give
/// bit-identical designs.
type DesignKey = Vec<u64>;

fn design_key(c: &Config) -> DesignKey {
    let p = &c.model;
    let (y, b) = (&c.y, &c.b);
    [
        p.m_T,
        p.J_MT,
        p.k_GT,
        p.J_MC,
        p.k_GC,
        p.J_Lx,
        p.s_L,
        p.d_T,
        p.d_C,
        p.g,
        y.bryson.state[0],
        y.bryson.state[1],
        y.bryson.state[2],
        y.bryson.state[3],
        y.bryson.force,
        y.alpha,
        b.bryson.state[0],
        b.bryson.state[1],
        b.bryson.state[2],
        b.bryson.state[3],
        b.bryson.force,
        b.alpha,
        c.rope.min,
        c.rope.max,
        c.rope.points as f64,
        c.mass.min,
        c.mass.max,
        c.mass.points as f64,
        c.certificate_margin,
    ]
    .into_iter()
    .chain(coupled_key(c))
    .chain(friction_key(c))
    .chain(estimator::key(c))
    .map(f64::to_bits)
    .collect()
}

/// What the certificate's rest-loop friction check adds to the key.
fn friction_key(c: &Config) -> [f64; 6] {
    let (t, k) = (&c.trolley_friction, &c.carriage_friction);
    [
        c.certificate_friction,
        f64::from(u8::from(c.friction_aware_observer)),
        t.static_,
        t.regularisation_velocity,
        k.static_,
        k.regularisation_velocity,
    ]
}

/// What the coupled design and the whole-loop certificate add to the key.
fn coupled_key(c: &Config) -> [f64; 28] {
    let t = &c.coupled;
    let sliding =
        c.sliding.map_or([0.0; 6], |s| [s.force[0], s.force[1], s.velocity, s.y_l, s.heavy_mass, s.heavy_exponent]);
    [
        sliding[0],
        sliding[1],
        sliding[2],
        sliding[3],
        sliding[4],
        sliding[5],
        c.scheme as i32 as f64,
        f64::from(u8::from(t.integral_action)),
        f64::from(u8::from(t.integral_y_l)),
        t.alpha,
        t.position[0],
        t.position[1],
        t.position[2],
        t.position[3],
        t.velocity[0],
        t.velocity[1],
        t.velocity[2],
        t.velocity[3],
        t.integral[0],
        t.integral[1],
        t.force[0],
        t.force[1],
        c.robust.mass,
        c.robust.rope,
        c.alpha_0,
        c.period,
        f64::from(u8::from(c.observer)),
        f64::from(u8::from(c.load_moment_observer)),
    ]
}

#[cfg(test)]
thread_local! {
    /// Gain designs computed on this thread (unit tests: a design is computed once per
    /// parameter set). Through the FMU the same count is the number of logDesign messages.
    pub(crate) static DESIGNS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Passes the design's messages on and keeps a copy for the instances that reuse it.
struct Recorder<'a> {
    inner: Option<&'a dyn Log>,
    messages: &'a std::cell::RefCell<Vec<String>>,
}

impl Log for Recorder<'_> {
    fn design(&self, message: &str) {
        self.messages.borrow_mut().push(message.to_string());
        if let Some(log) = self.inner {
            log.design(message);
        }
    }

    fn warn(&self, message: &str) {
        if let Some(log) = self.inner {
            log.warn(message);
        }
    }
}

impl Design {
    /// The gain schedule designed and certified for `config` (the heavy work), or
    /// `previous` when it was computed from the same parameters.
    pub fn reusing(
        config: &Config,
        previous: Option<&Arc<Design>>,
        log: Option<&dyn Log>,
    ) -> Result<Arc<Design>, ScheduleError> {
        let key = design_key(config);
        if let Some(d) = previous.filter(|d| d.key == key) {
            return Ok(d.clone());
        }
        // Upgraded outside the lock: a design dropped here takes the lock in its Drop.
        let alive: Vec<std::sync::Weak<Design>> = RECENT_DESIGNS.lock().map(|r| r.clone()).unwrap_or_default();
        let recent = alive.iter().filter_map(std::sync::Weak::upgrade).find(|d| d.key == key);
        if let Some(d) = recent {
            if let Some(log) = log {
                d.messages.iter().for_each(|m| log.design(m));
            }
            return Ok(d);
        }
        let messages = std::cell::RefCell::new(Vec::new());
        let recorder = Recorder { inner: log, messages: &messages };
        let schedule = Arc::new(Self::schedule_for(config, Some(&recorder))?);
        let design = Arc::new(Design { key, schedule, messages: messages.into_inner() });
        if let Ok(mut r) = RECENT_DESIGNS.lock() {
            r.retain(|d| d.strong_count() > 0);
            if r.len() == RECENT_DESIGNS_KEPT {
                r.remove(0);
            }
            r.push(Arc::downgrade(&design));
        }
        Ok(design)
    }

    fn schedule_for(config: &Config, log: Option<&dyn Log>) -> Result<GainSchedule, ScheduleError> {
        #[cfg(test)]
        DESIGNS.with(|n| n.set(n.get() + 1));
        let design_log = |m: &str| {
            if let Some(log) = log {
                log.design(m)
            }
        };
        estimator::check(config, Some(&design_log)).map_err(ScheduleError::Refused)?;
        // The coupled design first: its refusals name its own parameters.
        let coupled = match config.scheme {
            coupled::Scheme::Coupled => {
                Some(certificate::design_coupled(config, Some(&design_log)).map_err(ScheduleError::Refused)?)
            }
            coupled::Scheme::Paper => None,
        };
        let mut schedule = GainSchedule::design(&config.model, config.rope, config.mass, &config.y, &config.b)?;
        if coupled.is_some() {
            schedule.coupled = coupled;
            return Ok(schedule);
        }
        let worst = schedule.certify(&config.model, config.certificate_margin)?;
        certificate::certify_paper(config, &schedule, Some(&design_log)).map_err(ScheduleError::Refused)?;
        if let Some(log) = log {
            log.design(&format!(
                "gain schedule certified on {}x{} points and cell centres: rightmost full closed-loop pole {:.3}{:+.3}i rad/s",
                config.rope.points, config.mass.points, worst.re, worst.im
            ));
        }
        Ok(schedule)
    }

    /// Whether this design was computed from `config`'s parameters.
    pub fn fits(&self, config: &Config) -> bool {
        self.key == design_key(config)
    }

    pub fn schedule(&self) -> &Arc<GainSchedule> {
        &self.schedule
    }
}

/// What a tick derives from the operating point alone: scheduled gains, design models and
/// observer gains.
#[derive(Clone, Debug)]
struct AtOperatingPoint {
    op: OperatingPoint,
    /// The last requested targets and their feasible values at this operating point
    /// ([`crate::tick::envelope::feasible_targets`], a pure function of both): the targets change
    /// rarely, so its trigonometry runs when they do.
    feasible: std::cell::Cell<Option<([u64; 2], [f64; 2])>>,
    gains: Gains,
    models: [ReducedModel; 2],
    observer_gains: [Option<observer::Gains>; 2],
    /// The coupled gains (design = coupled); the paper's k_y, k_b are then reported as 0.
    coupled: Option<coupled::CoupledGains>,
    /// The sliding table's gains (`sliding_gains`).
    sliding: Option<coupled::CoupledGains>,
    /// The velocity estimator's model and gain (velocity_source = estimated).
    estimator: Option<EstimatorModel>,
}

/// The paper's gains as reported: zero when the coupled design runs.
fn reported_gains(schedule: &GainSchedule, op: &OperatingPoint) -> Gains {
    let g = schedule.gains(op);
    match schedule.coupled {
        Some(_) => Gains { k_y: Vector4::zeros(), k_b: Vector4::zeros(), clamped: g.clamped },
        None => g,
    }
}

impl AtOperatingPoint {
    fn new(cfg: &Config, schedule: &GainSchedule, op: OperatingPoint) -> Self {
        let models = design_models(&cfg.model, &op);
        AtOperatingPoint {
            op,
            gains: reported_gains(schedule, &op),
            coupled: schedule.coupled.as_ref().map(|c| c.gains(&op)),
            sliding: schedule.coupled.as_ref().and_then(|c| c.sliding_gains(&op)),
            models,
            observer_gains: models.map(|m| observer::Gains::of(&m, cfg.alpha_0)),
            estimator: estimator::at(cfg, &op),
            feasible: std::cell::Cell::new(None),
        }
    }
}

/// The law's running state between ticks (what an FMU state saves with the tick grid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub references: [Reference; 2],
    pub observers: [Observer; 2],
    /// The full-model observer of `load_moment_observer`.
    pub load_observer: LoadObserver,
    /// The schedule-clamp warning was given (once per run).
    pub warned_clamp: bool,
    pub last: TickOutput,
    /// ∫(y_L − y_L,ref) dt and ∫(φ_L − φ_L,ref) dt (integral action of the coupled design).
    pub integral: [f64; 2],
    /// The positions between encoder counts.
    pub encoders: EncoderFilter,
    /// The estimate of velocity_source = estimated.
    pub velocity_estimator: VelocityEstimator,
    /// Targets, planned durations and recovery of the operating envelope.
    pub envelope: crate::tick::envelope::EnvelopeState,
    /// sliding_gains: each drive's sliding share of the last tick (it decays, so a drive that
    /// passes through zero speed in a move keeps the sliding table).
    pub sliding_share: [f64; 2],
}

/// The running control law.
#[derive(Clone, Debug)]
pub struct Controller {
    config: Arc<Config>,
    /// None: the outputs that follow from the parameters alone, no ticks.
    schedule: Option<Arc<GainSchedule>>,
    /// e^{−α0 T_s}, the observers' discrete decay per period.
    decay: f64,
    /// The sliding shares' decay per period (sliding_gains).
    sliding_decay: f64,
    state: State,
    /// The gains of the last operating point: the schedule is a pure function of it and the
    /// operating point (load mass, rope length) changes rarely, so the interpolation runs
    /// only when it does.
    scheduled: Option<AtOperatingPoint>,
}

impl Controller {
    /// The law for `config` with these gains (shared, so clones and snapshots are cheap).
    pub fn new(config: Config, schedule: Option<Arc<GainSchedule>>) -> Controller {
        Controller {
            decay: (-config.alpha_0 * config.period).exp(),
            sliding_decay: config.sliding.map_or(0.0, |s| s.decay(config.period)),
            config: Arc::new(config),
            schedule,
            state: State {
                references: [Reference::at_rest(0.0), Reference::at_rest(0.0)],
                observers: [Observer::default(); 2],
                load_observer: LoadObserver::default(),
                warned_clamp: false,
                last: TickOutput::default(),
                integral: [0.0; 2],
                encoders: EncoderFilter::default(),
                velocity_estimator: VelocityEstimator::default(),
                envelope: Default::default(),
                sliding_share: [0.0; 2],
            },
            scheduled: None,
        }
    }

    /// The law for `config` with a gain schedule designed and certified for it.
    pub fn designed(config: Config, log: Option<&dyn Log>) -> Result<Controller, ScheduleError> {
        let design = Design::reusing(&config, None, log)?;
        Ok(Controller::new(config, Some(design.schedule.clone())))
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    pub fn schedule(&self) -> Option<&GainSchedule> {
        self.schedule.as_deref()
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// Continues from a saved running state.
    pub fn restore(&mut self, state: State) {
        self.state = state;
        self.scheduled = None;
    }

    /// What the last tick (or the start) decided.
    pub fn last(&self) -> &TickOutput {
        &self.state.last
    }

    /// Puts the references at rest at the measured load pose (bumpless start; else at the
    /// targets) and zeroes the estimates; the first tick plans the transitions to the targets.
    pub fn start(&mut self, m: &Measurement, t0: f64) {
        let cfg = self.config.clone();
        // Encoders only: the velocity inputs are not read; the load starts at rest.
        let m = &match cfg.velocity_source {
            VelocitySource::Measured => *m,
            VelocitySource::Estimated => Measurement { qd: [0.0; 4], ..*m },
        };
        let s = &mut self.state;
        let pose = crate::tick::envelope::start_pose(&cfg, m);
        s.references = crate::tick::envelope::start_references(&cfg, m, t0);
        s.envelope = crate::tick::envelope::EnvelopeState {
            requested: m.targets,
            pending_start: true,
            start_pose: pose,
            ..Default::default()
        };
        let (wy, wphi) = (s.references[0].evaluate(t0), s.references[1].evaluate(t0));
        let r = reference_state(&cfg, m, &wy, &wphi);
        let obs = m.observed(&cfg.model, r.suspension_acceleration);
        for (o, a) in s.observers.iter_mut().zip(&obs) {
            o.reset(a, cfg.alpha_0);
        }
        s.load_observer.reset(&m.qd, &load_model(&cfg, &m.op));
        s.integral = [0.0; 2];
        s.encoders.reset(&m.q, &m.qd);
        s.velocity_estimator.reset(&m.q);
        s.sliding_share = [0.0; 2];
        s.last = TickOutput {
            reference: r,
            y_l_ref: wy[0],
            phi_l_ref: wphi[0],
            gains: self.schedule.as_ref().map(|schedule| reported_gains(schedule, &m.op)),
            ..TickOutput::default()
        };
    }

    /// One controller period at time t. No allocation. Without gains nothing changes.
    pub fn tick(&mut self, m: &Measurement, t: f64, log: Option<&dyn Log>) -> TickOutput {
        if crate::tick::envelope::restart_needed(&self.config, &self.state.envelope, m) {
            self.start(m, t);
        }
        // Disjoint borrows: the configuration is read while the running state changes.
        let Controller { config, schedule, decay, sliding_decay, state, scheduled } = self;
        let State {
            references,
            observers,
            load_observer,
            warned_clamp,
            last,
            integral,
            encoders,
            velocity_estimator,
            envelope,
            sliding_share,
        } = state;
        let (cfg, Some(schedule)) = (&**config, schedule.as_deref()) else {
            return TickOutput::default();
        };
        let at: &AtOperatingPoint = match scheduled {
            Some(at) if at.op == m.op => at,
            _ => scheduled.insert(AtOperatingPoint::new(cfg, schedule, m.op)),
        };
        let m = &match &at.estimator {
            Some(model) => {
                let (q, qd) = velocity_estimator.update(model, &m.q);
                Measurement { q, qd, ..*m }
            }
            None => Measurement {
                q: encoders.update(&m.q, &m.qd, cfg.period, cfg.encoder_filter_time, cfg.encoder_resolution),
                ..*m
            },
        };
        // Every tick: one sin_cos per measured angle, for the measured load (the envelope's
        // and the integrator's) and the observers' statics.
        let trig = crate::tick::envelope::AngleTrig::of(m);
        let load = crate::tick::envelope::measured_load_with(m, cfg.model.s_L, &trig);
        crate::tick::envelope::prepare(cfg, m, &at.feasible, references, envelope, integral, t, &load, log);
        let (wy, wphi) = (references[0].evaluate(t), references[1].evaluate(t));
        let mut r = reference_state(cfg, m, &wy, &wphi);
        let gains = at.gains;
        if gains.clamped && !*warned_clamp {
            *warned_clamp = true;
            if let Some(log) = log {
                log.warn(&format!(
                    "operating point m_L = {} kg, l_R0 = {} m lies outside the gain table [{}, {}] kg x [{}, {}] m: gains of the nearest edge are used",
                    m.op.m_L, m.op.l_R0, cfg.mass.min, cfg.mass.max, cfg.rope.min, cfg.rope.max
                ));
            }
        }

        // Feedback on the design states: x_y = [y_T, y_T + (l+s)φ_R, ẏ_T, ẏ_T + (l+s)φ̇_R].
        let lever = m.op.l_R0 + cfg.model.s_L;
        let x_y = |q: &[f64; 4], qd: &[f64; 4]| Vector4::new(q[0], q[0] + lever * q[1], qd[0], qd[0] + lever * qd[1]);
        let x_b = |q: &[f64; 4], qd: &[f64; 4]| Vector4::new(q[2], q[3], qd[2], qd[3]);
        let u_nf = if cfg.friction_feedforward {
            [cfg.trolley_friction.force(r.qd[0]), cfg.carriage_friction.force(r.qd[2])]
        } else {
            [0.0, 0.0]
        };
        let mut observed = m.observed_with(&at.models, &cfg.model, r.suspension_acceleration);
        if cfg.exact_static_feedforward {
            // The observers' statics are the nonlinear ones too (else a held tilt shows them
            // the linearisation error as a disturbance): G(q) in place of K q.
            crate::tick::feedforward::statics::nonlinear_statics(
                &mut observed[1],
                m.op.m_L,
                cfg.model.g,
                cfg.model.s_L,
                trig.load,
            );
        }
        let observer_gains = &at.observer_gains;
        let mut estimate = [0, 1].map(|i| observer_gains[i].map_or(0.0, |g| observers[i].estimate(&observed[i], &g)));
        let lm = load_model(cfg, &m.op);
        if cfg.load_moment_observer {
            // The b-axis estimate is the full-model observer's: force on the carriage d̂_C,
            // and the load's moment d̂_L moves the carriage reference.
            let d = load_observer.estimate(&m.qd, &lm);
            estimate[1] = d[2];
            if cfg.observer {
                r.q[2] += LoadObserver::carriage_shift(d[3], &lm, wphi[0]);
            }
        }
        // The coupled design: u_FB = −K (x − x_ref) − K_i z on the full state.
        let error = SVector::<f64, 8>::from_fn(|i, _| if i < 4 { m.q[i] - r.q[i] } else { m.qd[i - 4] - r.qd[i - 4] });
        let u_fb = match &at.coupled {
            Some(stiff) => {
                // sliding_gains: each drive's row from the sliding table by its speed.
                let c = match (&at.sliding, &cfg.sliding) {
                    (Some(soft), Some(s)) => {
                        let moving = references.iter().any(|r| r.moving(t));
                        *sliding_share = s.shares([m.qd[0], m.qd[2]], *sliding_share, *sliding_decay, moving);
                        coupled::Sliding::blend(stiff, soft, *sliding_share)
                    }
                    _ => *stiff,
                };
                let u = -(c.k * error) - c.k_i * Vector2::from(*integral);
                [u[0], u[1]]
            }
            None => [
                -gains.k_y.dot(&(x_y(&m.q, &m.qd) - x_y(&r.q, &r.qd))),
                -gains.k_b.dot(&(x_b(&m.q, &m.qd) - x_b(&r.q, &r.qd))),
            ],
        };
        let u_dc = if cfg.observer { estimate } else { [0.0, 0.0] };
        // The friction the observers take as known: the model at the measured velocity
        // (friction-aware, see rest_loop), else the feedforward's (the paper's).
        let known_friction = if cfg.friction_aware_observer {
            [cfg.trolley_friction.force(m.qd[0]), cfg.carriage_friction.force(m.qd[2])]
        } else {
            u_nf
        };
        let u_lf = [r.force_trolley, r.force_carriage];
        let k_g = [cfg.model.k_GT, cfg.model.k_GC];
        let mut out = TickOutput {
            reference: r,
            y_l_ref: wy[0],
            phi_l_ref: wphi[0],
            gains: Some(gains),
            estimate,
            ..Default::default()
        };
        let mut applied_lin = [0.0; 2];
        for i in 0..2 {
            let u = u_lf[i] + u_nf[i] + u_fb[i] + u_dc[i];
            let limit = cfg.force_limit[i];
            let applied = u.clamp(-limit, limit);
            out.saturated[i] = applied != u;
            out.torque[i] = applied / k_g[i];
            // The observer sees the force actually applied (anti-windup), less the
            // friction feedforward (it estimates what that leaves).
            if let Some(g) = &observer_gains[i] {
                observers[i].update(&observed[i], g, applied - known_friction[i], cfg.alpha_0, *decay);
            }
            applied_lin[i] = applied - known_friction[i];
            velocity_estimator.input[i] = applied_lin[i];
        }
        if cfg.load_moment_observer {
            load_observer.update(&m.q, &m.qd, &lm, applied_lin, *decay);
        }
        // Integral action with anti-windup: the integrators hold while a torque saturates.
        // The load position from the nonlinear geometry, so that a held tilt ends with y_L
        // on its reference (the linear C x differs by b_C (1 − cos φ_L) + s_L (φ_L − sin φ_L)).
        let integrators = cfg.coupled.integrators();
        if at.coupled.is_some() && cfg.coupled.integral_action && !out.saturated.contains(&true) {
            if integrators[0] {
                integral[0] += cfg.period * (load[0][0] - wy[0]);
            }
            integral[1] += cfg.period * (m.q[3] - wphi[0]);
        }
        crate::tick::envelope::finish(cfg, envelope, out.saturated);
        *last = out;
        out
    }
}
