//! The controller as a plain C library for a PLC runtime (feature `c-api`), beside the FMI
//! interface: create from a configuration struct, set targets, one call per controller
//! period, reset, destroy. Errors are return codes with a message; no call panics across
//! the boundary, and `crane_controller_step` neither allocates nor locks.
//!
//! The configuration fields carry the FMU's parameter names; defaults and ranges come from
//! the same variable table as the FMU's.
#![allow(non_snake_case)]

use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use fmu::{BooleanRef, EnumerationRef, IntegerRef, RealRef, Values};

use crate::config::{Config, Measurement};
use crate::interfaces::variables::{self as vars, VARIABLES};
use crate::tick::law::Controller;
use crate::tick::sampler::Sampler;

/// Return codes.
pub const CRANE_CONTROLLER_OK: i32 = 0;
/// A NULL handle or pointer argument.
pub const CRANE_CONTROLLER_NULL_ARGUMENT: i32 = 1;
/// A configuration value outside its range, inconsistent values, or a tuning refused by
/// the stability certificate.
pub const CRANE_CONTROLLER_BAD_CONFIGURATION: i32 = 2;
/// A measurement or target that is NaN, infinite or outside its range.
pub const CRANE_CONTROLLER_BAD_INPUT: i32 = 3;
/// An internal error (a caught panic); the handle should be destroyed.
pub const CRANE_CONTROLLER_INTERNAL_ERROR: i32 = 4;

