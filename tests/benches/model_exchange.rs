//! The Model Exchange plant's right-hand side, printed: `cargo bench -p fmu-tests --bench
//! model_exchange` (after `./package.sh` for the FMI figures). Medians over batches; the
//! machine is shared, so compare ratios from one run rather than absolute numbers.
//!
//! - the derivative of the continuous view (library call: what one fmi2GetDerivatives
//!   computes), off the stops and with a drive held on its stop;
//! - the event indicators;
//! - the analytic Jacobian (8 × 10: states and drive forces), off the stops and held;
//! - fmi2SetContinuousStates + fmi2GetDerivatives through the packaged binary's C functions,
//!   as an integrator calls them for one right-hand side;
//! - fmi2GetDirectionalDerivative through the packaged binary: one column (8 unknowns, one
//!   known), and the whole Jacobian as ten such calls.

use std::ffi::CString;
use std::hint::black_box;
use std::ptr::null;

use crane_plant::continuous::{ContinuousView, Mode};
use crane_plant::dynamics::{CraneState, DriveForces, Vec4};
use fmu::Values;
use fmu_tests::raw::{Lib, OK};
use fmu_tests::timing::time_per_call;

fn main() {
    let values = Values::from_start(crane_plant::variables::VARIABLES);
    let view = ContinuousView::new(crane_plant::CranePlant::crane_from(&values));
    let u = DriveForces { trolley: 800.0, carriage: -40.0 };
    // States that differ from call to call, as an integrator's do.
    let states: Vec<CraneState> = (0..64)
        .map(|i| {
            let s = i as f64 / 64.0;
            CraneState {
                q: Vec4::new(0.5 + s, 0.1 - 0.2 * s, 0.05 * s, 0.2 * s - 0.1),
                qd: Vec4::new(0.3 * s, -0.02, 0.004 + 0.01 * s, 0.1 - s * 0.2),
            }
        })
        .collect();
    let free = Mode::default();
    let ns = time_per_call(200, 20_000, |k| {
        black_box(view.derivatives(black_box(&states[k % 64]), &free, black_box(&u)));
    });
    println!("continuous view, derivatives (8 states), off the stops: {ns:.0} ns per call (goal <= 150 ns)");
    let held = Mode { held: [None, Some(1.0)], flagged: [false, true] };
    let ns = time_per_call(200, 20_000, |k| {
        black_box(view.derivatives(black_box(&states[k % 64]), &held, black_box(&u)));
    });
    println!("continuous view, derivatives, carriage held on its stop: {ns:.0} ns per call");
    let ns = time_per_call(200, 20_000, |k| {
        black_box(view.event_indicators(black_box(&states[k % 64]), &free, black_box(&u)));
    });
    println!("continuous view, event indicators (6): {ns:.0} ns per call");
    let ns = time_per_call(200, 20_000, |k| {
        black_box(view.jacobian(black_box(&states[k % 64]), &free, black_box(&u)));
    });
    println!("continuous view, Jacobian (8 x 10), off the stops: {ns:.0} ns per call");
    let ns = time_per_call(200, 20_000, |k| {
        black_box(view.jacobian(black_box(&states[k % 64]), &held, black_box(&u)));
    });
    println!("continuous view, Jacobian, carriage held on its stop: {ns:.0} ns per call");

    // Through the packaged FMU: one right-hand side as CVode asks for it.
    let lib = Lib::packaged("CranePlant");
    let name = CString::new("bench").unwrap();
    let c = unsafe {
        lib.api.fmi2Instantiate(
            name.as_ptr(),
            fmi_sys::fmi2::fmi2Type_fmi2ModelExchange,
            lib.guid.as_ptr(),
            null(),
            lib.callbacks(),
            0,
            0,
        )
    };
    assert!(!c.is_null());
    let xs: Vec<[f64; 8]> =
        states.iter().map(|s| [s.q[0], s.q[1], s.q[2], s.q[3], s.qd[0], s.qd[1], s.qd[2], s.qd[3]]).collect();
    let mut dx = [0.0; 8];
    unsafe {
        assert_eq!(lib.api.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.api.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.api.fmi2ExitInitializationMode(c), OK);
        let mut info = fmi_sys::fmi2::fmi2EventInfo::default();
        assert_eq!(lib.api.fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(lib.api.fmi2EnterContinuousTimeMode(c), OK);
    }
    let ns = time_per_call(200, 20_000, |k| unsafe {
        let x = &xs[k % 64];
        lib.api.fmi2SetContinuousStates(c, x.as_ptr(), 8);
        lib.api.fmi2GetDerivatives(c, dx.as_mut_ptr(), 8);
        black_box(&dx);
    });
    println!("fmi2SetContinuousStates + fmi2GetDerivatives (packaged binary): {ns:.0} ns per right-hand side");
    let ns = time_per_call(200, 20_000, |_| unsafe {
        lib.api.fmi2GetDerivatives(c, dx.as_mut_ptr(), 8);
        black_box(&dx);
    });
    println!("fmi2GetDerivatives alone (packaged binary): {ns:.0} ns per call");
    let vr = |name: &str| crane_plant::variables::VARIABLES.iter().find(|v| v.name == name).unwrap().value_reference;
    let derivatives: Vec<u32> = fmu::derivative_references(crane_plant::variables::VARIABLES).collect();
    let knowns: Vec<u32> =
        fmu::state_references(crane_plant::variables::VARIABLES).chain([vr("tau_MT"), vr("tau_MC")]).collect();
    let mut column = [0.0; 8];
    let ns = time_per_call(200, 20_000, |k| unsafe {
        let status = lib.api.fmi2GetDirectionalDerivative(
            c,
            derivatives.as_ptr(),
            8,
            &knowns[k % 10],
            1,
            &1.0,
            column.as_mut_ptr(),
        );
        black_box((status, &column));
    });
    println!("fmi2GetDirectionalDerivative, one column (packaged binary): {ns:.0} ns per call");
    let ns = time_per_call(200, 2_000, |_| unsafe {
        for known in &knowns {
            lib.api.fmi2GetDirectionalDerivative(c, derivatives.as_ptr(), 8, known, 1, &1.0, column.as_mut_ptr());
            black_box(&column);
        }
    });
    println!("fmi2GetDirectionalDerivative, the whole Jacobian as 10 columns (packaged binary): {ns:.0} ns");
    lib.free(c);
}
