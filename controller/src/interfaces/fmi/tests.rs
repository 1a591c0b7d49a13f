use super::*;
use crate::design::pipeline::{forget_recent_designs, DESIGNS};

fn designs() -> usize {
    DESIGNS.with(|n| n.get())
}

fn design_of(c: &CraneController) -> &Arc<Design> {
    c.design.as_ref().unwrap()
}

#[test]
fn a_design_is_reused_while_its_parameters_are_unchanged() {
    let mut v = Values::from_start(VARIABLES);
    // Weights no other test uses, so that no design of them is in the process's cache.
    v.set_real(BRYSON_F_MT, 2999.25);
    let before = designs();
    let a = CraneController::configured_reusing(&v, None, None).unwrap();
    assert_eq!(designs(), before + 1);
    // Parameters the design does not depend on: reused.
    v.set_real(Y_L_TARGET, 1.0);
    v.set_real(TRANSITION_TIME_Y, 5.0);
    v.set_boolean(FRICTION_FEEDFORWARD, false);
    let b = CraneController::configured_reusing(&v, None, a.design.as_ref()).unwrap();
    assert_eq!(designs(), before + 1);
    assert!(Arc::ptr_eq(design_of(&a).schedule(), design_of(&b).schedule()));
    // One it depends on: a new design, equal to one made from scratch.
    v.set_real(BRYSON_F_MC, 4400.0);
    let c = CraneController::configured_reusing(&v, None, b.design.as_ref()).unwrap();
    assert_eq!(designs(), before + 2);
    // Another instance with the same parameters gets the same design from the process's
    // recent designs; after they are forgotten, a fresh design equals it.
    let again = CraneController::configured(&v, None).unwrap();
    assert!(Arc::ptr_eq(design_of(&again).schedule(), design_of(&c).schedule()));
    assert_eq!(designs(), before + 2);
    forget_recent_designs();
    let fresh = CraneController::configured(&v, None).unwrap();
    assert_eq!(designs(), before + 3);
    assert!(!Arc::ptr_eq(design_of(&fresh).schedule(), design_of(&c).schedule()));
    let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    assert_eq!(c.schedule().unwrap().gains(&op), fresh.schedule().unwrap().gains(&op));
    assert_ne!(c.schedule().unwrap().gains(&op), a.schedule().unwrap().gains(&op));
    // -0.0 and 0.0 are different keys: "exact values" means bits.
    v.set_real(CERTIFICATE_MARGIN, -0.0);
    let d = CraneController::configured_reusing(&v, None, fresh.design.as_ref()).unwrap();
    assert!(!Arc::ptr_eq(design_of(&d), design_of(&fresh)));
}

/// A controller after some ticks of a move, with a transition under way.
fn running() -> CraneController {
    let mut v = Values::from_start(VARIABLES);
    let mut c = CraneController::configured(&v, None).unwrap();
    c.start(&Measurement::from_values(&v), 0.0);
    v.set_real(Y_L_TARGET, 1.0);
    let m = Measurement::from_values(&v);
    let Running { law, sampler } = c.running.as_mut().unwrap();
    sampler.run(0.0, 0.05, |t| {
        law.tick(&m, t, None);
    });
    c
}

fn saved(c: &CraneController) -> Vec<u8> {
    let mut w = StateWriter::default();
    c.save_state(&mut w);
    w.into_bytes()
}

