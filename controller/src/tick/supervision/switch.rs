//! Velocities that are differenced counts ([`Fault::Differenced`]): a master that sends
//! Δq/T_s of 0.1 mm / 0.01° counts as measured velocities feeds the velocity gains a
//! count per period (0.1 m/s) of noise, and the torques chatter. On that fault the law
//! switches to the Kalman filter on the encoders (what `velocity_source = estimated` runs,
//! [`crate::estimation::velocity_estimator`]) for all four velocities until `fault_reset`,
//! and the safe stop brings the load to rest on its estimate, with the stiff gain table
//! alone (`sliding_gains` blends its softer table in by the measured drive speeds, and on
//! the filter's lagging velocities that leaves the stop's swing barely damped: measured on
//! fault-differenced-velocities, y_L max 9.4 mm and 18 s to rest with it, 4 mm without).
//!
//! Bumpless: the filter starts at the tick of the switch from the trusted positions and
//! the filtered differenced velocities (the velocities the law's last ticks ran on, without
//! their count noise), with no disturbance; its input, the force of the last period, is kept
//! up to date at every tick whatever the velocity source. Whether the law runs on the
//! filter follows from the fault codes alone, so an FMU state needs nothing more.

use crate::config::{Config, Log, Measurement, VelocitySource};
use crate::estimation::velocity_estimator::VelocityEstimator;
use crate::tick::supervision::{Fault, SupervisionState};

/// The law runs on the Kalman filter's velocities: configured so, or switched to it because
/// the velocity inputs are differenced counts.
pub fn velocities_estimated(cfg: &Config, s: &SupervisionState) -> bool {
    cfg.velocity_source == VelocitySource::Estimated || switched(cfg, s)
}

/// The velocity inputs were found to be differenced counts: the law no longer reads them.
pub fn switched(cfg: &Config, s: &SupervisionState) -> bool {
    cfg.velocity_source == VelocitySource::Measured
        && cfg.supervision.enabled
        && s.faults[4..8].contains(&Fault::Differenced)
}

/// At the tick the switch happens (`before`: whether it had happened at the last tick):
/// starts the filter from the trusted measurement `m` and the filtered differenced
/// velocities, and says so once.
pub fn start_filter(
    cfg: &Config,
    s: &SupervisionState,
    before: bool,
    filter: &mut VelocityEstimator,
    m: &Measurement,
    t: f64,
    log: Option<&dyn Log>,
) {
    if before || !switched(cfg, s) {
        return;
    }
    let input = filter.input;
    filter.reset(&m.q);
    filter.state[4..8].copy_from_slice(&s.differenced);
    filter.input = input;
    if let Some(log) = log {
        crate::tick::envelope::run::warn(
            log,
            format_args!(
                "supervision: at t = {t} s the velocity inputs are differenced counts: the law switches to the Kalman filter on the encoders (as velocity_source = estimated) from v_T = {:.4} m/s, omega_R = {:.4} rad/s, v_C = {:.4} m/s, omega_L = {:.4} rad/s until fault_reset",
                s.differenced[0], s.differenced[1], s.differenced[2], s.differenced[3]
            ),
        );
    }
}
