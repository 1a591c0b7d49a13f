//! fmi2DoStep of the controller, called in-process through its exported C function,
//! allocates nothing per step (all parts on: central feedforward, friction feedforward,
//! observers, a trajectory in progress, saturation).

use std::ffi::CString;
use std::ptr::null;

use crane_controller::fmi2_exports::*;
use crane_controller::interfaces::variables as v;
use fmu::types::*;
use fmu_tests::counting_alloc::{allocations_in, in_process_callbacks, CountingAllocator};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn a_controller_step_allocates_nothing() {
    let callbacks = in_process_callbacks();
    let name = CString::new("alloc").unwrap();
    let guid = CString::new(fmu::guid::<crane_controller::CraneController>()).unwrap();
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), &callbacks, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let targets = [v::Y_L_TARGET, v::PHI_L_TARGET].map(|r| r.vr());
        assert_eq!(fmi2SetReal(c, targets.as_ptr(), 2, [2.0, 0.1].as_ptr()), fmi2OK);
        let inputs: Vec<u32> = v::MEASUREMENTS.iter().chain(&[v::M_L, v::L_R0]).map(|r| r.vr()).collect();
        let outputs = [v::TAU_MT, v::TAU_MC, v::Y_L_REF, v::PHI_L_REF, v::F_FT_HAT, v::F_FC_HAT].map(|r| r.vr());
        let mut out = [0.0; 6];
        let mut t = 0.0;
        // Warm up (the first steps start the transitions), then count.
        for _ in 0..10 {
            assert_eq!(fmi2DoStep(c, t, 1e-3, 1), fmi2OK);
            t += 1e-3;
        }
        let mut k = 0usize;
        let n = allocations_in(|| {
            for _ in 0..2000 {
                let x = 0.01 * ((k as f64) * 0.01).sin();
                let meas = [x, 0.1 * x, -x, 0.5 * x, x, x, -x, x, 1000.0 + x, 4.0 + x];
                assert_eq!(fmi2SetReal(c, inputs.as_ptr(), inputs.len(), meas.as_ptr()), fmi2OK);
                assert_eq!(fmi2DoStep(c, t, 1e-3, 1), fmi2OK);
                assert_eq!(fmi2GetReal(c, outputs.as_ptr(), outputs.len(), out.as_mut_ptr()), fmi2OK);
                t += 1e-3;
                k += 1;
            }
        });
        assert!(out.iter().all(|x| x.is_finite()) && out[0] != 0.0);
        assert_eq!(n, 0, "{n} heap allocations in 2000 controller steps");
        fmi2FreeInstance(c);
    }
    // The counter works: an allocation is seen.
    assert_eq!(allocations_in(|| drop(vec![1u8; 16])), 1);
}

/// The position of a measurement in the C API's `measured` array.
fn measurement(name: &str) -> usize {
    crane_interface::MEASUREMENTS.iter().position(|s| s.name == name).unwrap()
}

#[test]
fn a_native_c_api_step_allocates_nothing() {
    use crane_controller::interfaces::capi::*;
    unsafe {
        let mut config = CraneControllerConfig::default();
        assert_eq!(crane_controller_config_default(&mut config), CRANE_CONTROLLER_OK);
        let mut h = std::ptr::null_mut();
        assert_eq!(crane_controller_create(&config, &mut h), CRANE_CONTROLLER_OK);
        assert_eq!(crane_controller_set_targets(h, 2.0, 0.1), CRANE_CONTROLLER_OK);
        let mut out = CraneControllerOutputs::default();
        let mut input = CraneControllerMeasurements { m_L: 930.0, l_R0: 4.85, ..Default::default() };
        assert_eq!(crane_controller_step(h, &input, &mut out), CRANE_CONTROLLER_OK);
        let n = allocations_in(|| {
            for k in 0..2000 {
                input.measured[measurement("y_T")] = 1e-3 * k as f64;
                assert_eq!(crane_controller_step(h, &input, &mut out), CRANE_CONTROLLER_OK);
            }
            input.measured[measurement("phi_L")] = f64::NAN;
            assert_eq!(
                crane_controller_step(h, &input, &mut out),
                CRANE_CONTROLLER_BAD_INPUT,
                "errors allocate nothing either"
            );
        });
        assert_eq!(n, 0, "{n} heap allocations in 2000 native steps");
        assert!(out.tau_MT != 0.0);
        let msg = std::ffi::CStr::from_ptr(crane_controller_last_error(h)).to_str().unwrap();
        assert!(msg.contains("NaN"), "{msg}");
        assert_eq!(crane_controller_reset(h), CRANE_CONTROLLER_OK);
        crane_controller_destroy(h);
    }
}
