//! The hoist axis's share of the native C API.

use super::*;

/// The hoist's inputs for the next periods: the rope speed dl_R/dt from the drum encoder
/// (m/s, positive lowering) and the rope target (m; a change starts a transition). The rope
/// length and load mass are the measurements' l_R0 and m_L. Hold until set again.
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_set_hoist(
    handle: *mut CraneControllerHandle,
    dl_R: f64,
    l_R_target: f64,
) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        // SAFETY: per the contract.
        let Some(h) = (unsafe { handle.as_mut() }) else { return CRANE_CONTROLLER_NULL_ARGUMENT };
        for (value, r) in [(dl_R, vars::DL_R), (l_R_target, vars::L_R_TARGET)] {
            if !value.is_finite() || !VARIABLES[r.vr() as usize].admits(value) {
                h.error.set("a hoist input is not finite or outside its range");
                return CRANE_CONTROLLER_BAD_INPUT;
            }
        }
        let input = crate::tick::hoist::HoistInput { rope_speed: dl_R, target: l_R_target };
        h.controller.set_hoist_input(input);
        CRANE_CONTROLLER_OK
    })
}

/// The hoist's results of the last period (all zero but l_R_ref, the measured rope length,
/// without the hoist).
///
/// # Safety
/// `handle` is NULL or from `crane_controller_create`; `output` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn crane_controller_hoist_outputs(
    handle: *const CraneControllerHandle,
    output: *mut CraneControllerHoistOutputs,
) -> i32 {
    guard(CRANE_CONTROLLER_INTERNAL_ERROR, || {
        // SAFETY: per the contract.
        let (Some(h), Some(o)) = (unsafe { handle.as_ref() }, unsafe { output.as_mut() }) else {
            return CRANE_CONTROLLER_NULL_ARGUMENT;
        };
        let out = h.controller.last().hoist;
        *o = CraneControllerHoistOutputs {
            tau_MH: out.torque,
            l_R_ref: out.rope_reference,
            saturated_H: out.saturated,
            outside_table: out.outside_table,
        };
        CRANE_CONTROLLER_OK
    })
}
