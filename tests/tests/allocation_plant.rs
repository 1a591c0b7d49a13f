//! fmi2DoStep of the plant, called in-process through its exported C function,
//! allocates nothing per step (friction on, both drives moving).

use std::ffi::CString;
use std::ptr::null;

use crane_plant::fmi2_exports::*;
use crane_plant::variables as v;
use fmu::types::*;
use fmu_tests::counting_alloc::{allocations_in, in_process_callbacks, CountingAllocator};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[test]
fn a_plant_step_allocates_nothing() {
    let callbacks = in_process_callbacks();
    let name = CString::new("alloc").unwrap();
    let guid = CString::new(fmu::guid::<crane_plant::CranePlant>()).unwrap();
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), &callbacks, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let inputs = [v::TAU_MT, v::TAU_MC].map(|r| r.vr());
        // The coordinates q (the first four measurements) and two other outputs.
        let m = v::MEASUREMENTS;
        let outputs = [m[0], m[1], m[2], m[3], v::Y_L, v::F_FT].map(|r| r.vr());
        let mut out = [0.0; 6];
        let mut t = 0.0;
        let mut k = 0usize;
        let n = allocations_in(|| {
            for _ in 0..2000 {
                let tau = [5.0 * ((k as f64) * 0.003).sin(), 0.5 * ((k as f64) * 0.005).cos()];
                assert_eq!(fmi2SetReal(c, inputs.as_ptr(), 2, tau.as_ptr()), fmi2OK);
                assert_eq!(fmi2DoStep(c, t, 1e-3, 1), fmi2OK);
                assert_eq!(fmi2GetReal(c, outputs.as_ptr(), outputs.len(), out.as_mut_ptr()), fmi2OK);
                t += 1e-3;
                k += 1;
            }
        });
        assert!(out.iter().all(|x| x.is_finite()) && out[0] != 0.0);
        assert_eq!(n, 0, "{n} heap allocations in 2000 plant steps");
        fmi2FreeInstance(c);
    }
    // The counter works: an allocation is seen.
    assert_eq!(allocations_in(|| drop(vec![1u8; 16])), 1);
}
