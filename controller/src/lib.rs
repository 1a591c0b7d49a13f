//! CraneController: the gain-scheduled trajectory controller of the y-axis and b-axis
//! (seed §4–7) as an FMI 2.0 Co-Simulation model, sampled like a PLC task.
//!
//! u = u_LF + u_NF + u_FB + u_DC (32) per axis, torque u/k_G saturated at its limit:
//! - u_LF: flat-inverse feedforward, central or decentralised ([`feedforward`]);
//! - u_NF: the controller's friction model at the reference velocities;
//! - u_FB = −kᵀ(x − x_ref) with LQR gains interpolated from tables ([`schedule`]);
//! - u_DC = F̂ from reduced disturbance observers ([`observer`]).

#[cfg(feature = "c-api")]
pub mod capi;
pub mod care;
pub mod design;
pub mod feedforward;
pub mod load_observer;
pub mod observer;
pub mod rest_loop;
pub mod schedule;
pub mod static_feedforward;
pub mod trajectory;
pub mod variables;

use std::sync::Arc;

use nalgebra::{Vector2, Vector4};

use crane_interface::{DriveFriction, Mechanics};
use design::{AxisTuning, Bryson, ModelParameters, OperatingPoint, ReducedModel};
use feedforward::Mode;
use fmu::{
    CoSimModel, Context, DefaultExperiment, FromValues, IntegerRef, LogCategory, ModelError, ModelInfo, StateError,
    StateReader, StateWriter, Values, Variable,
};
use observer::{AxisMeasurement, Observer};
use schedule::{GainSchedule, Gains, Grid};
use trajectory::{Reference, PEAK_ACCELERATION_FACTOR, PEAK_SPEED_FACTOR};
use variables::*;

/// The friction law the plant simulates, for the friction feedforward.
pub use crane_friction::Friction;

/// Everything fixed after initialisation.
#[derive(Clone, Debug)]
pub struct Config {
    pub model: ModelParameters,
    pub trolley_friction: Friction,
    pub carriage_friction: Friction,
    pub mode: Mode,
    pub friction_feedforward: bool,
    pub observer: bool,
    /// Beyond the paper: [`rest_loop`], [`static_feedforward`], [`load_observer`].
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
}