/// Every parameter of the controller, by the FMU's variable names and in its units.
/// Fill it with `crane_controller_config_default`, then change what differs.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CraneControllerConfig {
    pub m_T: f64,
    pub J_MT: f64,
    pub k_GT: f64,
    pub J_MC: f64,
    pub k_GC: f64,
    pub J_Lx: f64,
    pub s_L: f64,
    pub d_T: f64,
    pub d_C: f64,
    pub g: f64,
    pub F_coulomb_T: f64,
    pub F_static_T: f64,
    pub v_stribeck_T: f64,
    pub F_coulomb_C: f64,
    pub F_static_C: f64,
    pub v_stribeck_C: f64,
    pub v_friction_reg: f64,
    /// 0 none, 1 decentralised, 2 central.
    pub feedforward: i32,
    pub friction_feedforward: bool,
    pub observer: bool,
    pub friction_aware_observer: bool,
    pub exact_static_feedforward: bool,
    pub load_moment_observer: bool,
    pub alpha_y: f64,
    pub alpha_b: f64,
    pub alpha_0: f64,
    pub bryson_y_T: f64,
    pub bryson_y_L: f64,
    pub bryson_v_T: f64,
    pub bryson_v_L: f64,
    pub bryson_F_MT: f64,
    pub bryson_b_C: f64,
    pub bryson_phi_L: f64,
    pub bryson_v_C: f64,
    pub bryson_omega_L: f64,
    pub bryson_F_MC: f64,
    pub m_L_min: f64,
    pub m_L_max: f64,
    pub m_L_points: i32,
    pub l_R0_min: f64,
    pub l_R0_max: f64,
    pub l_R0_points: i32,
    pub certificate_margin: f64,
    pub tau_MT_max: f64,
    pub tau_MC_max: f64,
    pub T_s: f64,
    pub transition_time_y: f64,
    pub transition_time_phi: f64,
    pub v_max_y: f64,
    pub a_max_y: f64,
    pub omega_max_phi: f64,
    pub domega_max_phi: f64,
    /// 0 paper (per-axis LQR), 1 coupled (one LQR on the full model).
    pub design: i32,
    /// Coupled design only: integrators on the y_L and phi_L errors.
    pub integral_action: bool,
    /// With integral action: also the y_L error's integrator (false: phi_L alone).
    pub integral_y_L: bool,
    pub alpha_c: f64,
    pub bryson_c_y_L: f64,
    pub bryson_c_phi_L: f64,
    pub bryson_c_phi_R: f64,
    pub bryson_c_b_C: f64,
    pub bryson_c_v_T: f64,
    pub bryson_c_omega_R: f64,
    pub bryson_c_v_C: f64,
    pub bryson_c_omega_L: f64,
    pub bryson_c_F_MT: f64,
    pub bryson_c_F_MC: f64,
    pub bryson_int_y_L: f64,
    pub bryson_int_phi_L: f64,
    /// Relative load-data errors the stability certificate covers.
    pub robust_m_L: f64,
    pub robust_l_R0: f64,
    /// Time constant of the positions between encoder counts (0: the counts).
    pub encoder_filter_time: f64,
    /// The rest-loop friction check of the certificate (multiple of the model's friction; 0: off).
    pub certificate_friction: f64,
    /// Initial targets (with bumpless_start the references start at the measured load and
    /// the first step plans a transition to them; else they start at rest there).
    pub y_L_target: f64,
    pub phi_L_target: f64,
    /// 0 measured (the velocity fields of the measurements), 1 estimated (a Kalman filter on
    /// the position and angle fields alone; the velocity fields are ignored).
    pub velocity_source: i32,
    pub estimator_position_noise: f64,
    pub estimator_angle_noise: f64,
    pub estimator_force_noise: f64,
    pub estimator_disturbance_drift: f64,
    pub estimator_moment_drift: f64,
    pub estimator_rope_moment_drift: f64,
    /// Operating envelope: feasible targets, transitions planned within the drives, recovery.
    pub envelope: bool,
    /// The references start at rest at the measured load pose.
    pub bumpless_start: bool,
    /// The controller's idea of the trolley travel and carriage stroke (the end stops).
    pub y_T_min: f64,
    pub y_T_max: f64,
    pub b_C_min: f64,
    pub b_C_max: f64,
    pub travel_margin: f64,
    pub stroke_margin: f64,
    pub holding_share: f64,
    pub transition_share: f64,
    pub recovery_saturation_time: f64,
    pub recovery_error_y_L: f64,
    pub recovery_error_phi_L: f64,
    /// A start or recovery carries the load's measured swing (its pendulum mode).
    pub catch_swing: bool,
    /// Friction-regime gains (coupled design): a softer table for a sliding drive, blended in
    /// by tanh²(speed / sliding_velocity) (m/s), with these feedback force maxima (N).
    pub sliding_gains: bool,
    pub bryson_s_F_MT: f64,
    pub bryson_s_F_MC: f64,
    pub sliding_velocity: f64,
    /// The time constant (s) of a sliding share's decay once the drive slows down.
    pub sliding_hold_time: f64,
    /// The speed scale (m/s) of the blend while the references are at rest.
    pub sliding_rest_velocity: f64,
    /// The sliding table's y_L weight (m).
    pub bryson_s_y_L: f64,
    /// Above this load mass (kg) the sliding table's carriage force maximum falls as
    /// (bryson_s_heavy_mass / m_L)^bryson_s_heavy_exponent.
    pub bryson_s_heavy_mass: f64,
    pub bryson_s_heavy_exponent: f64,
    /// The encoders' counts (m on y_T and b_C, rad on phi_R and phi_L; 0: exact): the
    /// positions between counts stay within half a count of the reading.
    pub encoder_resolution_position: f64,
    pub encoder_resolution_angle: f64,
    /// The hoist axis (false: the rope length is fixed; `crane_controller_set_hoist` and
    /// `crane_controller_hoist_outputs` then change and report nothing).
    pub hoist: bool,
    /// The hoist drive (at the motor and at the rope) and the empty hook's mass.
    pub J_MH: f64,
    pub k_GH: f64,
    pub d_H: f64,
    pub F_coulomb_H: f64,
    pub F_static_H: f64,
    pub v_stribeck_H: f64,
    pub m_hook: f64,
    pub tau_MH_max: f64,
    /// The hoist's rope range (m), its speed and acceleration limits, shortest transition
    /// and feedback bandwidth.
    pub l_R_min: f64,
    pub l_R_max: f64,
    pub v_max_hoist: f64,
    pub a_max_hoist: f64,
    pub transition_time_hoist: f64,
    pub omega_hoist: f64,
    /// certificate_friction of the hoist's gain table.
    pub hoist_certificate_friction: f64,
    /// The gain table's points when hoisting.
    pub hoist_m_L_points: i32,
    pub hoist_l_R_points: i32,
    /// Plausibility checks of the measurements and the safe stop on a fault (see the
    /// FMU's documentation of each threshold; `crane_controller_faults` reports).
    pub supervision: bool,
    pub fault_speed_max: f64,
    pub fault_angular_speed_max: f64,
    pub fault_acceleration_max: f64,
    pub fault_angular_acceleration_max: f64,
    pub fault_freeze_position: f64,
    pub fault_freeze_angle: f64,
    pub fault_range_margin: f64,
    pub fault_angle_max: f64,
    pub fault_mass_jump: f64,
    pub fault_velocity_filter_time: f64,
    pub fault_consistency_velocity: f64,
    pub fault_consistency_angular_velocity: f64,
    pub safe_stop_time: f64,
    pub fault_ramp_time: f64,
    /// Standstill: at rest the holding brakes take over (outputs brake_T, brake_C), with
    /// these tolerances (m, rad), times (s) and slip detection (m).
    pub standstill_enabled: bool,
    pub standstill_time: f64,
    pub standstill_position_tolerance: f64,
    pub standstill_close_tolerance: f64,
    pub standstill_angle_tolerance: f64,
    pub standstill_sway_tolerance: f64,
    pub standstill_release_sway: f64,
    pub brake_slip_tolerance: f64,
    pub standstill_ramp_time: f64,
    pub brake_close_time: f64,
    pub brake_open_time: f64,
    /// How the feedback is made for the period: 0 continuous (designed in continuous time,
    /// then sampled), 1 discrete (for the plant sampled at T_s), 2 auto (continuous where its
    /// sampled loop is certified, else discrete).
    pub feedback_design: i32,
    /// Hoisting: the y/b feedforward along the planned rope length (false: the constant-rope
    /// one at the measured length).
    pub varying_rope_feedforward: bool,
    /// transition_share while hoisting (in place of transition_share).
    pub hoist_transition_share: f64,
    /// Standstill on estimated velocities: the largest estimated swing of the rope at the
    /// load (m) the brakes close on (0: not checked).
    pub standstill_swing_tolerance: f64,
}

