//! The running control law (the paper's §4–7): its state between ticks and one tick, in
//! order — the references within the envelope, the feedforward, the estimates, the
//! feedback, saturation and the observers' and integrators' updates. Plain Rust without FMI
//! types, used by the FMU ([`crate::interfaces::fmi`]) and the C API (`capi`); whatever it
//! reports goes through [`Log`]. The gains come from the design ([`Controller::designed`]).
//!
//! u = u_LF + u_NF + u_FB + u_DC (32) per axis, force saturated at its limit, torque u/k_G.

use std::sync::Arc;

use nalgebra::{SVector, Vector2, Vector4};

use crate::config::{Config, Log, Measurement, VelocitySource};
use crate::design::coupled::CoupledGains;
use crate::design::pipeline::Design;
use crate::design::schedule::{GainSchedule, Gains, ScheduleError};
use crate::estimation::encoder_filter::EncoderFilter;
use crate::estimation::load_observer::{LoadModel, LoadObserver};
use crate::estimation::observer::{self, AxisMeasurement, Observer};
use crate::estimation::velocity_estimator::{self as estimator, EstimatorModel, VelocityEstimator};
use crate::model::{ModelParameters, OperatingPoint, ReducedModel};
use crate::tick::feedforward::flat::{Coefficients, ReferenceState};
use crate::tick::feedforward::{reference_state, reference_state_hoisting, reference_state_with};
use crate::tick::hoist::{HoistInput, HoistOutput, HoistState};
use crate::tick::supervision::{SupervisionState, SIGNALS};
use crate::tick::trajectory::Reference;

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
    /// The measured operating point the gains were scheduled at.
    pub op: OperatingPoint,
    /// The hoist axis (`hoist`; without it torque 0 and the measured rope length).
    pub hoist: HoistOutput,
    /// [`crate::tick::standstill`]: the brake commands (true: closed), whether the brakes
    /// hold or are being closed or opened, and whether a brake slipped.
    pub brakes: [bool; 2],
    pub standstill: bool,
    pub brake_slip: bool,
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
    coupled: Option<CoupledGains>,
    /// The sliding table's gains (`sliding_gains`).
    sliding: Option<CoupledGains>,
    /// The velocity estimator's model and gain (velocity_source = estimated, or the
    /// supervision's switch to it: `estimated`).
    estimator: Option<EstimatorModel>,
    estimated: bool,
    /// The load-moment observer's model.
    load_model: LoadModel,
    /// The flat inverse's coefficients.
    flat: Coefficients,
    /// The last blend of the stiff and sliding rows with the shares (as bits) it was made
    /// with: a drive's share stays at exactly 1 while it slides and decays slowly to 0 at
    /// rest, so the same blend recurs over many ticks.
    blended: std::cell::Cell<Option<([u64; 2], CoupledGains)>>,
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
    fn new(cfg: &Config, schedule: &GainSchedule, op: OperatingPoint, estimated: bool) -> Self {
        let models = design_models(&cfg.model, &op);
        AtOperatingPoint {
            op,
            gains: reported_gains(schedule, &op),
            coupled: schedule.coupled.as_ref().map(|c| c.gains(&op)),
            // On the filter's velocities the stiff table alone, as the estimator's certificate.
            sliding: schedule.coupled.as_ref().filter(|_| !estimated).and_then(|c| c.sliding_gains(&op)),
            models,
            observer_gains: models.map(|m| observer::Gains::of(&m, cfg.alpha_0)),
            estimator: if estimated { estimator::filter_at(cfg, &op) } else { estimator::at(cfg, &op) },
            estimated,
            feasible: std::cell::Cell::new(None),
            load_model: load_model(cfg, &op),
            flat: Coefficients::of(&cfg.model, &op),
            blended: std::cell::Cell::new(None),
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
    /// The hoist axis (`hoist`).
    pub hoist: HoistState,
    /// The plausibility checks and the safe stop ([`crate::tick::supervision`]).
    pub supervision: SupervisionState,
    /// The holding brakes' phases ([`crate::tick::standstill`]).
    pub standstill: crate::tick::standstill::StandstillState,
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
    /// The observers' hold factors over a period, (e^{−α0 T_s} − 1)/(−α0) and
    /// (1 − e^{−α0 T_s})/α0 as each writes it, and the encoder filter's T_s/T_f: constants of
    /// the configuration, not divided anew every tick.
    holds: [f64; 2],
    encoder_gain: f64,
    /// The supervision's thresholds, derived from the configuration once.
    thresholds: crate::tick::supervision::checks::Thresholds,
    state: State,
    /// The gains of the last operating point: the schedule is a pure function of it and the
    /// operating point (load mass, rope length) changes rarely, so the interpolation runs
    /// only when it does.
    scheduled: Option<AtOperatingPoint>,
    /// The hoist's inputs for the next ticks ([`Controller::set_hoist_input`]).
    hoist_input: HoistInput,
    /// The planning work of the last tick (a count, not part of the state).
    planning: crate::tick::envelope::Work,
    /// Which readings of the next ticks the caller vouches for (the C API's validity flags;
    /// all true through FMI, where a value that is not a number is refused by fmi2SetReal).
    valid: [bool; SIGNALS],
}

impl Controller {
    /// The law for `config` with these gains (shared, so clones and snapshots are cheap).
    pub fn new(config: Config, schedule: Option<Arc<GainSchedule>>) -> Controller {
        Controller {
            decay: (-config.alpha_0 * config.period).exp(),
            holds: {
                let decay = (-config.alpha_0 * config.period).exp();
                [observer::hold_factor(config.alpha_0, decay), (1.0 - decay) / config.alpha_0]
            },
            encoder_gain: config.period / config.encoder_filter_time,
            sliding_decay: config.sliding.map_or(0.0, |s| s.decay(config.period)),
            thresholds: crate::tick::supervision::checks::Thresholds::of(&config),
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
                hoist: HoistState::default(),
                supervision: SupervisionState::default(),
                standstill: Default::default(),
            },
            scheduled: None,
            hoist_input: HoistInput::default(),
            planning: crate::tick::envelope::Work::new(0),
            valid: [true; SIGNALS],
        }
    }

    /// The law for `config` with a gain schedule designed and certified for it.
    pub fn designed(config: Config, log: Option<&dyn Log>) -> Result<Controller, ScheduleError> {
        let design = Design::reusing(&config, None, log)?;
        Ok(Controller::new(config, Some(design.schedule().clone())))
    }

    /// The hoist's inputs (rope speed, rope target) the next start and ticks read; they hold
    /// until set again, like the inputs of an FMI step.
    pub fn set_hoist_input(&mut self, input: HoistInput) {
        self.hoist_input = input;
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

    pub(crate) fn state_mut(&mut self) -> &mut State {
        &mut self.state
    }

    /// Continues from a saved running state.
    pub fn restore(&mut self, state: State) {
        self.state = state;
        self.scheduled = None;
    }

    /// The references' planning work of the last tick: reference states and candidates of
    /// the envelope's searches (bounded by [`crate::tick::envelope::TICK_SAMPLES`]).
    pub fn planning_work(&self) -> crate::tick::envelope::Work {
        self.planning
    }

    /// Which readings the following ticks may trust (false: stale or missing, a fault).
    pub fn set_validity(&mut self, valid: [bool; SIGNALS]) {
        self.valid = valid;
    }

    /// Clears the faults and the safe stop: the checks start afresh from the next reading
    /// and the references go from where they are to the targets again.
    pub fn reset_faults(&mut self) {
        self.state.supervision = SupervisionState::starting_with(self.state.last.op.m_L);
    }

    /// What the last tick (or the start) decided.
    pub fn last(&self) -> &TickOutput {
        &self.state.last
    }

    /// The coupled design's gains at the last tick's (or the start's) operating point, the
    /// table's (before `sliding_gains` blends in the sliding table): a function of the running
    /// state, like the other outputs, so that a restored state implies them. None with the
    /// paper's design or without a design.
    pub fn coupled_gains(&self) -> Option<CoupledGains> {
        let op = &self.state.last.op;
        match &self.scheduled {
            Some(at) if at.op == *op => at.coupled,
            _ => self.schedule.as_ref()?.coupled.as_ref().map(|c| c.gains(op)),
        }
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
        let m = &crate::tick::supervision::checks::startable(&cfg, m);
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
        if cfg.hoist.is_some() {
            s.hoist = HoistState::start(m.op.l_R0, self.hoist_input.target);
        }
        s.supervision = SupervisionState::starting_with(m.op.m_L);
        s.last = TickOutput {
            hoist: HoistOutput { rope_reference: m.op.l_R0, ..Default::default() },
            reference: r,
            y_l_ref: wy[0],
            phi_l_ref: wphi[0],
            gains: self.schedule.as_ref().map(|schedule| reported_gains(schedule, &m.op)),
            op: m.op,
            ..TickOutput::default()
        };
    }

    /// One controller period at time t: the law's tick, with `standstill` through the
    /// brakes' phases ([`crate::tick::standstill`]). No allocation.
    pub fn tick(&mut self, m: &Measurement, t: f64, log: Option<&dyn Log>) -> TickOutput {
        match self.config.standstill {
            Some(tolerances) => crate::tick::standstill::tick(self, &tolerances, m, t, log),
            None => self.tick_law(m, t, log),
        }
    }

    /// The law's tick at time t. No allocation. Without gains nothing changes.
    pub(crate) fn tick_law(&mut self, m: &Measurement, t: f64, log: Option<&dyn Log>) -> TickOutput {
        if crate::tick::envelope::restart_needed(&self.config, &self.state.envelope, m) {
            self.start(m, t);
        }
        // Disjoint borrows: the configuration is read while the running state changes.
        let Controller {
            config,
            schedule,
            decay,
            sliding_decay,
            holds,
            encoder_gain,
            thresholds,
            state,
            scheduled,
            hoist_input,
            planning,
            valid,
        } = self;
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
            hoist,
            supervision,
            standstill: _,
        } = state;
        let (cfg, Some(schedule)) = (&**config, schedule.as_deref()) else {
            return TickOutput::default();
        };
        // The readings the checks trust, the faulty ones replaced by their predictions; a
        // new fault plans the references to rest, and the law goes on towards that rest.
        let estimated_before = crate::tick::supervision::velocities_estimated(cfg, supervision);
        let law_velocity: [f64; 4] = match estimated_before {
            true => std::array::from_fn(|i| velocity_estimator.state[4 + i]),
            false => last.reference.qd,
        };
        let stopping = supervision.safe_stop;
        let mut m = crate::tick::supervision::checks::supervise_with(
            cfg,
            thresholds,
            supervision,
            m,
            valid,
            t,
            &law_velocity,
            log,
        );
        let hoist_input =
            &crate::tick::supervision::drum::trusted_input(cfg, supervision, &mut m, hoist_input, hoist, t, log);
        crate::tick::supervision::start_filter(cfg, supervision, estimated_before, velocity_estimator, &m, t, log);
        let estimated = crate::tick::supervision::velocities_estimated(cfg, supervision);
        if supervision.safe_stop {
            if !stopping {
                supervision.stop_targets =
                    crate::tick::supervision::safe_stop_targets(cfg, &m, references, envelope, t, log);
                crate::tick::supervision::drum::plan_stop(cfg, supervision, hoist, t);
            }
            m.targets = supervision.stop_targets;
        }
        let m = &m;
        let at: &AtOperatingPoint = match scheduled {
            Some(at) if at.op == m.op && at.estimated == estimated => at,
            _ => scheduled.insert(AtOperatingPoint::new(cfg, schedule, m.op, estimated)),
        };
        // Hoisting: the rope's planned length first (the y/b feedforward runs along it); an
        // operating point outside the gain table by more than its certificate covers refuses
        // every move (the targets held as last accepted).
        let refused = cfg.hoist.is_some() && at.gains.clamped && crate::tick::hoist::beyond_certified(cfg, &m.op);
        let rope = cfg.hoist.as_ref().map(|h| {
            let target = crate::tick::supervision::drum::target(cfg, supervision, hoist_input);
            hoist.reference(cfg, h, target, m.op.m_L, t, refused, log)
        });
        let held = Measurement { targets: envelope.requested, ..*m };
        let m = if refused { &held } else { m };
        let m = &match &at.estimator {
            Some(model) => {
                let (q, qd) = velocity_estimator.update(model, &m.q);
                Measurement { q, qd, ..*m }
            }
            None => Measurement {
                q: encoders.update_with_gain(
                    &m.q,
                    &m.qd,
                    cfg.period,
                    cfg.encoder_filter_time,
                    *encoder_gain,
                    cfg.encoder_resolution,
                ),
                ..*m
            },
        };
        // Every tick: one sin_cos per measured angle (`fast_math`: of small angles by
        // polynomial, crate::tick::fastmath), for the measured load (the envelope's
        // and the integrator's) and the observers' statics.
        let trig = crate::tick::envelope::AngleTrig::of_as(m, cfg.fast_math);
        let load = crate::tick::envelope::measured_load_with(m, cfg.model.s_L, &trig);
        let evaluated = crate::tick::envelope::prepare(
            cfg,
            m,
            &at.feasible,
            references,
            envelope,
            planning,
            integral,
            t,
            &load,
            crate::tick::hoist::planned_rope(cfg, hoist),
            log,
        );
        let [wy, wphi] = evaluated.unwrap_or_else(|| [references[0].evaluate(t), references[1].evaluate(t)]);
        // sin and cos of φ_L,ref, once for the exact statics and the carriage shift.
        let shifts = cfg.load_moment_observer && cfg.observer;
        let phi_ref_trig =
            (cfg.exact_static_feedforward || shifts).then(|| crate::tick::fastmath::sin_cos_as(cfg.fast_math, wphi[0]));
        let mut r = match &rope {
            Some(wl) if cfg.hoist.as_ref().is_some_and(|h| h.varying_rope_feedforward) => {
                reference_state_hoisting(cfg, &at.flat, &wy, &wphi, wl, phi_ref_trig)
            }
            _ => reference_state_with(cfg, &at.flat, &wy, &wphi, phi_ref_trig),
        };
        let gains = at.gains;
        if gains.clamped && !*warned_clamp && cfg.hoist.is_none() {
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
        if cfg.hoist.is_some() {
            crate::tick::hoist::rope_coupling(&mut observed[0], m.op.m_L, lever, hoist_input.rope_speed);
        }
        let observer_gains = &at.observer_gains;
        let mut estimate = [0, 1].map(|i| observer_gains[i].map_or(0.0, |g| observers[i].estimate(&observed[i], &g)));
        let lm = &at.load_model;
        if cfg.load_moment_observer {
            // The b-axis estimate is the full-model observer's: force on the carriage d̂_C,
            // and the load's moment d̂_L moves the carriage reference.
            let d = load_observer.estimate(&m.qd, lm);
            estimate[1] = d[2];
            if let (true, Some((_, cos))) = (shifts, phi_ref_trig) {
                r.q[2] += LoadObserver::carriage_shift_with_cos(d[3], lm, cos);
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
                        let key = sliding_share.map(f64::to_bits);
                        match at.blended.get() {
                            Some((k, c)) if k == key => c,
                            _ => {
                                let c = crate::config::Sliding::blend(stiff, soft, *sliding_share);
                                at.blended.set(Some((key, c)));
                                c
                            }
                        }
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
            op: at.op,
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
                observers[i].update_held(&observed[i], g, applied - known_friction[i], cfg.alpha_0, *decay, holds[0]);
            }
            applied_lin[i] = applied - known_friction[i];
            velocity_estimator.input[i] = applied_lin[i];
        }
        if cfg.load_moment_observer {
            // G(q) from the tick's sin and cos of the measured angles.
            let g = crate::estimation::load_observer::gravity_with(&lm.p, &lm.op, &m.q, trig.rope.0, trig.load);
            load_observer.update_with(&m.qd, lm, applied_lin, *decay, holds[1], g);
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
        if let (Some(h), Some(wl)) = (&cfg.hoist, &rope) {
            let measured = (m.op.l_R0, hoist_input.rope_speed);
            out.hoist = hoist.control(h, wl, (r.q[1], r.qd[1]), measured, m.op.m_L, cfg.model.g, cfg.period);
        } else {
            out.hoist.rope_reference = m.op.l_R0;
        }
        if supervision.safe_stop {
            crate::tick::supervision::hold(cfg, supervision, &mut out, last.torque, t, log);
        }
        crate::tick::envelope::finish(cfg, envelope, out.saturated);
        *last = out;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::variables::VARIABLES;

    /// What the law keeps instead of deriving anew at every tick (the operating point's
    /// models and coefficients, the sliding blend by the shares' bits) changes no bit of a
    /// tick's outputs: against a law that drops it before every tick (`restore`), over a move
    /// with a swinging, drifting measurement, the shares reaching their bounds and an
    /// operating point that changes twice.
    #[test]
    fn what_the_tick_keeps_changes_no_bit() {
        let cfg = Config::from_values(&fmu::Values::from_start(VARIABLES)).unwrap();
        let mut kept = Controller::designed(cfg, None).unwrap();
        let mut m = Measurement {
            q: [0.0; 4],
            qd: [0.0; 4],
            op: OperatingPoint { l_R0: 4.85, m_L: 930.0 },
            targets: [0.0, 0.0],
        };
        kept.start(&m, 0.0);
        let mut fresh = kept.clone();
        m.targets = [1.5, 0.04];
        for k in 0..4000 {
            let t = k as f64 * 1e-3;
            // The measurement follows the last reference with a small swing on it: the
            // torques stay off their limits and the drives slow through zero speed.
            let (s, c) = (7.0 * t).sin_cos();
            let r = kept.last().reference;
            let swing = [0.002 * s, 0.004 * c, -0.003 * s, 0.005 * c];
            m.q = std::array::from_fn(|i| r.q[i] + swing[i]);
            m.qd = std::array::from_fn(|i| r.qd[i] + 7.0 * swing[(i + 1) % 4]);
            if k == 2000 {
                m.op.m_L = 1200.0;
            } else if k == 3000 {
                m.op.l_R0 = 3.5;
            }
            let a = kept.tick(&m, t, None);
            let state = *fresh.state();
            fresh.restore(state);
            let b = fresh.tick(&m, t, None);
            // Debug prints each number's shortest round trip: equal text, equal bits.
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "tick {k}");
        }
        assert_eq!(format!("{:?}", kept.state()), format!("{:?}", fresh.state()));
    }

    /// The tick shares sin and cos of an angle between uses that call sin_cos, sin or cos:
    /// the same bits either way.
    #[test]
    fn sin_cos_is_sin_and_cos_to_the_bit() {
        for k in -20_000..=20_000 {
            let x = k as f64 * 1.37e-4 + 1e-9 * (k as f64).powi(2);
            let (s, c) = x.sin_cos();
            assert_eq!((s.to_bits(), c.to_bits()), (x.sin().to_bits(), x.cos().to_bits()), "{x}");
        }
    }
}
