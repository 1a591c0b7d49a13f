//! The certificates of the two designs as the initialisation runs them (the paper's tables,
//! the coupled table and its sliding table), the rest loop with the drives' friction, and
//! the messages they log or refuse with.

use nalgebra::Matrix2;

use crate::config::{Config, CoupledTuning, FeedbackDesign, Robustness, Sliding};
use crate::design::certificate::certify::*;
use crate::design::certificate::loops::*;
use crate::design::certificate::poles::*;
use crate::design::certificate::probe::*;
use crate::design::certificate::sampled::*;
use crate::design::coupled::{lqr_for, CoupledSchedule};
use crate::design::parallel;
use crate::design::schedule::GainSchedule;
use crate::model::OperatingPoint;

pub(super) fn robustness_text(c: &Config) -> String {
    format!(
        "the whole sampled loop (T_s = {} s, observers {}, {}) at every grid point and cell centre, for plants with m_L within ±{} % and l_R0 within ±{} % of the controller's values",
        c.period,
        if c.observer { "compensating" } else { "not compensating" },
        match structure(c).integral { [true, _] => "error integrators (y_L, phi_L)", [false, true] => "the phi_L error integrator", [false, false] => "no integrators" },
        100.0 * c.robust.mass,
        100.0 * c.robust.rope
    )
}

/// The loop at rest with the drives' friction: the friction law F(v) linearised at creep as
/// a viscous slope σ = F_s / v_ε on the plant's drive (the describing function of the law
/// at small velocity amplitudes; larger amplitudes give smaller slopes, checked by the
/// regular certificate at σ = 0), and, with `friction_aware_observer`, the model's slope
/// inside the observers, which take the model's friction at the measured velocity as known.
/// Measured mechanism ([`crate::design::rest_loop`], examples/friction_certificate.rs): where this loop has
/// a pole right of the axis the load hunts at rest with that pole's frequency (the coupled
/// design with the trolley velocity weighted softly: +0.048 ± 1.80i rad/s for a plant
/// friction 1.5 × the model's, a 3.5 s limit cycle of 0.7 mm in simulation). Checked at the
/// grid points and cell centres on the plant the controller measures, for each drive and for
/// both at once at 1 × and `certificate_friction` × the model's friction. Returns the worst
/// finding with its slopes, None when not checked.
pub fn certify_friction(
    c: &Config,
    feedback: &(dyn Fn(&OperatingPoint) -> FullFeedback + Sync),
) -> Result<Option<(Finding, [f64; 2])>, String> {
    let factor = c.certificate_friction;
    if factor == 0.0 {
        return Ok(None);
    }
    let creep = c.creep_slopes();
    let model_slope = if c.friction_aware_observer { creep } else { [0.0; 2] };
    let base = structure(c);
    let slopes =
        [1.0, factor].map(|k| [[k * creep[0], creep[1]], [creep[0], k * creep[1]], [k * creep[0], k * creep[1]]]);
    let slopes = [slopes[0][0], slopes[0][1], slopes[0][2], slopes[1][0], slopes[1][1], slopes[1][2]];
    let points = points(&c.rope, &c.mass);
    let poles = parallel::map(&points, |(op, _)| {
        let fb = feedback(op);
        // The slopes do not enter the observers' probing.
        let probed = probe(&c.model, op, &LoopStructure { model_slope, ..base });
        let mut seen = Vec::with_capacity(6);
        slopes.map(|slope| {
            let s = LoopStructure { plant_slope: slope, model_slope, ..base };
            checked_pole(&c.model, probed.as_ref(), op, &fb, &s, &mut seen)
        })
    });
    let mut worst: Option<(Finding, [f64; 2])> = None;
    for ((op, interpolated), poles) in points.into_iter().zip(poles) {
        for (index, (slope, pole)) in slopes.into_iter().zip(poles).enumerate() {
            let k = if index < 3 { 1.0 } else { factor };
            let finding = Finding { controller: op, plant: op, interpolated, pole };
            if pole.re.is_nan() || pole.re >= -c.certificate_margin {
                return Err(format!(
                        "the loop at rest hunts: with the drives' friction at creep as viscous slopes sigma_T = {:.3e}, sigma_C = {:.3e} N.s/m ({} x the model's static friction over v_friction_reg on the drive(s) checked), {} is not left of -certificate_margin = -{} rad/s; \
                         remedies: {}",
                        slope[0],
                        slope[1],
                        k,
                        finding.describe(),
                        c.certificate_margin,
                        if base.estimator.is_some() {
                            "velocity_source = estimated narrows this margin (the law sees the Kalman filter's velocities, which lag the drives'): velocity_source = measured, or a certificate_friction as low as the loop holds to accept hunting at rest above it"
                        } else {
                            "a firmer trolley velocity weight (smaller bryson_c_v_T), friction_aware_observer = true, or certificate_friction = 0 to accept hunting at rest (the paper's observer hunts)"
                        }
                    ));
            }
            if worst.is_none_or(|(w, _)| pole.re > w.pole.re) {
                worst = Some((finding, slope));
            }
        }
    }
    Ok(worst)
}