/// Which values of a `CraneControllerMeasurements` the caller vouches for: false says the
/// value is stale or missing (a fieldbus timeout, a sensor the drive reports as failed).
/// The controller then treats it as a fault of that measurement (code 1) and stops safely;
/// the value itself is not read (it may be NaN).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CraneControllerValidity {
    pub measured: [bool; 8],
    pub m_L: bool,
}

/// The supervision's state: a fault code per measurement (in the order of
/// `CraneControllerValidity`: 0 none, 1 missing, 2 out of range, 3 jump, 4 frozen,
/// 5 inconsistent with its position, 6 differenced), the safe stop and the holding ramp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CraneControllerFaults {
    pub measured: [i32; 8],
    pub m_L: i32,
    pub safe_stop: bool,
    pub holding: bool,
}

/// The hoist's share of one period's results (`crane_controller_hoist_outputs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CraneControllerHoistOutputs {
    /// Hoist motor torque (N.m, positive lifts), saturated at ±tau_MH_max.
    pub tau_MH: f64,
    /// Reference rope length (m).
    pub l_R_ref: f64,
    pub saturated_H: bool,
    /// The measured operating point lies outside the gain table: moves are refused.
    pub outside_table: bool,
}

/// The measured state and the scheduling inputs of one period: the measurements in the
/// order of `crane_interface::MEASUREMENTS`, then the load mass and the rope length. C sees
/// the measurements as named fields of the same layout: the header declares the struct from
/// its `CRANE_MEASUREMENTS` list ([`c_measurements`], in controller/cbindgen.toml).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CraneControllerMeasurements {
    pub measured: [f64; 8],
    pub m_L: f64,
    pub l_R0: f64,
}

