//! The C API's validity flags, fault codes and fault reset.

use super::*;

/// A handle of the default configuration, at rest.
fn handle() -> *mut CraneControllerHandle {
    let mut config = CraneControllerConfig::default();
    let mut h = std::ptr::null_mut();
    // SAFETY: valid pointers to locals.
    unsafe {
        assert_eq!(crane_controller_config_default(&mut config), CRANE_CONTROLLER_OK);
        assert_eq!(crane_controller_create(&config, &mut h), CRANE_CONTROLLER_OK);
    }
    h
}

fn faults(h: *mut CraneControllerHandle) -> CraneControllerFaults {
    let mut f = CraneControllerFaults::default();
    // SAFETY: a live handle and a local.
    assert_eq!(unsafe { crane_controller_faults(h, &mut f) }, CRANE_CONTROLLER_OK);
    f
}

#[test]
fn a_value_flagged_invalid_is_a_fault_not_an_error_and_the_reset_clears_it() {
    let h = handle();
    let at_rest = CraneControllerMeasurements { measured: [0.0; 8], m_L: 930.0, l_R0: 4.85 };
    let mut out = CraneControllerOutputs::default();
    let mut valid = CraneControllerValidity { measured: [true; 8], m_L: true };
    // SAFETY: a live handle and locals throughout.
    unsafe {
        for _ in 0..10 {
            assert_eq!(crane_controller_step_flagged(h, &at_rest, &valid, &mut out), CRANE_CONTROLLER_OK);
        }
        assert_eq!(faults(h), CraneControllerFaults::default());
        // A stale phi_R, even NaN: no error, a fault of that measurement and a safe stop.
        let stale = CraneControllerMeasurements { measured: [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], ..at_rest };
        valid.measured[1] = false;
        assert_eq!(crane_controller_step_flagged(h, &stale, &valid, &mut out), CRANE_CONTROLLER_OK);
        assert!(out.warning && out.tau_MT.is_finite() && out.tau_MC.is_finite());
        let f = faults(h);
        assert_eq!(f.measured, [0, 1, 0, 0, 0, 0, 0, 0]);
        assert!(f.safe_stop && !f.holding && f.m_L == 0);
        // Not flagged, the same NaN is still refused as bad input.
        assert_eq!(crane_controller_step(h, &stale, &mut out), CRANE_CONTROLLER_BAD_INPUT);
        // The fault stays until the reset, then the checks start afresh.
        assert_eq!(crane_controller_step(h, &at_rest, &mut out), CRANE_CONTROLLER_OK);
        assert!(faults(h).safe_stop);
        assert_eq!(crane_controller_fault_reset(h), CRANE_CONTROLLER_OK);
        assert_eq!(crane_controller_step(h, &at_rest, &mut out), CRANE_CONTROLLER_OK);
        assert_eq!(faults(h), CraneControllerFaults::default());
        // A load cell that reads 0, flagged invalid: code 1 (unflagged: code 2, below).
        valid = CraneControllerValidity { measured: [true; 8], m_L: false };
        let empty = CraneControllerMeasurements { m_L: 0.0, ..at_rest };
        assert_eq!(crane_controller_step_flagged(h, &empty, &valid, &mut out), CRANE_CONTROLLER_OK);
        let f = faults(h);
        assert!(f.m_L == 1 && !f.safe_stop, "{f:?}");
        assert_eq!(
            crane_controller_step_flagged(h, &at_rest, std::ptr::null(), &mut out),
            CRANE_CONTROLLER_NULL_ARGUMENT
        );
        crane_controller_destroy(h);
    }
}

/// A dead load cell reads 0, unflagged: accepted (0 is inside m_L's declared range), a
/// load-mass fault of the range (code 2), no safe stop, and the law runs on the last trusted
/// mass: its torques and references are those of a load cell that kept reading 930 kg.
#[test]
fn a_load_cell_reading_0_is_a_mass_fault_and_the_gains_stay() {
    let (dead, good) = (handle(), handle());
    let mut out = [CraneControllerOutputs::default(), CraneControllerOutputs::default()];
    // SAFETY: live handles and locals throughout.
    unsafe {
        for h in [dead, good] {
            assert_eq!(crane_controller_set_targets(h, 1.0, 0.0), CRANE_CONTROLLER_OK);
        }
        for k in 0..3000 {
            // The readings follow the reference the good handle planned (the same for both).
            let r = out[1];
            let mut measured = [0.0; 8];
            measured[0] = r.y_L_ref;
            let reading = |m_L| CraneControllerMeasurements { measured, m_L, l_R0: 4.85 };
            let m_l = if k >= 1000 { 0.0 } else { 930.0 };
            assert_eq!(crane_controller_step(dead, &reading(m_l), &mut out[0]), CRANE_CONTROLLER_OK);
            assert_eq!(crane_controller_step(good, &reading(930.0), &mut out[1]), CRANE_CONTROLLER_OK);
            assert_eq!((out[0].tau_MT, out[0].tau_MC), (out[1].tau_MT, out[1].tau_MC), "tick {k}");
            assert_eq!((out[0].y_L_ref, out[0].phi_L_ref), (out[1].y_L_ref, out[1].phi_L_ref), "tick {k}");
        }
        let f = faults(dead);
        assert!(f.m_L == 2 && !f.safe_stop && f.measured == [0; 8], "{f:?}");
        assert_eq!(faults(good), CraneControllerFaults::default());
        // From the first step: a fault too, with finite torques (no mass was trusted yet: the
        // gains of the table's nearest edge).
        let fresh = handle();
        let empty = CraneControllerMeasurements { measured: [0.0; 8], m_L: 0.0, l_R0: 4.85 };
        let mut o = CraneControllerOutputs::default();
        assert_eq!(crane_controller_step(fresh, &empty, &mut o), CRANE_CONTROLLER_OK);
        assert_eq!(faults(fresh).m_L, 2);
        assert!(o.tau_MT.is_finite() && o.tau_MC.is_finite());
        for h in [dead, good, fresh] {
            crane_controller_destroy(h);
        }
    }
}