pub(super) fn log_friction(c: &Config, log: DesignLog, name: &str, worst: &Option<(Finding, [f64; 2])>) {
    if let (Some(log), Some((f, slope))) = (log, worst) {
        log(&format!(
            "design = {name}: rest loop with friction slopes up to {} x the model's at every grid point and cell centre: worst at {} (sigma_T = {:.3e}, sigma_C = {:.3e} N.s/m)",
            c.certificate_friction,
            f.describe(),
            slope[0],
            slope[1]
        ));
    }
}

/// Where the certificate reports its outcome (the FMU: the logDesign category).
pub type DesignLog<'a> = Option<&'a dyn Fn(&str)>;

pub(super) fn log_certified(c: &Config, log: DesignLog, name: &str, outcome: &Outcome) {
    if let (Some(log), Outcome::Certified { worst, checked }) = (log, outcome) {
        log(&format!(
            "design = {name}: whole-loop certificate on {checked} loops, {}: worst at {}",
            robustness_text(c),
            worst.describe()
        ));
    }
}

/// Where the loop fails on the controller's own model (no load-data error), at any point of
/// the table: then the load data are not to blame but the period the feedback is sampled
/// at. None where every nominal loop holds.
fn nominal_failure(c: &Config, feedback: Feedback, s: &LoopStructure) -> Option<Finding> {
    let exact = Robustness { mass: 0.0, rope: 0.0 };
    match certify(&c.model, &c.rope, &c.mass, feedback, s, &exact, c.certificate_margin) {
        Outcome::Failed(f) => Some(f),
        Outcome::Certified { .. } => None,
    }
}

/// The advice for a nominal failure: it names the period, the nominal loop's failing pole
/// and the weights that set the loop's speed.
fn period_advice(c: &Config, nominal: &Finding, sampled: Option<f64>, weights: &str) -> String {
    let remedy = match sampled {
        None => "feedback_design = discrete (or auto) to design for the sampled plant, run the controller at a shorter period, or soften the feedback",
        Some(_) => "run the controller at a shorter period, or soften the feedback",
    };
    format!(
        "{NOMINAL_FAILURE}, at {}, so the load data are not the cause: \
         the feedback is too fast for T_s = {} s (poles near pi/T_s = {:.1} rad/s are the sampling's): {remedy} ({weights})",
        nominal.describe(),
        c.period,
        std::f64::consts::PI / c.period
    )
}