/// What one period decided.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CraneControllerOutputs {
    pub tau_MT: f64,
    pub tau_MC: f64,
    pub y_L_ref: f64,
    pub phi_L_ref: f64,
    pub F_FT_hat: f64,
    pub F_FC_hat: f64,
    pub saturated_T: bool,
    pub saturated_C: bool,
    pub schedule_clamped: bool,
    /// A target is beyond the envelope and was clamped.
    pub target_limited: bool,
    /// The references were re-planned from the measured state; that transition runs.
    pub recovering: bool,
    /// This step logged a warning: `crane_controller_last_warning` has its text.
    pub warning: bool,
    /// Durations of the last planned y_L and phi_L transitions (s).
    pub planned_duration_y: f64,
    pub planned_duration_phi: f64,
    /// Holding brake commands (true: close; standstill_enabled).
    pub brake_T: bool,
    pub brake_C: bool,
    /// The standstill is under way: brakes closing, holding or being released.
    pub standstill: bool,
    /// A drive moved while its brake held it; latched until the next target.
    pub brake_slip: bool,
}

/// Maps the configuration's fields to the variables of the same names, both ways.
macro_rules! fields {
    ($(real $r:ident),* ; $(integer $i:ident),* ; $(enumeration $e:ident),* ; $(boolean $b:ident),*) => {
        impl CraneControllerConfig {
            #[cfg(test)]
            const NAMES: &'static [&'static str] =
                &[$(stringify!($r)),*, $(stringify!($i)),*, $(stringify!($e)),*, $(stringify!($b)),*];

            fn from_values(v: &Values) -> Self {
                CraneControllerConfig {
                    $($r: v.real(named(RealRef::named, stringify!($r))),)*
                    $($i: v.integer(named(IntegerRef::named, stringify!($i))),)*
                    $($e: v.enumeration(named(EnumerationRef::named, stringify!($e))),)*
                    $($b: v.boolean(named(BooleanRef::named, stringify!($b))),)*
                }
            }

            /// Writes the fields into `v`, checking each against its declared range.
            fn write_values(&self, v: &mut Values) -> Result<(), String> {
                $(check(stringify!($r), self.$r)?; v.set_real(named(RealRef::named, stringify!($r)), self.$r);)*
                $(check(stringify!($i), self.$i as f64)?; v.set_integer(named(IntegerRef::named, stringify!($i)), self.$i);)*
                $(check(stringify!($e), self.$e as f64)?;
                  v.set_enumeration(named(EnumerationRef::named, stringify!($e)), self.$e);)*
                $(v.set_boolean(named(BooleanRef::named, stringify!($b)), self.$b);)*
                Ok(())
            }
        }
    };
}

