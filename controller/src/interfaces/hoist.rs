//! The hoist axis's configuration from the parameter values (`hoist` on), with the checks
//! that single-variable ranges cannot express.

use crane_interface::{DriveFriction, HoistDrive};
use fmu::{FromValues, ModelError, Values};

use crate::config::Hoist;
use crate::interfaces::variables::*;
use crate::tick::hoist::SPEED_BOUND;

/// The hoist's configuration, None while `hoist` is off (the rope is then fixed and none of
/// the hoist's parameters is read).
pub fn config_from_values(v: &Values) -> Result<Option<Hoist>, ModelError> {
    if !v.boolean(HOIST) {
        return Ok(None);
    }
    let drive = HoistDrive::from_values(v, HOIST_DRIVE);
    let name = |vr: u32| VARIABLES[vr as usize].name;
    if drive.F_static_H < drive.F_coulomb_H {
        return Err(ModelError::new("F_static_H must be at least F_coulomb_H"));
    }
    let rope = [v.real(L_R_MIN), v.real(L_R_MAX)];
    if rope[0] >= rope[1] {
        return Err(ModelError::new(format!(
            "{} = {} m must be below {} = {} m",
            name(L_R_MIN.vr()),
            rope[0],
            name(L_R_MAX.vr()),
            rope[1]
        )));
    }
    if drive.m_hook >= v.real(M_L_MAX) {
        return Err(ModelError::new(format!(
            "m_hook = {} kg must be below m_L_max = {} kg (the gain table spans the empty hook to the rated load)",
            drive.m_hook,
            v.real(M_L_MAX)
        )));
    }
    // The load's mass must be positive at every point of the table (the design divides by it).
    if drive.m_hook <= 0.0 {
        return Err(ModelError::new("m_hook must be positive: it is the smallest load mass of the gain table"));
    }
    let regularisation = DriveFriction::from_values(v, FRICTION).v_friction_reg;
    Ok(Some(Hoist {
        friction: drive.friction(regularisation),
        force_limit: v.real(TAU_MH_MAX) * drive.k_GH,
        drive,
        rope,
        speed_limit: v.real(V_MAX_HOIST).min(SPEED_BOUND),
        acceleration_limit: v.real(A_MAX_HOIST),
        transition_time: v.real(TRANSITION_TIME_HOIST),
        bandwidth: v.real(OMEGA_HOIST),
        varying_rope_feedforward: v.boolean(VARYING_ROPE_FEEDFORWARD),
    }))
}