/// The whole-loop certificate of the paper's design (its continuous full-model check runs
/// as before, in [`GainSchedule::certify`]).
pub fn certify_paper(c: &Config, schedule: &GainSchedule, log: DesignLog) -> Result<(), String> {
    let p = &c.model;
    let name = design_name("paper", schedule.sampled);
    let feedback = |op: &OperatingPoint| {
        let g = schedule.gains(op);
        paper_feedback(p, op, &g.k_y, &g.k_b)
    };
    let outcome = certify(p, &c.rope, &c.mass, &feedback, &structure(c), &c.robust, c.certificate_margin);
    match outcome {
        Outcome::Failed(f) => {
            let advice = match nominal_failure(c, &feedback, &structure(c)) {
                Some(nominal) => {
                    period_advice(c, &nominal, schedule.sampled, "larger bryson_* maxima, a smaller alpha_0")
                }
                None => format!(
                    "the loops without load-data errors hold, so the load-data errors are the cause: lower the feedback weights (larger bryson_* maxima), alpha_0, or the load-data errors robust_m_L = {}, robust_l_R0 = {}",
                    c.robust.mass, c.robust.rope
                ),
            };
            Err(format!(
                "stability certificate failed (design = {name}): {} is not left of -certificate_margin = -{} rad/s, checking {}; {advice}",
                f.describe(),
                c.certificate_margin,
                robustness_text(c),
            ))
        }
        ok => {
            log_certified(c, log, &name, &ok);
            let worst = certify_friction(c, &feedback)
                .map_err(|e| format!("stability certificate failed (design = {name}): {e}"))?;
            log_friction(c, log, &name, &worst);
            Ok(())
        }
    }
}

/// The coupled design over the table and its whole-loop certificate, designed as
/// `feedback_design` says: in continuous time, for the plant sampled at T_s, or the first
/// where the continuous one is refused ([`auto`]).
pub fn design_coupled(c: &Config, log: DesignLog) -> Result<CoupledSchedule, String> {
    auto(c, log, |sampled, log| match design_coupled_for(c, log, sampled) {
        // Measured (design::dare's period tests, docs/validation.md): beyond the continuous design's reach
        // the sampled design's loop at rest hunts with the phi_L integrator (its gain
        // against the stiffness the period leaves), and holds without it. With `auto` the
        // integrator is then left out (its gains zero, the loop certified without it), and
        // the log says so.
        Err(refused) if sampled.is_some() && c.feedback_design == FeedbackDesign::Auto && c.coupled.integral_action => {
            let plain = Config { coupled: CoupledTuning { integral_action: false, ..c.coupled }, ..c.clone() };
            let schedule = design_coupled_for(&plain, log, sampled)
                .map_err(|e| format!("{refused}; without the error integrators it is refused too: {e}"))?;
            if let Some(log) = log {
                log(&format!(
                    "feedback_design = auto: at T_s = {} s the design for the sampled plant runs without the error integrators (integral_action), whose loop is refused: {refused}",
                    c.period
                ));
            }
            Ok(schedule)
        }
        designed => designed,
    })
}

/// What a refusal says where the nominal loop fails: the period, not the load data.
const NOMINAL_FAILURE: &str = "the nominal loop (the plant equal to the controller's model) fails";

/// `feedback_design`: `design(None, log)` designs in continuous time, `design(Some(T_s),
/// log)` for the sampled plant. With `auto` the continuous design is tried first and its
/// messages are logged only if it is taken; where its nominal loop fails (the period is
/// what refuses it) the discrete one is taken and the log says why; where both are
/// refused, the continuous refusal with the discrete one's. A refusal for another cause
/// (the load-data errors, the rest loop, the weights) stands as it is.
pub fn auto<T>(
    c: &Config,
    log: DesignLog,
    design: impl Fn(Option<f64>, DesignLog) -> Result<T, String>,
) -> Result<T, String> {
    match c.feedback_design {
        FeedbackDesign::Continuous => design(None, log),
        FeedbackDesign::Discrete => design(Some(c.period), log),
        FeedbackDesign::Auto => {
            let messages = std::cell::RefCell::new(Vec::<String>::new());
            let record = |m: &str| messages.borrow_mut().push(m.to_string());
            let replay = |messages: &std::cell::RefCell<Vec<String>>| {
                if let Some(log) = log {
                    messages.borrow_mut().drain(..).for_each(|m| log(&m));
                }
            };
            match design(None, Some(&record)) {
                Ok(t) => {
                    replay(&messages);
                    Ok(t)
                }
                // Refused for another reason than the period (load-data errors, the rest
                // loop, the weights): the refusal as it is.
                Err(continuous) if !continuous.contains(NOMINAL_FAILURE) => Err(continuous),
                Err(continuous) => {
                    messages.borrow_mut().clear();
                    match design(Some(c.period), Some(&record)) {
                        Ok(t) => {
                            if let Some(log) = log {
                                log(&format!(
                                    "feedback_design = auto: the continuous design is refused at T_s = {} s ({continuous}); the feedback is designed for the plant sampled at T_s instead",
                                    c.period
                                ));
                            }
                            replay(&messages);
                            Ok(t)
                        }
                        Err(discrete) => Err(format!(
                            "{continuous}; designed for the plant sampled at T_s (feedback_design = auto tried it) it is refused too: {discrete}"
                        )),
                    }
                }
            }
        }
    }
}