fields!(
    real m_T, real J_MT, real k_GT, real J_MC, real k_GC, real J_Lx, real s_L, real d_T, real d_C, real g,
    real F_coulomb_T, real F_static_T, real v_stribeck_T, real F_coulomb_C, real F_static_C, real v_stribeck_C,
    real v_friction_reg, real alpha_y, real alpha_b, real alpha_0, real bryson_y_T, real bryson_y_L, real bryson_v_T,
    real bryson_v_L, real bryson_F_MT, real bryson_b_C, real bryson_phi_L, real bryson_v_C, real bryson_omega_L,
    real bryson_F_MC, real m_L_min, real m_L_max, real l_R0_min, real l_R0_max, real certificate_margin,
    real tau_MT_max, real tau_MC_max, real T_s, real transition_time_y, real transition_time_phi, real v_max_y,
    real a_max_y, real omega_max_phi, real domega_max_phi, real y_L_target, real phi_L_target, real alpha_c,
    real bryson_c_y_L, real bryson_c_phi_L, real bryson_c_phi_R, real bryson_c_b_C, real bryson_c_v_T,
    real bryson_c_omega_R, real bryson_c_v_C, real bryson_c_omega_L, real bryson_c_F_MT, real bryson_c_F_MC,
    real bryson_int_y_L, real bryson_int_phi_L, real robust_m_L, real robust_l_R0, real encoder_filter_time,
    real estimator_position_noise, real estimator_angle_noise, real estimator_force_noise,
    real estimator_disturbance_drift, real estimator_moment_drift, real estimator_rope_moment_drift,
    real certificate_friction,
    real y_T_min, real y_T_max, real b_C_min, real b_C_max, real travel_margin, real stroke_margin, real holding_share,
    real transition_share, real recovery_saturation_time, real recovery_error_y_L, real recovery_error_phi_L,
    real bryson_s_F_MT, real bryson_s_F_MC, real sliding_velocity, real sliding_hold_time,
    real sliding_rest_velocity, real bryson_s_y_L, real bryson_s_heavy_mass, real bryson_s_heavy_exponent,
    real encoder_resolution_position, real encoder_resolution_angle,
    real J_MH, real k_GH, real d_H, real F_coulomb_H, real F_static_H, real v_stribeck_H, real m_hook, real tau_MH_max,
    real l_R_min, real l_R_max, real v_max_hoist, real a_max_hoist, real transition_time_hoist, real omega_hoist, real hoist_certificate_friction,
    real fault_speed_max, real fault_angular_speed_max, real fault_acceleration_max,
    real fault_angular_acceleration_max, real fault_freeze_position, real fault_freeze_angle,
    real fault_range_margin, real fault_angle_max, real fault_mass_jump, real fault_velocity_filter_time,
    real fault_consistency_velocity, real fault_consistency_angular_velocity, real safe_stop_time,
    real fault_ramp_time,
    real standstill_time,
    real standstill_position_tolerance, real standstill_close_tolerance, real standstill_angle_tolerance, real standstill_sway_tolerance,
    real standstill_release_sway, real brake_slip_tolerance, real standstill_ramp_time, real brake_close_time,
    real brake_open_time, real hoist_transition_share, real standstill_swing_tolerance;
    integer m_L_points, integer l_R0_points, integer hoist_m_L_points, integer hoist_l_R_points;
    enumeration feedforward, enumeration design, enumeration velocity_source, enumeration feedback_design;
    boolean friction_feedforward, boolean observer, boolean friction_aware_observer, boolean exact_static_feedforward,
    boolean load_moment_observer, boolean integral_action, boolean integral_y_L, boolean envelope,
    boolean bumpless_start, boolean catch_swing, boolean sliding_gains, boolean hoist, boolean supervision, boolean standstill_enabled,
    boolean varying_rope_feedforward
);

/// The typed reference of a configuration field's variable.
fn named<R>(lookup: fn(&[fmu::Variable], &str) -> Option<R>, name: &str) -> R {
    lookup(VARIABLES, name).expect("configuration fields are variables of their type")
}

fn variable(name: &str) -> &'static fmu::Variable {
    VARIABLES.iter().find(|v| v.name == name).expect("configuration fields are variables")
}

fn check(name: &str, x: f64) -> Result<(), String> {
    let var = variable(name);
    if !x.is_finite() {
        return Err(format!("{name} = {x} is not finite"));
    }
    if !var.admits(x) {
        return Err(format!(
            "{name} = {x} lies outside [{}, {}]",
            var.min.unwrap_or(f64::NEG_INFINITY),
            var.max.unwrap_or(f64::INFINITY)
        ));
    }
    Ok(())
}

/// Fixed-size message buffer: recording an error allocates nothing.
struct Message([u8; MESSAGE_BYTES]);

/// Room for the longest message (a certificate failure names the design, the weights, the
/// operating point, the plant and the pole).
const MESSAGE_BYTES: usize = 1024;

impl Message {
    fn set(&mut self, text: &str) {
        let mut n = text.len().min(self.0.len() - 1);
        while !text.is_char_boundary(n) {
            n -= 1;
        }
        self.0[..n].copy_from_slice(&text.as_bytes()[..n]);
        self.0[n] = 0;
    }
}

/// The running controller behind a C handle.
pub struct CraneControllerHandle {
    configured: Controller,
    controller: Controller,
    /// Tick k at t = k·T_s, one per step.
    sampler: Sampler,
    values: Values,
    targets: [f64; 2],
    started: bool,
    error: Message,
    /// The last warning of the law (a clamped target, a lengthened transition, a recovery).
    warning: std::cell::RefCell<Message>,
    warnings: std::cell::Cell<u64>,
}

