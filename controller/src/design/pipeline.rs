//! The initialisation's design, from a configuration to a certified gain schedule:
//! [`Design::reusing`] checks the velocity estimator, then designs and certifies either the
//! coupled table ([`crate::design::certificate::design_coupled`]) or the paper's per-axis
//! tables ([`GainSchedule::design`], their continuous check and whole-loop certificate).
//! The designs alive in the process, and the last few computed, are kept by their
//! parameters, so that instances with the same parameters share one.

use std::sync::{Arc, Mutex, Weak};

use crate::config::{Config, Log, Scheme};
use crate::design::certificate;
use crate::design::schedule::{GainSchedule, ScheduleError};
use crate::estimation::velocity_estimator as estimator;

/// A certified gain schedule and the exact parameter values it was computed from.
#[derive(Debug)]
pub struct Design {
    key: DesignKey,
    schedule: Arc<GainSchedule>,
    /// The logDesign messages of the design, replayed when another instance reuses it.
    messages: Vec<String>,
}

/// The designs alive in this process (held by an instance, a snapshot or [`KEPT`]), so that
/// a master creating instance after instance with the same parameters pays for the design
/// and its certificates once (a design is a pure function of its key, so a reused one is
/// bit-identical). Weak: a design lives as long as something uses it, and the list is
/// emptied (its buffer freed) when the last one goes.
static RECENT_DESIGNS: Mutex<Vec<Weak<Design>>> = Mutex::new(Vec::new());

const RECENT_DESIGNS_KEPT: usize = 4;

/// The designs computed or reused last, held beyond their instances' lives: a master that
/// frees an instance before it creates the next one with the same parameters (fmpy's
/// simulate, a sweep's repeated points) reuses the design and its certificates instead of
/// computing them again. Emptied when the library is unloaded or the process ends
/// ([`fmu::unload`]), so that no block outlives the library; on a platform without that
/// hook nothing is kept here and only the instances' own designs are shared.
static KEPT: Mutex<Vec<Arc<Design>>> = Mutex::new(Vec::new());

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

/// Holds `design` as the most recent of [`KEPT`].
fn keep(design: &Arc<Design>) {
    if !fmu::unload::at_unload(forget_recent_designs) {
        return;
    }
    // Dropped after the lock is released.
    let mut gone = Vec::new();
    if let Ok(mut kept) = KEPT.lock() {
        if let Some(i) = kept.iter().position(|d| Arc::ptr_eq(d, design)) {
            gone.push(kept.remove(i));
        } else if kept.len() == RECENT_DESIGNS_KEPT {
            gone.push(kept.remove(0));
        }
        kept.push(design.clone());
    }
    drop(gone);
}