/// The name of a design in the log: with the sampled plant's design, the period.
pub(crate) fn design_name(name: &str, sampled: Option<f64>) -> String {
    match sampled {
        None => name.to_string(),
        Some(period) => format!("{name}, designed for the plant sampled at T_s = {period} s"),
    }
}

/// [`design_coupled`] designed in continuous time (`sampled` None) or for the plant sampled
/// at `sampled`.
pub fn design_coupled_for(c: &Config, log: DesignLog, sampled: Option<f64>) -> Result<CoupledSchedule, String> {
    let name = design_name("coupled", sampled);
    let p = &c.model;
    let t = &c.coupled;
    let integral_weights = match t.integrators() {
        [true, _] => format!("bryson_int_y_L = {} m.s, bryson_int_phi_L = {} rad.s", t.integral[0], t.integral[1]),
        [false, true] => format!("bryson_int_phi_L = {} rad.s", t.integral[1]),
        [false, false] => String::new(),
    };
    let weights = match t.integrators() {
        [true, _] => "bryson_c_*, alpha_c, bryson_int_y_L, bryson_int_phi_L",
        [false, true] => "bryson_c_*, alpha_c, bryson_int_phi_L",
        [false, false] => "bryson_c_*, alpha_c",
    };
    let schedule = CoupledSchedule::design_for(p, c.rope, c.mass, t, sampled).map_err(|e| {
        let pole = e.failure.pole;
        let pole = if pole.re.is_nan() {
            String::new()
        } else {
            format!("; the Hamiltonian's eigenvalue nearest the imaginary axis (the pole) is {:.4}{:+.4}i rad/s", pole.re, pole.im)
        };
        format!(
            "design = {name}: the full-model LQR (weights {weights}) cannot be solved at m_L = {} kg, l_R0 = {} m: {}{pole}",
            e.op.m_L, e.op.l_R0, e.failure.why
        )
    })?;
    let s = structure(c);
    let feedback = |op: &OperatingPoint| {
        let g = schedule.gains(op);
        FullFeedback { k: g.k, k_i: g.k_i }
    };
    // With `sliding_gains` the sliding table first, so that the stiff table's certificate and
    // the three regimes' share their points' probed observers and sampled plants; the
    // outcomes are judged in the order of the checks (a refusal of the sliding table after
    // the stiff table's checks).
    let with_sliding = c.sliding.as_ref().map(|sliding| sliding_table(c, schedule.clone(), sliding));
    let (outcome, regimes) = match &with_sliding {
        Some(Ok(both)) => {
            let [f0, f1, f2] = REGIMES.map(|(_, shares)| move |op: &OperatingPoint| regime(both, op, shares));
            let feedbacks: [Feedback; 4] = [&feedback, &f0, &f1, &f2];
            let [stiff, o0, o1, o2] = certify_each(p, &c.rope, &c.mass, feedbacks, &s, &c.robust, c.certificate_margin);
            (stiff, Some([o0, o1, o2]))
        }
        _ => (certify(p, &c.rope, &c.mass, &feedback, &s, &c.robust, c.certificate_margin), None),
    };
    match outcome {
        Outcome::Failed(f) => {
            // Which weights to blame: without the integrators, does this loop hold?
            let blame_integral = t.integral_action && {
                let plain = CoupledTuning { integral_action: false, ..*t };
                lqr_for(p, &f.controller, &plain, sampled).is_ok_and(|g| {
                    let fb = FullFeedback { k: g.k, k_i: Matrix2::zeros() };
                    let s = LoopStructure { integral: [false; 2], ..s };
                    closed_loop(p, &f.controller, &f.plant, &fb, &s)
                        .is_some_and(|phi| worst_pole(&phi, s.period).re < -c.certificate_margin)
                })
            };
            let advice = if blame_integral {
                format!(
                    "the integral weights {integral_weights} are too stiff (the loop without integrators holds here): raise them"
                )
            } else if let Some(nominal) = nominal_failure(c, &feedback, &s) {
                period_advice(
                    c,
                    &nominal,
                    sampled,
                    "larger bryson_c_* maxima of y_L, phi_L and phi_R, a smaller alpha_c",
                )
            } else {
                "the loops without load-data errors hold, so the load-data errors are the cause: the coupled weights are too stiff for these load-data errors: raise the bryson_c_* maxima of y_L, phi_L and phi_R, or lower robust_m_L / robust_l_R0".to_string()
            };
            Err(format!(
                "stability certificate failed (design = {name}{}): {} is not left of -certificate_margin = -{} rad/s, checking {}; {advice}",
                match t.integrators() {
                    [true, _] => ", integral_action",
                    [false, true] => ", integral_action on phi_L (integral_y_L = false)",
                    [false, false] => "",
                },
                f.describe(),
                c.certificate_margin,
                robustness_text(c),
            ))
        }
        ok => {
            log_certified(c, log, &name, &ok);
            let worst = certify_friction(c, &feedback)
                .map_err(|e| format!("stability certificate failed (design = {name}): {e}"))?;
            log_friction(c, log, &name, &worst);
            match (with_sliding, regimes) {
                (Some(Ok(both)), Some(outcomes)) => check_sliding(c, both, outcomes, log),
                (Some(Err(refused)), _) => Err(refused),
                _ => Ok(schedule),
            }
        }
    }
}