/// The law's warnings into the handle's fixed buffer (no allocation of its own).
struct Warnings<'a>(&'a std::cell::RefCell<Message>, &'a std::cell::Cell<u64>);

impl crate::config::Log for Warnings<'_> {
    fn design(&self, _message: &str) {}

    fn warn(&self, message: &str) {
        self.0.borrow_mut().set(message);
        self.1.set(self.1.get() + 1);
    }
}

thread_local! {
    static CREATE_ERROR: std::cell::RefCell<Message> = const { std::cell::RefCell::new(Message([0; MESSAGE_BYTES])) };
}

fn guard<T>(default: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(default)
}

/// Fills `config` with the defaults (the FMU's start values).
///
/// # Safety
/// `config` is NULL or points to a writable `CraneControllerConfig`.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_config_default(config: *mut CraneControllerConfig) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        if config.is_null() {
            return CRANE_CONTROLLER_NULL_ARGUMENT;
        }
        // SAFETY: non-null and writable per the contract.
        unsafe { *config = CraneControllerConfig::from_values(&Values::from_start(VARIABLES)) };
        CRANE_CONTROLLER_OK
    })
}

/// Designs and certifies the controller for `config` (the heavy work: gain tables and
/// stability certificate) and returns a handle in `*handle`; on error `*handle` is NULL
/// and `crane_controller_last_error(NULL)` says why.
///
/// # Safety
/// `config` is NULL or valid; `handle` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_create(
    config: *const CraneControllerConfig,
    handle: *mut *mut CraneControllerHandle,
) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        let fail = |code: i32, msg: &str| {
            CREATE_ERROR.with(|e| e.borrow_mut().set(msg));
            code
        };
        if handle.is_null() {
            return fail(CRANE_CONTROLLER_NULL_ARGUMENT, "handle is NULL");
        }
        // SAFETY: non-null and writable per the contract.
        unsafe { *handle = std::ptr::null_mut() };
        if config.is_null() {
            return fail(CRANE_CONTROLLER_NULL_ARGUMENT, "config is NULL");
        }
        // SAFETY: non-null and valid per the contract.
        let config = unsafe { *config };
        let mut values = Values::from_start(VARIABLES);
        if let Err(e) = config.write_values(&mut values) {
            return fail(CRANE_CONTROLLER_BAD_CONFIGURATION, &e);
        }
        let designed = Config::from_values(&values)
            .and_then(|cfg| Controller::designed(cfg, None).map_err(|e| fmu::ModelError::new(e.to_string())));
        match designed {
            Ok(c) => {
                let h = Box::new(CraneControllerHandle {
                    sampler: Sampler::new(c.config().period),
                    controller: c.clone(),
                    configured: c,
                    targets: [config.y_L_target, config.phi_L_target],
                    values,
                    started: false,
                    error: Message([0; MESSAGE_BYTES]),
                    warning: std::cell::RefCell::new(Message([0; MESSAGE_BYTES])),
                    warnings: std::cell::Cell::new(0),
                });
                // SAFETY: as above.
                unsafe { *handle = Box::into_raw(h) };
                CRANE_CONTROLLER_OK
            }
            Err(e) => fail(CRANE_CONTROLLER_BAD_CONFIGURATION, &e.0),
        }
    })
}

/// New targets; a change starts a transition at the next step.
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_set_targets(handle: *mut CraneControllerHandle, y_L: f64, phi_L: f64) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        // SAFETY: per the contract.
        let Some(h) = (unsafe { handle.as_mut() }) else { return CRANE_CONTROLLER_NULL_ARGUMENT };
        for (value, r) in [(y_L, vars::Y_L_TARGET), (phi_L, vars::PHI_L_TARGET)] {
            let var = &VARIABLES[r.vr() as usize];
            if !value.is_finite() || !var.admits(value) {
                h.error.set("target is not finite or outside its range");
                return CRANE_CONTROLLER_BAD_INPUT;
            }
        }
        h.targets = [y_L, phi_L];
        CRANE_CONTROLLER_OK
    })
}

