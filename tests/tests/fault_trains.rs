//! Seeded random fault trains (the runner's `[faults] random`, scenario fault-random-train)
//! through the packaged FMUs: several encoder faults during and after the fig8 move.
//!
//! Safe, defined: no end-stop contact of either drive, and the load not lost: at rest at the
//! end (|φ_R| ≤ 1° over the last 5 s). That holds for every train whose faults leave a stop
//! possible. A train that faults two position readings leaves none (`fault_holding`: the
//! torques ramp to their holding values), and then the open-loop unstable carriage tips onto
//! its end stop (docs/reliability.md): those runs are counted, not passed.

use std::path::PathBuf;

use runner::cosim::{self, Fmus};
use runner::faults::Train;
use runner::scenario::{self, Variant};

#[test]
fn random_fault_trains_end_safely_wherever_a_stop_is_possible() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let f = Fmus::load(&root.join("dist"), &root.join("scenarios")).expect("./package.sh builds dist/");
    let base = scenario::find(&root.join("scenarios"), "fault-random-train").unwrap();
    let expect = base.expect.as_deref().unwrap().clone();
    let inputs = ["y_T", "phi_R", "b_C", "phi_L"];
    let (mut safe, mut holding, mut unsafe_holding) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 1..=24 {
        let mut s = base.clone();
        let spec = s.faults.as_mut().and_then(|f| f.random.as_mut()).unwrap();
        spec.seed = seed;
        let drawn = Train::draw(spec, &inputs, s.duration).unwrap().faults.len();
        let trace = cosim::run(&f, &s, None, Variant::Mismatch, None).unwrap();
        let e = runner::metrics::envelope(&trace, s.step, &expect);
        let faults = e.faults.clone().unwrap();
        if drawn == 0 {
            assert_eq!(faults.detected_at, None, "seed {seed}: no fault drawn, none raised");
            continue;
        }
        let ok = e.end_stop_contacts == Some(0) && e.sway_deg <= 1.0;
        if faults.raised.contains(&"fault_holding".to_string()) {
            holding.push(seed);
            if !ok {
                unsafe_holding.push(seed);
            }
            continue;
        }
        assert!(
            ok,
            "seed {seed}: {} end-stop contacts, sway {} deg at the end; {faults:?}",
            e.end_stop_contacts.unwrap_or(99),
            e.sway_deg
        );
        safe.push(seed);
    }
    println!("safe with a stop possible: seeds {safe:?}; no stop possible (two positions faulty): seeds {holding:?}, of which not safe: {unsafe_holding:?}");
    assert!(safe.len() >= 4, "safe {safe:?}, holding {holding:?}");
    // The shipped seed ends safely (its [expect] passes in the runner).
    assert!(safe.contains(&1) || (holding.contains(&1) && !unsafe_holding.contains(&1)), "{safe:?} {unsafe_holding:?}");
}
