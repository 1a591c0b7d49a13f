//! The initialisation's design, from a configuration to a certified gain schedule:
//! [`Design::reusing`] checks the velocity estimator, then designs and certifies either the
//! coupled table ([`crate::design::certificate::design_coupled`]) or the paper's per-axis
//! tables ([`GainSchedule::design`], their continuous check and whole-loop certificate).
//! The designs alive in the process are kept by their parameters, so that instances with
//! the same parameters share one.

use std::sync::Arc;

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

/// Empties the process's recent designs, so that the next design is computed from scratch
/// (the tests and the set-up benchmark).
pub fn forget_recent_designs() {
    if let Ok(mut r) = RECENT_DESIGNS.lock() {
        r.clear();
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