/// `sliding_gains`: the sliding table, and the loops of every regime the blend joins —
/// each drive's row from the stiff table (creeping) or the sliding one (sliding). With both
/// rows sliding, and with one of each, the whole-loop certificate (σ = 0, the 3 × 3 plants);
/// with one drive creeping and the other sliding, the rest-loop check for the creeping one
/// (its creep slope at 1 × and `certificate_friction` × the model's, in plant and observers;
/// the sliding drive's friction has no slope). The blends in between are not checked.
pub fn certify_sliding(
    c: &Config,
    schedule: CoupledSchedule,
    sliding: &Sliding,
    log: DesignLog,
) -> Result<CoupledSchedule, String> {
    let schedule = sliding_table(c, schedule, sliding)?;
    let table = &schedule;
    let [both, trolley, carriage] = REGIMES.map(|(_, shares)| move |op: &OperatingPoint| regime(table, op, shares));
    let s = structure(c);
    let outcomes =
        certify_each(&c.model, &c.rope, &c.mass, [&both, &trolley, &carriage], &s, &c.robust, c.certificate_margin);
    check_sliding(c, schedule, outcomes, log)
}

/// The regimes of the blend the whole-loop certificate checks: the sliding table's share of
/// each drive's row.
pub(super) const REGIMES: [(&str, [f64; 2]); 3] =
    [("both drives sliding", [1.0, 1.0]), ("the trolley sliding", [1.0, 0.0]), ("the carriage sliding", [0.0, 1.0])];

/// The feedback of one regime of the blend at `op`.
pub(super) fn regime(schedule: &CoupledSchedule, op: &OperatingPoint, shares: [f64; 2]) -> FullFeedback {
    let stiff = schedule.gains(op);
    let soft = schedule.sliding_gains(op).expect("designed with the sliding table");
    let g = Sliding::blend(&stiff, &soft, shares);
    FullFeedback { k: g.k, k_i: g.k_i }
}