/// One controller period: measurements in, torques and status out. The first call starts
/// the references at rest at the measured load (bumpless_start; else at the targets) and
/// plans the transitions to the targets; call k runs the tick at t = k·T_s. Allocates
/// nothing, except the text of a warning (a clamped target, a lengthened transition, a
/// recovery: `warning` in the outputs).
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`; `input` NULL or valid; `output` NULL
/// or writable.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_step(
    handle: *mut CraneControllerHandle,
    input: *const CraneControllerMeasurements,
    output: *mut CraneControllerOutputs,
) -> i32 {
    // SAFETY: the same contract.
    unsafe { step(handle, input, &ALL_VALID, output) }
}

const ALL_VALID: CraneControllerValidity = CraneControllerValidity { measured: [true; 8], m_L: true };

/// `crane_controller_step` with a validity flag per measurement: a value flagged false is
/// not read and is a fault of that measurement (`crane_controller_faults`).
///
/// # Safety
/// As `crane_controller_step`; `valid` NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_step_flagged(
    handle: *mut CraneControllerHandle,
    input: *const CraneControllerMeasurements,
    valid: *const CraneControllerValidity,
    output: *mut CraneControllerOutputs,
) -> i32 {
    // SAFETY: per the contract.
    match unsafe { valid.as_ref() } {
        Some(valid) => unsafe { step(handle, input, valid, output) },
        None => guard(CRANE_CONTROLLER_INTERNAL_ERROR, || match unsafe { handle.as_mut() } {
            Some(h) => {
                h.error.set("valid is NULL");
                CRANE_CONTROLLER_NULL_ARGUMENT
            }
            None => CRANE_CONTROLLER_NULL_ARGUMENT,
        }),
    }
}

/// The fault codes, the safe stop and the holding ramp after the last step.
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`; `faults` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_faults(
    handle: *const CraneControllerHandle,
    faults: *mut CraneControllerFaults,
) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        // SAFETY: per the contract.
        let (Some(h), Some(f)) = (unsafe { handle.as_ref() }, unsafe { faults.as_mut() }) else {
            return CRANE_CONTROLLER_NULL_ARGUMENT;
        };
        let s = &h.controller.state().supervision;
        let codes = s.codes();
        *f = CraneControllerFaults {
            measured: std::array::from_fn(|i| codes[i]),
            m_L: codes[crate::tick::supervision::MASS],
            safe_stop: s.safe_stop,
            holding: s.holding,
        };
        CRANE_CONTROLLER_OK
    })
}

/// Clears the faults and the safe stop (the only way besides `crane_controller_reset`):
/// the next step checks afresh and the references go to the targets again.
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_fault_reset(handle: *mut CraneControllerHandle) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        // SAFETY: per the contract.
        let Some(h) = (unsafe { handle.as_mut() }) else { return CRANE_CONTROLLER_NULL_ARGUMENT };
        h.controller.reset_faults();
        CRANE_CONTROLLER_OK
    })
}

