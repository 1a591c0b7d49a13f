//! The parameters: the law's [`Config`] from the variable values, with the checks that
//! single-variable ranges cannot express (the FMI layer has checked those ranges already).
//! The FMU and the C API (whose configuration struct fills the same values) both come here.

use crane_interface::{DriveFriction, Mechanics};
use fmu::{FromValues, IntegerRef, ModelError, Values};

use crate::config::{
    AxisTuning, Bryson, Config, CoupledTuning, EstimatorTuning, FeedbackDesign, Grid, Limits, Mode, Robustness, Scheme,
    Sliding, Supervision, VelocitySource, MAX_GRID_POINTS,
};
use crate::interfaces::variables::*;
use crate::model::ModelParameters;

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
            usize::try_from(v.integer(vr)).ok().filter(|n| (2..=MAX_GRID_POINTS).contains(n)).ok_or_else(|| {
                ModelError::new(format!("{} = {} is outside [2, {}]", name(vr.vr()), v.integer(vr), MAX_GRID_POINTS))
            })
        };
        let mode = Mode::from_integer(v.enumeration(FEEDFORWARD))
            .ok_or_else(|| ModelError::new(format!("feedforward = {} is not 0, 1 or 2", v.enumeration(FEEDFORWARD))))?;
        let scheme = Scheme::from_integer(v.enumeration(DESIGN)).ok_or_else(|| {
            ModelError::new(format!("design = {} is not 0 (paper) or 1 (coupled)", v.enumeration(DESIGN)))
        })?;
        let feedback_design = FeedbackDesign::from_integer(v.enumeration(FEEDBACK_DESIGN)).ok_or_else(|| {
            ModelError::new(format!(
                "feedback_design = {} is not 0 (continuous), 1 (discrete) or 2 (auto)",
                v.enumeration(FEEDBACK_DESIGN)
            ))
        })?;
        let model = ModelParameters(Mechanics::from_values(v, MECHANICS));
        let [trolley_friction, carriage_friction] = DriveFriction::from_values(v, FRICTION).drives();
        let envelope = Limits {
            enabled: v.boolean(ENVELOPE),
            travel: [v.real(ENVELOPE_Y_T_MIN), v.real(ENVELOPE_Y_T_MAX)],
            stroke: [v.real(ENVELOPE_B_C_MIN), v.real(ENVELOPE_B_C_MAX)],
            travel_margin: v.real(TRAVEL_MARGIN),
            stroke_margin: v.real(STROKE_MARGIN),
            holding_share: v.real(HOLDING_SHARE),
            transition_share: v.real(if v.boolean(HOIST) { HOIST_TRANSITION_SHARE } else { TRANSITION_SHARE }),
            recovery_time: v.real(RECOVERY_SATURATION_TIME),
            recovery_error: [v.real(RECOVERY_ERROR_Y_L), v.real(RECOVERY_ERROR_PHI_L)],
        };
        envelope.check().map_err(ModelError::new)?;
        let standstill = v.boolean(STANDSTILL_ENABLED).then(|| crate::config::StandstillTolerances {
            time: v.real(STANDSTILL_TIME),
            position: v.real(STANDSTILL_POSITION_TOLERANCE),
            close: v.real(STANDSTILL_CLOSE_TOLERANCE),
            angle: v.real(STANDSTILL_ANGLE_TOLERANCE),
            sway: v.real(STANDSTILL_SWAY_TOLERANCE),
            release_sway: v.real(STANDSTILL_RELEASE_SWAY),
            slip: v.real(BRAKE_SLIP_TOLERANCE),
            ramp_time: v.real(STANDSTILL_RAMP_TIME),
            close_time: v.real(BRAKE_CLOSE_TIME),
            open_time: v.real(BRAKE_OPEN_TIME),
            swing: v.real(STANDSTILL_SWING_TOLERANCE),
        });
        let hoist = crate::interfaces::hoist::config_from_values(v)?;
        let (rope, mass) = match &hoist {
            // Hoisting, the table covers every operating point the hoist reaches: the empty
            // hook to the rated load, the shortest to the longest rope.
            Some(h) => (
                Grid { min: h.rope[0], max: h.rope[1], points: grid_points(HOIST_L_R_POINTS)? },
                Grid { min: h.drive.m_hook, max: v.real(M_L_MAX), points: grid_points(HOIST_M_L_POINTS)? },
            ),
            None => (
                Grid { min: v.real(L_R0_MIN), max: v.real(L_R0_MAX), points: grid_points(L_R0_POINTS)? },
                Grid { min: v.real(M_L_MIN), max: v.real(M_L_MAX), points: grid_points(M_L_POINTS)? },
            ),
        };
        Ok(Config {
            fast_math: true,
            hoist,
            feedback_design,
            standstill,
            envelope,
            bumpless_start: v.boolean(BUMPLESS_START),
            catch_swing: v.boolean(CATCH_SWING),
            sliding: match (v.boolean(SLIDING_GAINS), scheme) {
                (false, _) => None,
                // The share follows each drive's speed: the filter's estimate at rest (the counts'
                // hunt of a few counts, about 1 mm/s) would keep switching the tables
                // (fig8-encoders: y_L steady 1.16 mm instead of 0.21 mm), so the stiff table
                // alone runs there (logged with the design).
                (true, _) if v.enumeration(VELOCITY_SOURCE) == VelocitySource::Estimated as i32 => None,
                (true, Scheme::Coupled) => Some(Sliding {
                    force: [v.real(BRYSON_S_F_MT), v.real(BRYSON_S_F_MC)],
                    velocity: v.real(SLIDING_VELOCITY),
                    hold_time: v.real(SLIDING_HOLD_TIME),
                    rest_velocity: v.real(SLIDING_REST_VELOCITY),
                    y_l: v.real(BRYSON_S_Y_L),
                    heavy_mass: v.real(BRYSON_S_HEAVY_MASS),
                    heavy_exponent: v.real(BRYSON_S_HEAVY_EXPONENT),
                }),
                // The paper's per-axis design has one table (like the bryson_c_* weights, the
                // option belongs to the coupled design).
                (true, Scheme::Paper) => None,
            },
            scheme,
            coupled: CoupledTuning {
                position: [v.real(BRYSON_C_Y_L), v.real(BRYSON_C_PHI_L), v.real(BRYSON_C_PHI_R), v.real(BRYSON_C_B_C)],
                velocity: [
                    v.real(BRYSON_C_V_T),
                    v.real(BRYSON_C_OMEGA_R),
                    v.real(BRYSON_C_V_C),
                    v.real(BRYSON_C_OMEGA_L),
                ],
                integral: [v.real(BRYSON_INT_Y_L), v.real(BRYSON_INT_PHI_L)],
                force: [v.real(BRYSON_C_F_MT), v.real(BRYSON_C_F_MC)],
                alpha: v.real(ALPHA_C),
                // The paper's per-axis design has no integrators: there the switch is idle.
                integral_action: v.boolean(INTEGRAL_ACTION) && scheme == Scheme::Coupled,
                integral_y_l: v.boolean(INTEGRAL_Y_L),
            },
            robust: Robustness { mass: v.real(ROBUST_M_L), rope: v.real(ROBUST_L_R0) },
            encoder_filter_time: v.real(ENCODER_FILTER_TIME),
            encoder_resolution: [v.real(ENCODER_RESOLUTION_POSITION), v.real(ENCODER_RESOLUTION_ANGLE)],
            certificate_friction: if hoist.is_some() {
                v.real(HOIST_CERTIFICATE_FRICTION)
            } else {
                v.real(CERTIFICATE_FRICTION)
            },
            velocity_source: VelocitySource::from_integer(v.enumeration(VELOCITY_SOURCE)).ok_or_else(|| {
                ModelError::new(format!(
                    "velocity_source = {} is not 0 (measured) or 1 (estimated)",
                    v.enumeration(VELOCITY_SOURCE)
                ))
            })?,
            estimator: EstimatorTuning {
                measurement_noise: [v.real(ESTIMATOR_POSITION_NOISE), v.real(ESTIMATOR_ANGLE_NOISE)],
                force_noise: v.real(ESTIMATOR_FORCE_NOISE),
                disturbance_drift: v.real(ESTIMATOR_DISTURBANCE_DRIFT),
                moment_drift: [v.real(ESTIMATOR_ROPE_MOMENT_DRIFT), v.real(ESTIMATOR_MOMENT_DRIFT)],
            },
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
            rope,
            mass,
            certificate_margin: v.real(CERTIFICATE_MARGIN),
            force_limit: [v.real(TAU_MT_MAX) * model.k_GT, v.real(TAU_MC_MAX) * model.k_GC],
            period: v.real(T_S),
            transition_time: [v.real(TRANSITION_TIME_Y), v.real(TRANSITION_TIME_PHI)],
            speed_limit: [v.real(V_MAX_Y), v.real(OMEGA_MAX_PHI)],
            acceleration_limit: [v.real(A_MAX_Y), v.real(DOMEGA_MAX_PHI)],
            supervision: Supervision {
                enabled: v.boolean(SUPERVISION),
                speed: [v.real(FAULT_SPEED_MAX), v.real(FAULT_ANGULAR_SPEED_MAX)],
                acceleration: [v.real(FAULT_ACCELERATION_MAX), v.real(FAULT_ANGULAR_ACCELERATION_MAX)],
                freeze: [v.real(FAULT_FREEZE_POSITION), v.real(FAULT_FREEZE_ANGLE)],
                range_margin: v.real(FAULT_RANGE_MARGIN),
                angle_max: v.real(FAULT_ANGLE_MAX),
                mass_jump: v.real(FAULT_MASS_JUMP),
                velocity_filter_time: v.real(FAULT_VELOCITY_FILTER_TIME),
                consistency: [v.real(FAULT_CONSISTENCY_VELOCITY), v.real(FAULT_CONSISTENCY_ANGULAR_VELOCITY)],
                stop_time: v.real(SAFE_STOP_TIME),
                ramp_time: v.real(FAULT_RAMP_TIME),
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tick::trajectory::Reference;
    use crate::MAX_TRANSITION_TIME;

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
