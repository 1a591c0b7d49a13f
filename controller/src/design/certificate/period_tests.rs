//! Every task period from 1 to 20 ms yields a certified loop (`feedback_design`): the
//! continuous design where its sampled loop holds, the sampled plant's design beyond.

use fmu::Values;

use crate::config::{Config, FeedbackDesign, Log};
use crate::interfaces::variables::*;
use crate::tick::law::Controller;

struct Collect(std::cell::RefCell<Vec<String>>);

impl Log for Collect {
    fn design(&self, message: &str) {
        self.0.borrow_mut().push(message.to_string());
    }
    fn warn(&self, _: &str) {}
}

/// The design's log, or its refusal.
fn designed(setup: &dyn Fn(&mut Values)) -> Result<Vec<String>, String> {
    let mut v = Values::from_start(VARIABLES);
    setup(&mut v);
    let log = Collect(Default::default());
    Controller::designed(Config::from_values(&v).unwrap(), Some(&log)).map_err(|e| e.to_string())?;
    Ok(log.0.into_inner())
}

const SAMPLED: &str = "designed for the plant sampled at T_s";

/// With the default `auto`, both designs are certified at every period of a PLC's cyclic
/// tasks (the encoders-only loop of fig8-encoders up to 2 ms); at 1 ms the continuous design is taken
/// (today's gains, bit for bit), at 20 ms the coupled one is refused and the sampled plant's
/// design certified, and the log says so (the paper's softer per-axis design holds in
/// continuous time up to 20 ms). `discrete` certifies at each period on its own.
#[test]
fn every_period_from_1_to_20_ms_is_certified() {
    for design in [0, 1] {
        for estimated in [false, true] {
            if estimated && design == 0 {
                continue;
            }
            for period in [1e-3, 2e-3, 4e-3, 5e-3, 8e-3, 10e-3, 20e-3] {
                let setup = |feedback_design: FeedbackDesign| {
                    move |v: &mut Values| {
                        v.set_enumeration(DESIGN, design);
                        v.set_real(T_S, period);
                        v.set_enumeration(FEEDBACK_DESIGN, feedback_design as i32);
                        if estimated {
                            v.set_enumeration(VELOCITY_SOURCE, 1);
                            v.set_real(CERTIFICATE_FRICTION, 1.2);
                        }
                    }
                };
                let case = format!("design {design}, estimated {estimated}, T_s = {period}");
                let auto = designed(&setup(FeedbackDesign::Auto));
                // The encoders-only loop (the Kalman filter's velocities) holds at rest up to
                // 2 ms: beyond, its rest loop hunts (a known limit, docs/validation.md), which
                // is not the period's nominal failure, so auto does not change the design.
                if estimated && period > 2e-3 {
                    let refused = auto.expect_err(&case);
                    assert!(refused.contains("the loop at rest hunts"), "{case}: {refused}");
                    continue;
                }
                let auto = auto.unwrap_or_else(|e| panic!("{case}: {e}"));
                let sampled = auto.iter().any(|m| m.contains(SAMPLED));
                println!("{case}: auto takes the {} design", if sampled { "sampled" } else { "continuous" });
                if period == 1e-3 {
                    assert!(!sampled, "{case}: {auto:?}");
                }
                if period == 20e-3 && design == 1 {
                    assert!(auto
                        .iter()
                        .any(|m| m.contains("feedback_design = auto: the continuous design is refused")));
                }
                // The sampled design on its own, without the error integrators (with them its
                // loop at rest hunts: the next test).
                let discrete = designed(&|v: &mut Values| {
                    setup(FeedbackDesign::Discrete)(v);
                    v.set_boolean(INTEGRAL_ACTION, false);
                })
                .unwrap_or_else(|e| panic!("{case}: {e}"));
                assert!(discrete.iter().any(|m| m.contains(SAMPLED)), "{case}: {discrete:?}");
            }
        }
    }
}

/// Why `auto` leaves the φ_L integrator out where it takes the sampled design: with it the
/// loop at rest (the drives held by their friction, its creep slope) hunts, refused by the
/// certificate's rest-loop check; the refusal says so, and auto's log names it.
#[test]
fn the_sampled_design_with_the_integrator_hunts_at_rest_and_auto_leaves_it_out() {
    let setup = |feedback_design: FeedbackDesign| {
        move |v: &mut Values| {
            v.set_real(T_S, 10e-3);
            v.set_enumeration(FEEDBACK_DESIGN, feedback_design as i32);
        }
    };
    let refused = designed(&setup(FeedbackDesign::Discrete)).unwrap_err();
    assert!(refused.contains("the loop at rest hunts") && refused.contains(SAMPLED), "{refused}");
    let auto = designed(&setup(FeedbackDesign::Auto)).unwrap();
    assert!(auto.iter().any(|m| m.contains("without the error integrators")), "{auto:?}");
}

/// `auto` changes the design only for the period: a configuration refused at 1 ms for its
/// weights (a too stiff y_L integrator, whose loop at rest hunts) is refused as with
/// `continuous`, not rescued by the sampled design without integrators.
#[test]
fn auto_keeps_a_refusal_that_is_not_the_periods() {
    let stiff = |feedback_design: FeedbackDesign| {
        move |v: &mut Values| {
            v.set_boolean(INTEGRAL_Y_L, true);
            v.set_real(BRYSON_INT_Y_L, 1e-4);
            v.set_enumeration(FEEDBACK_DESIGN, feedback_design as i32);
        }
    };
    let auto = designed(&stiff(FeedbackDesign::Auto)).unwrap_err();
    assert_eq!(auto, designed(&stiff(FeedbackDesign::Continuous)).unwrap_err());
    assert!(!auto.contains("the nominal loop"), "{auto}");
}