/// One step with these validity flags.
///
/// # Safety
/// As `crane_controller_step`.
unsafe fn step(
    handle: *mut CraneControllerHandle,
    input: *const CraneControllerMeasurements,
    valid: &CraneControllerValidity,
    output: *mut CraneControllerOutputs,
) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        // SAFETY: per the contract.
        let Some(h) = (unsafe { handle.as_mut() }) else { return CRANE_CONTROLLER_NULL_ARGUMENT };
        let (Some(i), Some(o)) = (unsafe { input.as_ref() }, unsafe { output.as_mut() }) else {
            h.error.set("input or output is NULL");
            return CRANE_CONTROLLER_NULL_ARGUMENT;
        };
        let flags: [bool; 10] = std::array::from_fn(|k| match k {
            0..=7 => valid.measured[k],
            8 => valid.m_L,
            _ => true,
        });
        let inputs = i.measured.iter().zip(vars::MEASUREMENTS).chain([(&i.m_L, vars::M_L), (&i.l_R0, vars::L_R0)]);
        for ((x, r), trusted) in inputs.zip(flags) {
            if trusted && (!x.is_finite() || !VARIABLES[r.vr() as usize].admits(*x)) {
                h.error.set("a measurement is NaN, infinite or outside its range; nothing was computed");
                return CRANE_CONTROLLER_BAD_INPUT;
            }
        }
        // A value flagged invalid is not read: its last trusted one stands in (the checks
        // see the flag).
        let value = |k: usize, x: f64| if flags[k] { x } else { h.controller.state().supervision.trusted[k] };
        let (q, qd) = crane_interface::split(std::array::from_fn(|k| value(k, i.measured[k])));
        let m_l = value(crate::tick::supervision::MASS, i.m_L);
        let m = Measurement { q, qd, op: crate::model::OperatingPoint { l_R0: i.l_R0, m_L: m_l }, targets: h.targets };
        h.controller.set_validity(std::array::from_fn(|k| flags[k]));
        if !h.started {
            h.controller.start(&m, 0.0);
            h.sampler.restart(0.0);
            h.started = true;
        }
        let before = h.warnings.get();
        let log = Warnings(&h.warning, &h.warnings);
        let out = h.controller.tick(&m, h.sampler.take(), Some(&log));
        let env = h.controller.state().envelope;
        let g = out.gains.unwrap_or(crate::design::schedule::Gains {
            k_y: Default::default(),
            k_b: Default::default(),
            clamped: false,
        });
        *o = CraneControllerOutputs {
            tau_MT: out.torque[0],
            tau_MC: out.torque[1],
            y_L_ref: out.y_l_ref,
            phi_L_ref: out.phi_l_ref,
            F_FT_hat: out.estimate[0],
            F_FC_hat: out.estimate[1],
            saturated_T: out.saturated[0],
            saturated_C: out.saturated[1],
            schedule_clamped: g.clamped,
            target_limited: env.limited.contains(&true),
            recovering: env.recovering,
            warning: h.warnings.get() != before,
            planned_duration_y: env.planned_duration[0],
            planned_duration_phi: env.planned_duration[1],
            brake_T: out.brakes[0],
            brake_C: out.brakes[1],
            standstill: out.standstill,
            brake_slip: out.brake_slip,
        };
        CRANE_CONTROLLER_OK
    })
}

/// Back to the state right after `crane_controller_create` (same configuration).
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_reset(handle: *mut CraneControllerHandle) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        // SAFETY: per the contract.
        let Some(h) = (unsafe { handle.as_mut() }) else { return CRANE_CONTROLLER_NULL_ARGUMENT };
        h.controller = h.configured.clone();
        h.sampler.restart(0.0);
        h.started = false;
        h.targets = [h.values.real(vars::Y_L_TARGET), h.values.real(vars::PHI_L_TARGET)];
        CRANE_CONTROLLER_OK
    })
}

/// The last warning of this handle (empty before the first); a NUL-terminated string valid
/// until the next step.
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_last_warning(handle: *const CraneControllerHandle) -> *const c_char {
    // SAFETY: per the contract.
    match unsafe { handle.as_ref() } {
        // The buffer lives in the handle: the pointer outlasts the borrow.
        Some(h) => h.warning.try_borrow().map_or(c"".as_ptr(), |m| m.0.as_ptr() as *const c_char),
        None => c"".as_ptr(),
    }
}

/// Frees the handle; NULL is ignored.
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`, and not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_destroy(handle: *mut CraneControllerHandle) {
    if !handle.is_null() {
        // SAFETY: created by Box::into_raw in crane_controller_create.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(handle) })));
    }
}

/// The last error of this handle, or with NULL the last failed create on this thread; a
/// NUL-terminated string valid until the next call with the same handle.
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_last_error(handle: *const CraneControllerHandle) -> *const c_char {
    // SAFETY: per the contract.
    match unsafe { handle.as_ref() } {
        Some(h) => h.error.0.as_ptr() as *const c_char,
        None => CREATE_ERROR.with(|e| e.borrow().0.as_ptr() as *const c_char),
    }
}

mod header;
mod hoist;
pub use header::c_measurements;
pub use hoist::{crane_controller_hoist_outputs, crane_controller_set_hoist};

#[cfg(test)]
mod tests;

#[cfg(test)]
mod fault_tests;