/// Empties the process's recent designs (their buffers freed), so that the next design is
/// computed from scratch: when the library is unloaded, and for the tests and the set-up
/// benchmark.
pub fn forget_recent_designs() {
    #[cfg(test)]
    let _serial = tests::FORGETTING.lock();
    let kept = KEPT.lock().map(|mut k| std::mem::take(&mut *k)).unwrap_or_default();
    // Each design's drop takes the weak list's lock.
    drop(kept);
    if let Ok(mut r) = RECENT_DESIGNS.lock() {
        *r = Vec::new();
    }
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
    .chain([c.feedback_design as i32 as f64])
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
        let kept = KEPT.lock().ok().and_then(|k| k.iter().find(|d| d.key == key).cloned());
        let recent = kept.or_else(|| {
            let alive: Vec<Weak<Design>> = RECENT_DESIGNS.lock().map(|r| r.clone()).unwrap_or_default();
            alive.iter().filter_map(Weak::upgrade).find(|d| d.key == key)
        });
        if let Some(d) = recent {
            if let Some(log) = log {
                d.messages.iter().for_each(|m| log.design(m));
            }
            keep(&d);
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
        keep(&design);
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
            Scheme::Coupled => {
                Some(certificate::design_coupled(config, Some(&design_log)).map_err(ScheduleError::Refused)?)
            }
            Scheme::Paper => None,
        };
        let mut schedule = GainSchedule::design(&config.model, config.rope, config.mass, &config.y, &config.b)?;
        if coupled.is_some() {
            schedule.coupled = coupled;
            return Ok(schedule);
        }
        // The paper's tables: their design errors and the continuous check keep their own
        // kinds; with `auto` a refusal of any kind lets the sampled design try.
        // The refusals of the designs tried, in order.
        let errors = std::cell::RefCell::new(Vec::new());
        let paper = |sampled: Option<f64>, log: certificate::DesignLog| {
            let designed = match sampled {
                None => Self::paper_continuous(config, schedule.clone(), log),
                Some(_) => Self::paper_sampled(config, sampled, log),
            };
            designed.map_err(|e| {
                let text = e.to_string();
                errors.borrow_mut().push(e);
                text
            })
        };
        match certificate::auto(config, Some(&design_log), paper) {
            Ok(schedule) => Ok(schedule),
            // One design tried: its own error; two (auto): both refusals in one message.
            Err(text) => {
                let mut errors = errors.into_inner();
                match errors.len() {
                    1 => Err(errors.remove(0)),
                    _ => Err(ScheduleError::Refused(text)),
                }
            }
        }
    }

    /// The paper's tables designed in continuous time, their continuous full-model check and
    /// the whole-loop certificate.
    fn paper_continuous(
        config: &Config,
        schedule: GainSchedule,
        log: certificate::DesignLog,
    ) -> Result<GainSchedule, ScheduleError> {
        let worst = schedule.certify(&config.model, config.certificate_margin)?;
        certificate::certify_paper(config, &schedule, log).map_err(ScheduleError::Refused)?;
        if let Some(log) = log {
            log(&format!(
                "gain schedule certified on {}x{} points and cell centres: rightmost full closed-loop pole {:.3}{:+.3}i rad/s",
                config.rope.points, config.mass.points, worst.re, worst.im
            ));
        }
        Ok(schedule)
    }

    /// The paper's tables designed for the axis models sampled at T_s and the whole-loop
    /// certificate (the continuous check does not apply: the sampled loop is what runs).
    fn paper_sampled(
        config: &Config,
        sampled: Option<f64>,
        log: certificate::DesignLog,
    ) -> Result<GainSchedule, ScheduleError> {
        let schedule =
            GainSchedule::design_for(&config.model, config.rope, config.mass, &config.y, &config.b, sampled)?;
        certificate::certify_paper(config, &schedule, log).map_err(ScheduleError::Refused)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::variables::*;

    /// Held by a test that a forgetting of the recent designs (by another test) would upset.
    pub(super) static FORGETTING: Mutex<()> = Mutex::new(());

    fn designs() -> usize {
        DESIGNS.with(|n| n.get())
    }

    #[test]
    fn a_design_outlives_its_instances_until_it_is_forgotten() {
        let mut v = fmu::Values::from_start(VARIABLES);
        // A weight no other test uses, so that no design of it is in the process's cache.
        v.set_real(BRYSON_F_MT, 2998.75);
        let c = Config::from_values(&v).unwrap();
        let op = crate::model::OperatingPoint { l_R0: 4.85, m_L: 930.0 };
        let (first_gains, second_gains) = {
            let _serial = FORGETTING.lock();
            let before = designs();
            let first = Design::reusing(&c, None, None).unwrap();
            let gains = first.schedule().coupled.as_ref().unwrap().gains(&op);
            drop(first);
            // The instance that held it is gone; the next one with the same parameters
            // reuses it where the library can free it at unload.
            let second = Design::reusing(&c, None, None).unwrap();
            let reused = usize::from(!fmu::unload::SUPPORTED);
            assert_eq!(designs(), before + 1 + reused);
            (gains, second.schedule().coupled.as_ref().unwrap().gains(&op))
        };
        assert_eq!(first_gains, second_gains);
        forget_recent_designs();
        let before = designs();
        let fresh = Design::reusing(&c, None, None).unwrap();
        assert_eq!(designs(), before + 1);
        assert_eq!(fresh.schedule().coupled.as_ref().unwrap().gains(&op), first_gains);
    }
}