#[test]
fn the_saved_state_restores_exactly_in_the_published_layout() {
    let c = running();
    let bytes = saved(&c);
    // Two references (113 bytes each), then ρ_T, ρ_C, t_0 and the next tick (the
    // offsets the forged-state tests edit), then the last tick's outputs and gains, and
    // last the four ρ of the load-moment observer, then the two integrals of the coupled
    // design's integral action, then the encoder filter's four positions and velocities,
    // then the velocity estimator's twelve states and two inputs, then the envelope's
    // requested targets, four flags, planned durations, recovery flag, saturation timer,
    // pending start and start pose, the two sliding shares, the operating point of the
    // last tick's gains, and last the hoist: its reference (113 bytes), requested target,
    // integral, planned duration, three flags, torque, saturation, l_R_ref, outside_table.
    // last tick's gains, and last the planning job (its flag, start, targets, operating
    // point, axes and two searches).
    assert_eq!(
        bytes.len(),
        2 * 113
            + 4 * 8
            + 1
            + 2 * 8
            + 2
            + 2 * 8
            + 2 * 8
            + 8 * 8
            + 3 * 8
            + 1
            + 8 * 8
            + 1
            + 4 * 8
            + 2 * 8
            + 8 * 8
            + 14 * 8
            + 2 * 8
            + 4
            + 2 * 8
            + 1
            + 8
            + 1
            + 2 * 8
            + 2 * 8
            + 2 * 8
            + (113 + 3 * 8 + 3 + 8 + 1 + 8 + 1)
            + 1
            + 8
            + 2 * 8
            + 2 * 8
            + 2
            + 2 * (2 * 8 + 5 * 8 + 2 + 8 + 2)
            + crate::tick::supervision::SAVED_NUMBERS * 8
            // The standstill: since, share, engagement, the bands, the law's torques, the
            // torques the opening blends from, the rest targets, where the brakes held, the
            // operating point, the slip flag and the phase.
            + 21 * 8
            + 1
            + 8
    );
    let law = c.running.as_ref().unwrap().law.state();
    assert_eq!(bytes[226..234], law.observers[0].rho.to_le_bytes());
    assert_eq!(bytes[250..258], 50u64.to_le_bytes());
    let v = Values::from_start(VARIABLES);
    let mut d = CraneController::configured(&v, None).unwrap();
    d.load_state(&v, 0.05, &mut StateReader::new(&bytes)).unwrap();
    let (a, b) = (c.running.as_ref().unwrap(), d.running.as_ref().unwrap());
    assert_eq!(a.law.state(), b.law.state());
    assert_eq!(a.sampler, b.sampler);
    assert_eq!(saved(&d), bytes);
}

#[test]
fn a_fault_and_its_safe_stop_survive_a_saved_state() {
    let mut c = running();
    let mut v = Values::from_start(VARIABLES);
    v.set_real(Y_L_TARGET, 1.0);
    v.set_real(MEASUREMENTS[0], 1.0);
    let Running { law, sampler } = c.running.as_mut().unwrap();
    sampler.run(0.05, 0.01, |t| {
        law.tick(&Measurement::from_values(&v), t, None);
    });
    assert!(law.state().supervision.safe_stop && law.state().supervision.faults[0] != Default::default());
    let bytes = saved(&c);
    let mut d = CraneController::configured(&v, None).unwrap();
    d.load_state(&v, 0.06, &mut StateReader::new(&bytes)).unwrap();
    assert_eq!(d.running.as_ref().unwrap().law.state(), c.running.as_ref().unwrap().law.state());
    // Written as outputs (fault_reset and fmi2Reset: tests/python/test_faults.py).
    d.write_outputs(&mut v);
    assert!(v.boolean(SAFE_STOP) && v.integer(FAULT_CODES[0]) == 3);
}