/// The sliding table beside the stiff one, or the refusal that names its weights.
fn sliding_table(c: &Config, schedule: CoupledSchedule, sliding: &Sliding) -> Result<CoupledSchedule, String> {
    schedule.with_sliding(&c.model, &c.coupled, sliding).map_err(|e| {
        format!(
            "sliding_gains: the sliding table's LQR (bryson_s_F_MT = {}, bryson_s_F_MC = {} N) cannot be solved at m_L = {} kg, l_R0 = {} m: {}",
            sliding.force[0], sliding.force[1], e.op.m_L, e.op.l_R0, e.failure.why
        )
    })
}

/// The regimes' whole-loop outcomes (in the order of [`REGIMES`]) judged, then the rest
/// loops with one drive creeping.
fn check_sliding(
    c: &Config,
    schedule: CoupledSchedule,
    outcomes: [Outcome; 3],
    log: DesignLog,
) -> Result<CoupledSchedule, String> {
    let rows = |op: &OperatingPoint, shares: [f64; 2]| regime(&schedule, op, shares);
    let s = structure(c);
    let mut worst: Option<(Finding, &str)> = None;
    for ((name, _), outcome) in REGIMES.into_iter().zip(outcomes) {
        match outcome {
            Outcome::Failed(f) => {
                return Err(format!(
                    "stability certificate failed (sliding_gains, {name}): {} is not left of -certificate_margin = -{} rad/s, checking {}; soften less (raise bryson_s_F_MT, bryson_s_F_MC towards bryson_c_F_MT, bryson_c_F_MC)",
                    f.describe(),
                    c.certificate_margin,
                    robustness_text(c)
                ))
            }
            Outcome::Certified { worst: w, .. } => {
                if worst.is_none_or(|(f, _)| w.pole.re > f.pole.re) {
                    worst = Some((w, name));
                }
            }
        }
    }
    let factor = c.certificate_friction;
    if factor > 0.0 {
        let creep = c.creep_slopes();
        let aware = c.friction_aware_observer;
        let points = points(&c.rope, &c.mass);
        // (shares, creeping drive): the other drive slides.
        let cases = [([0.0, 1.0], 0usize), ([1.0, 0.0], 1usize)];
        let poles = parallel::map(&points, |(op, _)| {
            cases.map(|(shares, creeping)| {
                let fb = rows(op, shares);
                [1.0, factor].map(|k| {
                    let mut plant_slope = [0.0; 2];
                    plant_slope[creeping] = k * creep[creeping];
                    let mut model_slope = [0.0; 2];
                    if aware {
                        model_slope[creeping] = creep[creeping];
                    }
                    let ls = LoopStructure { plant_slope, model_slope, ..s };
                    let probed = probe(&c.model, op, &ls);
                    checked_pole(&c.model, probed.as_ref(), op, &fb, &ls, &mut Vec::new())
                })
            })
        });
        for ((op, interpolated), poles) in points.into_iter().zip(poles) {
            for ((_, creeping), poles) in cases.into_iter().zip(poles) {
                for (k, pole) in [1.0, factor].into_iter().zip(poles) {
                    if pole.re.is_nan() || pole.re >= -c.certificate_margin {
                        let finding = Finding { controller: op, plant: op, interpolated, pole };
                        return Err(format!(
                            "stability certificate failed (sliding_gains): the loop at rest hunts with the {} creeping ({} x the model's creep slope) and the {} sliding: {} is not left of -certificate_margin = -{} rad/s; soften less (raise bryson_s_F_MT, bryson_s_F_MC) or lower certificate_friction",
                            ["trolley", "carriage"][creeping],
                            k,
                            ["carriage", "trolley"][creeping],
                            finding.describe(),
                            c.certificate_margin
                        ));
                    }
                }
            }
        }
    }
    if let (Some(log), Some((w, name))) = (log, worst) {
        log(&format!(
            "sliding_gains: the sliding table certified in every regime of the blend: worst with {name} at {}",
            w.describe()
        ));
    }
    Ok(schedule)
}