impl Config {
    pub fn from_values(v: &Values) -> Result<Config, ModelError> {
        let name = |vr: u32| VARIABLES[vr as usize].name;
        for (lo, hi) in [(M_L_MIN, M_L_MAX), (L_R0_MIN, L_R0_MAX)] {
            if v.real(lo) >= v.real(hi) {
                return Err(ModelError::new(format!(
                    "{} = {} must be below {} = {}",
                    name(lo.vr()),
                    v.real(lo),
                    name(hi.vr()),
                    v.real(hi)
                )));
            }
        }
        for (c, s) in DriveFriction::COULOMB_STATIC.map(|(c, s)| (FRICTION[c], FRICTION[s])) {
            if v.real(s) < v.real(c) {
                return Err(ModelError::new(format!("{} must be at least {}", name(s.vr()), name(c.vr()))));
            }
        }
        // Checked before any table is allocated, whoever built the values.
        let grid_points = |vr: IntegerRef| {
            usize::try_from(v.integer(vr)).ok().filter(|n| (2..=schedule::MAX_GRID_POINTS).contains(n)).ok_or_else(
                || {
                    ModelError::new(format!(
                        "{} = {} is outside [2, {}]",
                        name(vr.vr()),
                        v.integer(vr),
                        schedule::MAX_GRID_POINTS
                    ))
                },
            )
        };
        let mode = Mode::from_integer(v.enumeration(FEEDFORWARD))
            .ok_or_else(|| ModelError::new(format!("feedforward = {} is not 0, 1 or 2", v.enumeration(FEEDFORWARD))))?;
        let model = ModelParameters(Mechanics::from_values(v, MECHANICS));
        let [trolley_friction, carriage_friction] = DriveFriction::from_values(v, FRICTION).drives();
        Ok(Config {
            model,
            trolley_friction,
            carriage_friction,
            mode,
            friction_feedforward: v.boolean(FRICTION_FEEDFORWARD),
            observer: v.boolean(OBSERVER),
            friction_aware_observer: v.boolean(FRICTION_AWARE_OBSERVER),
            exact_static_feedforward: v.boolean(EXACT_STATIC_FEEDFORWARD),
            load_moment_observer: v.boolean(LOAD_MOMENT_OBSERVER),
            alpha_0: v.real(ALPHA_0),
            y: AxisTuning {
                bryson: Bryson {
                    state: [v.real(BRYSON_Y_T), v.real(BRYSON_Y_L), v.real(BRYSON_V_T), v.real(BRYSON_V_L)],
                    force: v.real(BRYSON_F_MT),
                },
                alpha: v.real(ALPHA_Y),
            },
            b: AxisTuning {
                bryson: Bryson {
                    state: [v.real(BRYSON_B_C), v.real(BRYSON_PHI_L), v.real(BRYSON_V_C), v.real(BRYSON_OMEGA_L)],
                    force: v.real(BRYSON_F_MC),
                },
                alpha: v.real(ALPHA_B),
            },
            rope: Grid { min: v.real(L_R0_MIN), max: v.real(L_R0_MAX), points: grid_points(L_R0_POINTS)? },
            mass: Grid { min: v.real(M_L_MIN), max: v.real(M_L_MAX), points: grid_points(M_L_POINTS)? },
            certificate_margin: v.real(CERTIFICATE_MARGIN),
            force_limit: [v.real(TAU_MT_MAX) * model.k_GT, v.real(TAU_MC_MAX) * model.k_GC],
            period: v.real(T_S),
            transition_time: [v.real(TRANSITION_TIME_Y), v.real(TRANSITION_TIME_PHI)],
            speed_limit: [v.real(V_MAX_Y), v.real(OMEGA_MAX_PHI)],
            acceleration_limit: [v.real(A_MAX_Y), v.real(DOMEGA_MAX_PHI)],
        })
    }

    /// Transition duration for a move of `distance` on axis 0 (y_L) or 1 (φ_L).
    fn duration(&self, axis: usize, distance: f64) -> f64 {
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

/// The longest transition: speed and acceleration limits may lengthen a move up to here
/// (about 32 years), never to an infinite duration.
pub const MAX_TRANSITION_TIME: f64 = 1e9;

/// What one tick decided, for the outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickOutput {
    pub torque: [f64; 2],
    pub saturated: [bool; 2],
    pub estimate: [f64; 2],
    pub reference: feedforward::ReferenceState,
    pub y_l_ref: f64,
    pub phi_l_ref: f64,
    pub gains: Option<schedule::Gains>,
}

/// The running controller.
#[derive(Clone, Debug)]
pub struct CraneController {
    config: Option<Arc<Config>>,
    schedule: Option<Arc<GainSchedule>>,
    /// The last design computed (or reused) by this controller, keyed by the parameters it
    /// depends on: initialisation, a Get in initialization mode and the restoring of an FMU
    /// state reuse it while those are unchanged. Shared, so clones and snapshots are cheap.
    design: Option<Arc<Design>>,
    references: [Reference; 2],
    observers: [Observer; 2],
    load_observer: load_observer::LoadObserver,
    /// e^{−α0 T_s}, the observers' discrete decay per period.
    decay: f64,
    start_time: f64,
    next_tick: u64,
    warned_clamp: bool,
    /// The gains of the last operating point: the schedule is a pure function of it and the
    /// operating point (load mass, rope length) changes rarely, so the interpolation runs
    /// only when it does.
    scheduled: Option<AtOperatingPoint>,
    last: TickOutput,
}

/// The reduced design models (8)–(15) of both axes at an operating point.
fn design_models(p: &ModelParameters, op: &OperatingPoint) -> [ReducedModel; 2] {
    [p.y_reduced(op), p.b_reduced(op.m_L)]
}

/// The reference state of the feedforward: the flat inverse, with the exact static
/// relations when configured.
fn reference_state(
    cfg: &Config,
    m: &Measurement,
    wy: &trajectory::Derivatives,
    wphi: &trajectory::Derivatives,
) -> feedforward::ReferenceState {
    let mut r = feedforward::reference(cfg.mode, &cfg.model, &m.op, wy, wphi);
    if cfg.exact_static_feedforward {
        static_feedforward::apply(&mut r, cfg.mode, &cfg.model, &m.op, wphi);
    }
    r
}

/// The model of the load-moment observer at an operating point.
fn load_model(cfg: &Config, op: &OperatingPoint) -> load_observer::LoadModel {
    load_observer::LoadModel::new(&cfg.model, op, cfg.alpha_0)
}

/// A certified gain schedule and the exact parameter values it was computed from.
#[derive(Debug)]
struct Design {
    key: DesignKey,
    schedule: Arc<GainSchedule>,
}

/// Every parameter the gain design and its certificate depend on, as bits: equal keys give
/// bit-identical designs.
type DesignKey = [u64; 29];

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
    .map(f64::to_bits)
}