#[test]
fn each_checked_field_refuses_a_value_out_of_reach() {
    let c = running();
    // The standstill's state follows the fields (`StandstillState::save`).
    let standstill = c.running.as_ref().unwrap().law.state().standstill;
    let v = Values::from_start(VARIABLES);
    let mut d = CraneController::configured(&v, None).unwrap();
    let at = |f: usize| {
        let mut s = Saved::of(c.running.as_ref().unwrap());
        let mut fields = s.fields();
        if let Field::Numbers(name, xs) = &mut fields[f] {
            xs[0] = f64::INFINITY;
            let name = *name;
            let mut w = StateWriter::default();
            fields.iter().for_each(|field| field.write(&mut w));
            standstill.save(&mut w);
            Some((name, w.into_bytes()))
        } else {
            None
        }
    };
    // Every number of the state that a restore must bound, written here and not read
    // from the layout: a field that stops being checked drops out of the list.
    let must_check = [
        "observer state rho_T",
        "observer state rho_C",
        "torque tau_MT",
        "torque tau_MC",
        "estimate F_FT_hat",
        "estimate F_FC_hat",
        "y_L_ref",
        "phi_L_ref",
        "reference q",
        "reference qd",
        "reference force_trolley",
        "reference force_carriage",
        "reference suspension_acceleration",
        "scheduled gain",
        "scheduled gain",
        "load observer state rho",
        "integrals of the y_L and phi_L errors",
        "encoder filter positions",
        "encoder filter velocities",
        "velocity estimator state",
        "velocity estimator input",
        "envelope requested targets",
        "planned durations",
        "saturation time",
        "start pose",
        "sliding shares",
        "operating point l_R0",
        "operating point m_L",
        "hoist requested target",
        "hoist integral",
        "hoist planned duration",
        "torque tau_MH",
        "l_R_ref",
        "supervision",
    ];
    let mut checked = Vec::new();
    for f in 0..Saved::empty().fields().len() {
        let Some((name, bytes)) = at(f) else { continue };
        let err = d.load_state(&v, 0.05, &mut StateReader::new(&bytes)).unwrap_err();
        assert!(err.to_string().contains(&format!("{name} = inf")), "{err}");
        checked.push(name);
    }
    assert_eq!(checked, must_check);
    // The numbers checked with others after reading (the references' parts, the grid's
    // start): refused too, so that a new unchecked number cannot hide among them.
    for f in 0..Saved::empty().fields().len() {
        let mut s = Saved::of(c.running.as_ref().unwrap());
        let mut fields = s.fields();
        let Field::Plain(xs) = &mut fields[f] else { continue };
        xs[0] = f64::INFINITY;
        let mut w = StateWriter::default();
        fields.iter().for_each(|field| field.write(&mut w));
        standstill.save(&mut w);
        let err = d.load_state(&v, 0.05, &mut StateReader::new(&w.into_bytes())).unwrap_err();
        assert!(matches!(err, StateError::Invalid(_)), "field {f}: {err}");
    }
    // A sliding share outside [0, 1] would extrapolate the blend: refused.
    let mut s = Saved::of(c.running.as_ref().unwrap());
    s.law.sliding_share = [0.5, 1.5];
    let mut w = StateWriter::default();
    s.fields().iter().for_each(|field| field.write(&mut w));
    standstill.save(&mut w);
    let err = d.load_state(&v, 0.05, &mut StateReader::new(&w.into_bytes())).unwrap_err();
    assert!(err.to_string().contains("sliding share 1.5"), "{err}");
    // Truncated anywhere: refused as truncated.
    let bytes = saved(&c);
    for n in [0, 100, 226, 258, bytes.len() - 1] {
        assert_eq!(d.load_state(&v, 0.05, &mut StateReader::new(&bytes[..n])), Err(StateError::Truncated));
    }
    // A genuine state still restores after the refusals.
    d.load_state(&v, 0.05, &mut StateReader::new(&bytes)).unwrap();
}

#[test]
fn the_measured_operating_point_is_no_design_parameter() {
    // A Monte Carlo study draws the load-mass and rope-length measurement errors of each run:
    // they reach the controller as its inputs m_L and l_R0, which select the point of the
    // gain table but do not shape it, so every run of the study shares one design.
    let mut v = Values::from_start(VARIABLES);
    // A weight no other test uses, so that no design of it is in the process's cache.
    v.set_real(BRYSON_F_MT, 2999.625);
    let before = designs();
    let a = CraneController::configured_reusing(&v, None, None).unwrap();
    let mut previous = a.design.clone();
    for (m_l, l_r0) in [(930.0 * 1.05, 4.85 * 0.98), (930.0 * 0.95, 4.85 * 1.02), (450.0, 2.0)] {
        v.set_real(M_L, m_l);
        v.set_real(L_R0, l_r0);
        let b = CraneController::configured_reusing(&v, None, previous.as_ref()).unwrap();
        assert!(Arc::ptr_eq(design_of(&a), design_of(&b)), "m_L = {m_l}, l_R0 = {l_r0}: the design is shared");
        previous = b.design.clone();
    }
    assert_eq!(designs(), before + 1, "one design for every measured operating point");
    // A model parameter of the controller does shape it.
    let j_lx = MECHANICS[5];
    v.set_real(j_lx, 1.01 * v.real(j_lx));
    let c = CraneController::configured_reusing(&v, None, previous.as_ref()).unwrap();
    assert!(!Arc::ptr_eq(design_of(&a), design_of(&c)));
    assert_eq!(designs(), before + 2);
}