#[cfg(test)]
thread_local! {
    /// Gain designs computed on this thread (unit tests: a design is computed once per
    /// parameter set). Through the FMU the same count is the number of logDesign messages.
    static DESIGNS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The scheduled-gain outputs, which need the gain design.
const GAIN_OUTPUTS: [u32; 9] =
    [K_Y1.vr(), K_Y2.vr(), K_Y3.vr(), K_Y4.vr(), K_B1.vr(), K_B2.vr(), K_B3.vr(), K_B4.vr(), SCHEDULE_CLAMPED.vr()];

/// What a tick derives from the operating point alone: scheduled gains, design models and
/// observer gains.
#[derive(Clone, Copy, Debug)]
struct AtOperatingPoint {
    op: OperatingPoint,
    gains: Gains,
    models: [ReducedModel; 2],
    observer_gains: [Option<observer::Gains>; 2],
}

impl AtOperatingPoint {
    fn new(cfg: &Config, schedule: &GainSchedule, op: OperatingPoint) -> Self {
        let models = design_models(&cfg.model, &op);
        AtOperatingPoint {
            op,
            gains: schedule.gains(&op),
            models,
            observer_gains: models.map(|m| observer::Gains::of(&m, cfg.alpha_0)),
        }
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

impl Measurement {
    pub fn from_values(v: &Values) -> Self {
        let (q, qd) = crane_interface::split(MEASUREMENTS.map(|r| v.real(r)));
        Measurement {
            q,
            qd,
            op: OperatingPoint { l_R0: v.real(L_R0), m_L: v.real(M_L) },
            targets: [v.real(Y_L_TARGET), v.real(PHI_L_TARGET)],
        }
    }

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

impl CraneController {
    /// The controller designed and certified for these parameters: the tables and the
    /// stability certificate (the heavy work, done once).
    pub fn configured(v: &Values, ctx: Option<&Context>) -> Result<CraneController, ModelError> {
        Self::configured_reusing(v, ctx, None)
    }

    /// The same, reusing `previous`'s design when it was computed from the same parameters.
    fn configured_reusing(
        v: &Values,
        ctx: Option<&Context>,
        previous: Option<&Arc<Design>>,
    ) -> Result<CraneController, ModelError> {
        let config = Config::from_values(v)?;
        let key = design_key(&config);
        let design = match previous {
            Some(d) if d.key == key => d.clone(),
            _ => Arc::new(Design { key, schedule: Arc::new(Self::design(&config, ctx)?) }),
        };
        let mut c = CraneController::new(v);
        c.decay = (-config.alpha_0 * config.period).exp();
        c.config = Some(Arc::new(config));
        c.schedule = Some(design.schedule.clone());
        c.design = Some(design);
        Ok(c)
    }

    fn design(config: &Config, ctx: Option<&Context>) -> Result<GainSchedule, ModelError> {
        #[cfg(test)]
        DESIGNS.with(|n| n.set(n.get() + 1));
        let schedule = GainSchedule::design(&config.model, config.rope, config.mass, &config.y, &config.b)
            .map_err(|e| ModelError::new(e.to_string()))?;
        let worst =
            schedule.certify(&config.model, config.certificate_margin).map_err(|e| ModelError::new(e.to_string()))?;
        if let Some(ctx) = ctx {
            ctx.info(
                "logDesign",
                &format!(
                    "gain schedule certified on {}x{} points and cell centres: rightmost full closed-loop pole {:.3}{:+.3}i rad/s",
                    config.rope.points, config.mass.points, worst.re, worst.im
                ),
            );
        }
        Ok(schedule)
    }

    pub fn config(&self) -> Option<&Config> {
        self.config.as_deref()
    }

    pub fn schedule(&self) -> Option<&GainSchedule> {
        self.schedule.as_deref()
    }

    /// Puts the references at rest at the current targets and zeroes the estimates.
    pub fn start(&mut self, m: &Measurement, t0: f64) {
        self.references = [Reference::at_rest(m.targets[0]), Reference::at_rest(m.targets[1])];
        self.start_time = t0;
        self.next_tick = 0;
        if let Some(cfg) = self.config.clone() {
            let r = self.reference_at(&cfg, m, t0);
            let obs = m.observed(&cfg.model, r.suspension_acceleration);
            for (o, a) in self.observers.iter_mut().zip(&obs) {
                o.reset(a, cfg.alpha_0);
            }
            self.load_observer.reset(&m.qd, &load_model(&cfg, &m.op));
            self.last = TickOutput {
                reference: r,
                y_l_ref: m.targets[0],
                phi_l_ref: m.targets[1],
                gains: self.schedule.as_ref().map(|s| s.gains(&m.op)),
                ..TickOutput::default()
            };
        }
    }

    fn reference_at(&self, cfg: &Config, m: &Measurement, t: f64) -> feedforward::ReferenceState {
        let (wy, wphi) = (self.references[0].evaluate(t), self.references[1].evaluate(t));
        reference_state(cfg, m, &wy, &wphi)
    }

    /// One controller period at time t. No allocation.
    pub fn tick(&mut self, m: &Measurement, t: f64, ctx: Option<&Context>) -> TickOutput {
        // Disjoint borrows: the configuration is read while the running state changes.
        let CraneController {
            config,
            schedule,
            references,
            observers,
            load_observer,
            decay,
            warned_clamp,
            scheduled,
            last,
            ..
        } = self;
        let (Some(cfg), Some(schedule)) = (config.as_deref(), schedule.as_deref()) else {
            return TickOutput::default();
        };
        for (axis, reference) in references.iter_mut().enumerate() {
            let target = m.targets[axis];
            if target != reference.target() {
                let from = reference.evaluate(t)[0];
                reference.retarget(t, target, cfg.duration(axis, target - from));
            }
        }
        let (wy, wphi) = (references[0].evaluate(t), references[1].evaluate(t));
        let mut r = reference_state(cfg, m, &wy, &wphi);
        let at: &AtOperatingPoint = match scheduled {
            Some(at) if at.op == m.op => at,
            _ => scheduled.insert(AtOperatingPoint::new(cfg, schedule, m.op)),
        };
        let gains = at.gains;
        if gains.clamped && !*warned_clamp {
            *warned_clamp = true;
            if let Some(ctx) = ctx {
                ctx.warn(&format!(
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
            static_feedforward::nonlinear_statics(&mut observed[1], m.op.m_L, cfg.model.g, cfg.model.s_L);
        }
        let observer_gains = &at.observer_gains;
        let mut estimate = [0, 1].map(|i| observer_gains[i].map_or(0.0, |g| observers[i].estimate(&observed[i], &g)));
        let lm = load_model(cfg, &m.op);
        if cfg.load_moment_observer {
            // The b-axis estimate is the extended observer's: force d̂₁ and load moment d̂₂.
            let d = load_observer.estimate(&m.qd, &lm);
            estimate[1] = d[2];
            if cfg.observer {
                r.q[2] += load_observer::LoadObserver::carriage_shift(d[3], &lm, wphi[0]);
            }
        }
        let u_fb = [
            -gains.k_y.dot(&(x_y(&m.q, &m.qd) - x_y(&r.q, &r.qd))),
            -gains.k_b.dot(&(x_b(&m.q, &m.qd) - x_b(&r.q, &r.qd))),
        ];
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
        }
        if cfg.load_moment_observer {
            load_observer.update(&m.q, &m.qd, &lm, applied_lin, *decay);
        }
        *last = out;
        out
    }
}

impl CoSimModel for CraneController {
    const INFO: ModelInfo = ModelInfo {
        model_name: "CraneController",
        model_identifier: "CraneController",
        description: "Gain-scheduled trajectory control of a bridge crane's load position y_L and inclination phi_L: flat feedforward, friction feedforward, time-weighted LQR feedback, disturbance observers (Aschemann et al., IFAC 2002)",
        version: env!("CARGO_PKG_VERSION"),
        author: "Crane trajectory control project",
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 30.0, step_size: 1e-3 },
        log_categories: &[LogCategory { name: "logDesign", description: "The gain schedule design and its stability certificate" }],
        documentation: concat!(
            include_str!("doc_intro.html"),
            include_str!("../../docs/crane.svg"),
            "<figcaption>Coordinates, angles and signs (all drawn positive).</figcaption>\n</figure>\n",
            include_str!("../../docs/wiring.html"),
            include_str!("doc_body.html")
        ),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn new(_values: &Values) -> Self {
        CraneController {
            config: None,
            schedule: None,
            design: None,
            references: [Reference::at_rest(0.0), Reference::at_rest(0.0)],
            observers: [Observer::default(); 2],
            load_observer: Default::default(),
            decay: 1.0,
            start_time: 0.0,
            next_tick: 0,
            warned_clamp: false,
            scheduled: None,
            last: TickOutput::default(),
        }
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context) -> Result<(), ModelError> {
        let mut c = Self::configured_reusing(values, Some(ctx), self.design.as_ref())?;
        c.start(&Measurement::from_values(values), ctx.time);
        *self = c;
        self.write_outputs(values);
        Ok(())
    }

    /// Without the gain design unless a scheduled gain is asked for (or the design of these
    /// parameters is at hand): everything else a Get in initialization mode returns
    /// (torques 0, references, estimates) follows from the parameters alone.
    fn initial_outputs(&mut self, values: &mut Values, wanted: &[u32], ctx: &Context) -> Result<bool, ModelError> {
        let config = Config::from_values(values)?;
        let designed = self.design.as_ref().is_some_and(|d| d.key == design_key(&config));
        if designed || wanted.iter().any(|vr| GAIN_OUTPUTS.contains(vr)) {
            self.initialize(values, ctx)?;
            return Ok(true);
        }
        let mut c = CraneController::new(values);
        c.decay = (-config.alpha_0 * config.period).exp();
        c.config = Some(Arc::new(config));
        c.design = self.design.take();
        c.start(&Measurement::from_values(values), ctx.time);
        *self = c;
        self.write_outputs(values);
        Ok(false)
    }

    fn step_work(&self, _values: &Values, t: f64, h: f64) -> Result<f64, ModelError> {
        let Some(period) = self.config.as_ref().map(|c| c.period) else { return Ok(0.0) };
        // The ticks are compared with a tolerance of 1e-9 T_s and counted from the start:
        // where time's resolution is coarser than a thousandth of T_s, consecutive ticks
        // would round together (at t = 1e300 every tick is the same number) and the grid is
        // lost.
        let end = t + h;
        let resolution = end.abs().max(t.abs()) * f64::EPSILON;
        if resolution > 1e-3 * period {
            return Err(ModelError::new(format!(
                "the sampling period T_s = {period} s cannot be resolved at t = {end} s, where time's resolution is \
                 {resolution:.3e} s (at most T_s/1000 is needed)"
            )));
        }
        Ok((h / period).ceil() + 1.0)
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, ctx: &Context) -> Result<(), ModelError> {
        let Some(period) = self.config.as_ref().map(|c| c.period) else {
            return Err(ModelError::new("the controller is not initialised"));
        };
        let m = Measurement::from_values(values);
        // Ticks at start + k T_s inside [t, t + h); the inputs hold over the step.
        let eps = 1e-9 * period;
        loop {
            let tick_time = self.start_time + self.next_tick as f64 * period;
            if tick_time >= t + h - eps {
                break;
            }
            if tick_time >= t - eps {
                self.tick(&m, tick_time, Some(ctx));
            }
            self.next_tick += 1;
        }
        self.write_outputs(values);
        Ok(())
    }

    fn write_outputs(&self, v: &mut Values) {
        let o = &self.last;
        v.set_real(TAU_MT, o.torque[0]);
        v.set_real(TAU_MC, o.torque[1]);
        v.set_real(Y_L_REF, o.y_l_ref);
        v.set_real(PHI_L_REF, o.phi_l_ref);
        v.set_real(Y_T_REF, o.reference.q[0]);
        v.set_real(B_C_REF, o.reference.q[2]);
        if let Some(g) = &o.gains {
            for (i, vr) in [K_Y1, K_Y2, K_Y3, K_Y4].into_iter().enumerate() {
                v.set_real(vr, g.k_y[i]);
            }
            for (i, vr) in [K_B1, K_B2, K_B3, K_B4].into_iter().enumerate() {
                v.set_real(vr, g.k_b[i]);
            }
            v.set_boolean(SCHEDULE_CLAMPED, g.clamped);
        }
        v.set_real(F_FT_HAT, o.estimate[0]);
        v.set_real(F_FC_HAT, o.estimate[1]);
        v.set_boolean(SATURATED_T, o.saturated[0]);
        v.set_boolean(SATURATED_C, o.saturated[1]);
    }

    fn save_state(&self, w: &mut StateWriter) {
        for r in &self.references {
            r.write(w);
        }
        for o in &self.observers {
            w.f64(o.rho);
        }
        w.f64(self.start_time);
        w.u64(self.next_tick);
        w.bool(self.warned_clamp);
        let o = &self.last;
        w.f64s(&o.torque);
        w.bool(o.saturated[0]);
        w.bool(o.saturated[1]);
        w.f64s(&o.estimate);
        w.f64(o.y_l_ref);
        w.f64(o.phi_l_ref);
        w.f64s(&o.reference.q);
        w.f64s(&o.reference.qd);
        w.f64(o.reference.force_trolley);
        w.f64(o.reference.force_carriage);
        w.f64(o.reference.suspension_acceleration);
        // The gains of the last tick: the scheduling inputs may have changed since.
        let g = o.gains.unwrap_or(Gains { k_y: Vector4::zeros(), k_b: Vector4::zeros(), clamped: false });
        w.bool(o.gains.is_some());
        w.f64s(g.k_y.as_slice());
        w.f64s(g.k_b.as_slice());
        w.bool(g.clamped);
        w.f64s(&self.load_observer.rho);
    }

    fn load_state(&mut self, _values: &Values, time: f64, r: &mut StateReader) -> Result<(), StateError> {
        let invalid = |why: String| StateError::Invalid(format!("controller state: {why}"));
        // `initialize` has built the configuration and the tables from the restored values.
        let Some(cfg) = self.config.clone() else {
            return Err(invalid("the controller is not initialised".into()));
        };
        let references = [Reference::read(r)?, Reference::read(r)?];
        let mut observers = [Observer::default(); 2];
        for o in &mut observers {
            o.rho = r.f64()?;
        }
        let start_time = r.f64()?;
        let next_tick = r.u64()?;
        let warned_clamp = r.bool()?;
        let mut o = TickOutput::default();
        r.f64s(&mut o.torque)?;
        o.saturated = [r.bool()?, r.bool()?];
        r.f64s(&mut o.estimate)?;
        o.y_l_ref = r.f64()?;
        o.phi_l_ref = r.f64()?;
        r.f64s(&mut o.reference.q)?;
        r.f64s(&mut o.reference.qd)?;
        o.reference.force_trolley = r.f64()?;
        o.reference.force_carriage = r.f64()?;
        o.reference.suspension_acceleration = r.f64()?;
        let has_gains = r.bool()?;
        let mut g = Gains { k_y: Vector4::zeros(), k_b: Vector4::zeros(), clamped: false };
        r.f64s(g.k_y.as_mut_slice())?;
        r.f64s(g.k_b.as_mut_slice())?;
        g.clamped = r.bool()?;
        let mut load_observer = load_observer::LoadObserver::default();
        r.f64s(&mut load_observer.rho)?;
        if !has_gains {
            return Err(invalid("an initialised controller has scheduled gains".into()));
        }
        o.gains = Some(g);

        // Every number finite and of a size a run can reach (far below overflow, so that
        // nothing computed from it overflows either).
        let numbers = [
            ("observer state rho_T", observers[0].rho),
            ("observer state rho_C", observers[1].rho),
            ("load observer state rho_T", load_observer.rho[0]),
            ("load observer state rho_R", load_observer.rho[1]),
            ("load observer state rho_C", load_observer.rho[2]),
            ("load observer state rho_L", load_observer.rho[3]),
            ("torque tau_MT", o.torque[0]),
            ("torque tau_MC", o.torque[1]),
            ("estimate F_FT_hat", o.estimate[0]),
            ("estimate F_FC_hat", o.estimate[1]),
            ("y_L_ref", o.y_l_ref),
            ("phi_L_ref", o.phi_l_ref),
            ("reference force_trolley", o.reference.force_trolley),
            ("reference force_carriage", o.reference.force_carriage),
            ("reference suspension_acceleration", o.reference.suspension_acceleration),
        ];
        let arrays = [("reference q", &o.reference.q), ("reference qd", &o.reference.qd)];
        let gains = g.k_y.iter().chain(g.k_b.iter()).map(|&k| ("scheduled gain", k));
        let all =
            numbers.into_iter().chain(arrays.iter().flat_map(|(n, a)| a.iter().map(move |&x| (*n, x)))).chain(gains);
        for (name, x) in all {
            if !trajectory::reachable(x) {
                return Err(invalid(format!(
                    "{name} = {x} is not finite or beyond {:e}",
                    trajectory::LARGEST_REACHABLE
                )));
            }
        }
        for (axis, (reference, vr)) in references.iter().zip([Y_L_TARGET, PHI_L_TARGET]).enumerate() {
            let var = &VARIABLES[vr.vr() as usize];
            if !var.admits(reference.target()) {
                return Err(invalid(format!(
                    "reference target {} is outside the range of {}",
                    reference.target(),
                    var.name
                )));
            }
            if let Some((start, duration)) = reference.transition_timing() {
                let started = start <= time + 1e-9 * (1.0 + time.abs());
                if !started || !(cfg.transition_time[axis]..=MAX_TRANSITION_TIME).contains(&duration) {
                    return Err(invalid(format!(
                        "the {} transition from t = {start} s lasting {duration} s does not fit the time {time} s or the limits [{}, {MAX_TRANSITION_TIME}] s",
                        var.name, cfg.transition_time[axis]
                    )));
                }
            }
        }
        // The ticks lie on start_time + k T_s; the next one is due within a period of now,
        // which also bounds the work of the next step.
        let next = start_time + next_tick as f64 * cfg.period;
        let tol = 1e-9 * (1.0 + time.abs()) + 1e-6 * cfg.period;
        let started = start_time <= time + tol;
        if !started || !(time - cfg.period - tol..=time + cfg.period + tol).contains(&next) {
            return Err(invalid(format!(
                "the next tick {next_tick} at {next} s (start {start_time} s, T_s = {} s) does not follow the time {time} s",
                cfg.period
            )));
        }
        self.references = references;
        self.observers = observers;
        self.load_observer = load_observer;
        self.start_time = start_time;
        self.next_tick = next_tick;
        self.warned_clamp = warned_clamp;
        self.scheduled = None;
        self.last = o;
        Ok(())
    }
}

// The packaged FMU exports the standard names; the feature `fmi-prefix` the prefixed ones
// (FMI2_FUNCTION_PREFIX, for static linking beside the other model: bundle/).
#[cfg(not(feature = "fmi-prefix"))]
fmu::export_fmu!(CraneController);
#[cfg(feature = "fmi-prefix")]
fmu::export_fmu!(CraneController, prefix = "CraneController_");

#[cfg(test)]
mod tests {
    use super::*;

    fn designs() -> usize {
        DESIGNS.with(|n| n.get())
    }

    #[test]
    fn a_design_is_reused_while_its_parameters_are_unchanged() {
        let mut v = Values::from_start(VARIABLES);
        let before = designs();
        let a = CraneController::configured_reusing(&v, None, None).unwrap();
        assert_eq!(designs(), before + 1);
        // Parameters the design does not depend on: reused.
        v.set_real(Y_L_TARGET, 1.0);
        v.set_real(TRANSITION_TIME_Y, 5.0);
        v.set_boolean(OBSERVER, false);
        let b = CraneController::configured_reusing(&v, None, a.design.as_ref()).unwrap();
        assert_eq!(designs(), before + 1);
        assert!(Arc::ptr_eq(a.schedule.as_ref().unwrap(), b.schedule.as_ref().unwrap()));
        // One it depends on: a new design, equal to one made from scratch.
        v.set_real(BRYSON_F_MC, 4400.0);
        let c = CraneController::configured_reusing(&v, None, b.design.as_ref()).unwrap();
        assert_eq!(designs(), before + 2);
        let fresh = CraneController::configured(&v, None).unwrap();
        let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        assert_eq!(c.schedule().unwrap().gains(&op), fresh.schedule().unwrap().gains(&op));
        assert_ne!(c.schedule().unwrap().gains(&op), a.schedule().unwrap().gains(&op));
        // -0.0 and 0.0 are different keys: "exact values" means bits.
        v.set_real(CERTIFICATE_MARGIN, -0.0);
        let d = CraneController::configured_reusing(&v, None, fresh.design.as_ref()).unwrap();
        assert!(!Arc::ptr_eq(d.design.as_ref().unwrap(), fresh.design.as_ref().unwrap()));
    }

    #[test]
    fn table_sizes_are_checked_before_anything_is_allocated() {
        for n in [-1, 0, 1, 201, i32::MAX] {
            let mut v = Values::from_start(VARIABLES);
            v.set_integer(M_L_POINTS, n);
            let err = Config::from_values(&v).unwrap_err();
            assert!(err.0.contains("m_L_points") && err.0.contains("200"), "{err}");
        }
    }

    #[test]
    fn a_tiny_speed_limit_gives_a_finite_transition() {
        let mut v = Values::from_start(VARIABLES);
        v.set_real(V_MAX_Y, 5e-324);
        v.set_real(A_MAX_Y, 5e-324);
        let cfg = Config::from_values(&v).unwrap();
        assert_eq!(cfg.duration(0, 2.0), MAX_TRANSITION_TIME);
        let mut r = Reference::at_rest(0.0);
        assert!(r.retarget(0.0, 2.0, cfg.duration(0, 2.0)));
        assert!(r.evaluate(1.0).iter().all(|d| d.is_finite()));
    }
}
