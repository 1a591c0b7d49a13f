//! The plant's end stops through the packaged FMU (one warning per
//! contact, stable flags while both drives rest on their stops), and the runner's envelope
//! support (torque delay, envelope columns and metrics, `[expect]` verdicts).

use std::path::PathBuf;
use std::sync::{Mutex, Once};

use runner::cosim::{self, Fmus, Trace, COLUMNS};
use runner::metrics;
use runner::scenario::{self, Case, Expect, Scenario, Target, Value, Variant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fmus() -> Fmus {
    fmu_tests::require_artifacts();
    Fmus::load(&root().join("dist"), &root().join("scenarios")).expect("./package.sh builds dist/")
}

// ---------------------------------------------------------------------------------------
// The plant FMU's messages: fmi-sys forwards them to `log`, with the instance as target.

struct Capture;

static MESSAGES: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        MESSAGES.lock().unwrap().push((record.target().to_string(), record.args().to_string()));
    }
    fn flush(&self) {}
}

fn capture_messages() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        log::set_logger(&Capture).expect("no other logger in this test binary");
        log::set_max_level(log::LevelFilter::Trace);
    });
}

fn warnings_of(instance: &str, containing: &str) -> usize {
    MESSAGES.lock().unwrap().iter().filter(|(t, m)| t == instance && m.contains(containing)).count()
}

/// Both drives pushed by their full torques towards their stops (the trolley's at ±0.5 m),
/// 10 s of 1 ms steps: (flag changes of both flags, "reached its end stop" warnings, flags
/// at the end).
fn press_both(instance: &str, tau_mt: f64, tau_mc: f64) -> (usize, usize, (bool, bool)) {
    let fmu = fmu_tests::import("CranePlant");
    let mut sim = fmu_tests::new_sim(&fmu, instance);
    sim.initialise(&[("y_T_min", -0.5), ("y_T_max", 0.5)], &[]);
    sim.set("tau_MT", tau_mt);
    sim.set("tau_MC", tau_mc);
    let mut prev = (false, false);
    let mut changes = 0;
    for _ in 0..10_000 {
        sim.step(1e-3);
        let now = (sim.get_bool("end_stop_T"), sim.get_bool("end_stop_C"));
        changes += usize::from(now.0 != prev.0) + usize::from(now.1 != prev.1);
        prev = now;
    }
    (changes, warnings_of(instance, "reached its end stop"), prev)
}

#[test]
fn both_drives_on_their_stops_keep_their_flags_and_warn_once_per_contact() {
    capture_messages();
    // Before the fix these runs changed the flags 475-1115 times (the two drives took turns
    // on their stops every step), with a warning each time.
    for (i, (tau_mt, tau_mc)) in [(20.0, 5.0), (20.0, -5.0), (-20.0, 5.0), (10.0, 5.0)].into_iter().enumerate() {
        let (changes, warnings, end) = press_both(&format!("press-{i}"), tau_mt, tau_mc);
        // Each drive reaches its stop; the load's swing may lift the carriage off once.
        assert!(changes <= 6, "tau = ({tau_mt}, {tau_mc}): {changes} flag changes");
        assert!((2..=3).contains(&warnings), "tau = ({tau_mt}, {tau_mc}): {warnings} warnings");
        assert_eq!(end, (true, true), "tau = ({tau_mt}, {tau_mc}): both drives end on their stops");
    }
}

// ---------------------------------------------------------------------------------------
// The runner.

/// A short run of the 930 kg crane: a 0.2 m move in 3 s at 0.2 s, 4 s in all.
fn short_move(expect: Option<Expect>) -> Scenario {
    let mut s = scenario::find(&root().join("scenarios"), "fig8").unwrap();
    s.name = "short-move".into();
    s.duration = 4.0;
    s.variants = vec![Variant::Nominal];
    s.targets = vec![Target { t: 0.2, y_L: Some(0.2), phi_L_deg: None, l_R: None }];
    s.controller.insert("transition_time_y".into(), Value::Real(3.0));
    s.paper = Default::default();
    s.expect = expect.map(Box::new);
    s
}

fn column(trace: &Trace, name: &str) -> Vec<f64> {
    trace.extra_column(name).unwrap_or_else(|| panic!("{name} is traced: {:?}", trace.extra_names))
}

#[test]
fn a_torque_delay_gives_the_plant_the_torques_of_n_steps_before() {
    let f = fmus();
    let s = short_move(Some(Expect::default()));
    let run = |delay: usize| {
        let case = Case { name: format!("delay-{delay}"), torque_delay_steps: Some(delay), ..Default::default() };
        cosim::run(&f, &s, Some(&case), Variant::Nominal, None).unwrap()
    };
    let undelayed = run(0);
    let (tau, applied) = (undelayed.column("tau_MT"), column(&undelayed, "tau_MT_applied"));
    assert_eq!(tau, applied, "without a delay the plant gets this step's torque");
    let n = 7;
    let delayed = run(n);
    let (tau, applied) = (delayed.column("tau_MT"), column(&delayed, "tau_MT_applied"));
    let (tau_c, applied_c) = (delayed.column("tau_MC"), column(&delayed, "tau_MC_applied"));
    for k in n..tau.len() {
        assert_eq!(applied[k], tau[k - n], "trolley torque at step {k}");
        assert_eq!(applied_c[k], tau_c[k - n], "carriage torque at step {k}");
    }
    // The first n steps get the controller's initial output, all the same.
    assert!(applied[..n].iter().all(|&x| x == applied[0]));
    // The delay changes the loop: the torques differ from the undelayed run's.
    assert!(tau.iter().zip(undelayed.column("tau_MT")).any(|(a, b)| a != &b));
}

#[test]
fn an_expect_the_run_violates_is_a_fail_and_one_it_keeps_a_pass() {
    let f = fmus();
    let out = std::env::temp_dir().join(format!("envelope-runner-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let verdict = |expect: Expect| {
        let runs = runner::run_trajectory(&f, &short_move(Some(expect)), &out, None, false).unwrap();
        assert_eq!(runs.len(), 1);
        runs.into_iter().next().unwrap()
    };
    // The move saturates nothing and keeps off the stops; the load is still moving at the end.
    let kept = verdict(Expect {
        max_end_stop_time: Some(0.0),
        max_end_stop_contacts: Some(0),
        max_saturation_time: Some(0.5),
        ..Default::default()
    });
    assert_eq!(kept.verdict, Some("PASS"), "{:?}", kept.checks);
    let e = kept.envelope.as_ref().unwrap();
    assert_eq!((e.end_stop_time, e.end_stop_contacts), (Some(0.0), Some(0)));
    let violated = verdict(Expect {
        final_y_L_error_mm: Some(1e-6),
        flags: vec!["end_stop_C".into(), "no_such_output".into()],
        ..Default::default()
    });
    assert_eq!(violated.verdict, Some("FAIL"));
    let failed: Vec<&str> = violated.checks.iter().filter(|c| !c.pass).map(|c| c.what.as_str()).collect();
    assert_eq!(failed, ["final |y_L error| <= 0.000001 mm", "end_stop_C raised", "no_such_output raised"]);
    assert!(violated.checks[2].measured.contains("not in the trace"), "{:?}", violated.checks);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_scenario_without_expect_traces_the_columns_it_always_did() {
    let f = fmus();
    let trace = cosim::run(&f, &short_move(None), None, Variant::Nominal, None).unwrap();
    assert!(trace.extra_names.is_empty() && trace.extra.is_empty());
}

/// A trace with the envelope columns given, 0.1 s steps.
fn envelope_trace(columns: &[(&str, &[f64])]) -> Trace {
    let n = columns[0].1.len();
    let names: Vec<String> = columns.iter().map(|c| c.0.to_string()).collect();
    let extra = (0..n).flat_map(|k| columns.iter().map(move |c| c.1[k])).collect();
    let rows = (0..n)
        .map(|k| {
            let mut r = [0.0; COLUMNS.len()];
            r[0] = k as f64 * 0.1;
            r
        })
        .collect();
    Trace { rows, extra_names: names, extra, missing: Vec::new(), notes: Vec::new() }
}

#[test]
fn a_contact_is_counted_once_and_saturation_by_its_longest_interval() {
    let stop_t: &[f64] = &[0., 0., 1., 1., 1., 1., 0., 0., 0., 0.];
    let stop_c: &[f64] = &[0., 0., 0., 1., 1., 0., 0., 0., 0., 1.];
    let chatter: &[f64] = &[1., 0., 1., 0., 1., 0., 1., 0., 1., 0.];
    let sat: &[f64] = &[1., 1., 0., 1., 1., 1., 0., 0., 1., 0.];
    let t = envelope_trace(&[
        ("end_stop_T", stop_t),
        ("end_stop_C", stop_c),
        ("saturated_T", sat),
        ("saturated_C", chatter),
        ("target_limited", chatter),
    ]);
    let expect = Expect { flags: vec!["target_limited".into(), "recovering".into()], ..Default::default() };
    let e = metrics::envelope(&t, 0.1, &expect);
    // Time on a stop: either drive (rows 2-5 and 9); contacts: one per rising edge.
    assert!((e.end_stop_time.unwrap() - 0.5).abs() < 1e-12, "{e:?}");
    assert_eq!(e.end_stop_contacts, Some(3));
    assert!((e.saturation_T_longest.unwrap() - 0.3).abs() < 1e-12, "{e:?}");
    assert!((e.saturation_C_longest.unwrap() - 0.1).abs() < 1e-12, "{e:?}");
    assert_eq!(e.flags, vec![("target_limited".to_string(), Some(true)), ("recovering".to_string(), None)]);
    // A chattering flag counts every rise: the defect the plant's fix removes shows here.
    let chattering = envelope_trace(&[("end_stop_T", chatter), ("end_stop_C", &[0.0; 10])]);
    assert_eq!(metrics::envelope(&chattering, 0.1, &expect).end_stop_contacts, Some(5));
    let checks =
        metrics::check(&e, &Expect { max_end_stop_contacts: Some(2), max_saturation_time: Some(0.3), ..expect });
    let verdicts: Vec<(bool, &str)> = checks.iter().map(|c| (c.pass, c.what.as_str())).collect();
    assert_eq!(
        verdicts,
        [
            (false, "end-stop contacts <= 2"),
            (true, "longest saturation <= 0.3 s"),
            (true, "target_limited raised"),
            (false, "recovering raised")
        ]
    );
}

#[test]
fn every_envelope_scenario_loads_with_expectations_and_stays_out_of_the_default_set() {
    let dir = root().join("scenarios");
    let names: Vec<String> =
        scenario::available(&dir).unwrap().into_keys().filter(|n| n.starts_with(scenario::ENVELOPE_PREFIX)).collect();
    assert!(names.len() >= 7, "{names:?}");
    for n in &names {
        let s = scenario::find(&dir, n).unwrap();
        assert!(s.expect.is_some(), "{n} has an [expect]");
    }
    let delays: Vec<Option<usize>> =
        scenario::find(&dir, "envelope-torque-delay").unwrap().cases.iter().map(|c| c.torque_delay_steps).collect();
    assert!(delays.contains(&Some(20)) && delays.contains(&Some(30)), "{delays:?}");
    let sway = scenario::find(&dir, "envelope-sway").unwrap();
    assert_eq!(sway.plant.get("phi_R_0"), Some(&Value::Real(0.0523599)));
}

/// The delay margin of the sampled loop (`certificate::delay_margin`, linear) against the
/// co-simulation with the nonlinear plant and its friction: quiet at the margin, chattering
/// (torque noise above 20 Hz) two periods beyond it, on the torque-delay scenario's move,
/// for the stiff table alone (sliding_gains = false), whose margin is short.
#[test]
fn the_delay_margin_of_the_sampled_loop_predicts_where_the_co_simulation_starts_to_chatter() {
    use crane_controller::design::certificate::{self, TableFeedback};
    use crane_controller::model::OperatingPoint;
    let mut values = fmu::Values::from_start(crane_controller::interfaces::variables::VARIABLES);
    values.set_boolean(crane_controller::interfaces::variables::SLIDING_GAINS, false);
    let controller = crane_controller::CraneController::configured(&values, None).unwrap();
    let cfg = controller.config().unwrap();
    let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    let fb = TableFeedback::of(cfg).unwrap().at(&op);
    let margin = certificate::delay_margin(&cfg.model, &op, &fb, &certificate::structure(cfg), 60).unwrap();
    println!("delay margin of the stiff table at 930 kg, 4.85 m: {margin} periods of {} s", cfg.period);
    assert!((2..60).contains(&margin), "{margin}");

    let f = fmus();
    let mut s = scenario::find(&root().join("scenarios"), "envelope-torque-delay").unwrap();
    s.controller.insert("sliding_gains".into(), Value::Bool(false));
    let noise = |delay: usize, variant: Variant| {
        let case = Case { name: format!("delay-{delay}"), torque_delay_steps: Some(delay), ..Default::default() };
        let t = cosim::run(&f, &s, Some(&case), variant, None).unwrap();
        let n = ["tau_MT", "tau_MC"].map(|c| metrics::rms_above_20_hz(&t.column(c), s.step));
        println!("delay {delay} periods, {variant:?}: torque noise above 20 Hz {n:?} N.m");
        n
    };
    for variant in [Variant::Nominal, Variant::Mismatch] {
        let [t, c] = noise(margin, variant);
        assert!(t < 0.05 && c < 0.05, "quiet at the margin: {t} {c}");
        let [t, c] = noise(margin + 2, variant);
        assert!(t.max(c) > 0.3, "chatter beyond it: {t} {c}");
    }
}

/// Why friction-regime gains (`sliding_gains`, the default) and what they buy, measured on
/// the sampled loop and in the co-simulation: the stiff table's delay margin is short with
/// the drives sliding and long where they creep (the friction's creep slope damps the loop);
/// the sliding table's is long; blended by each drive's speed, with the share held through a
/// drive's reversal (`sliding_hold_time`), the 20 and 30 ms torque delays stay quiet, nominal
/// and mismatch, where the stiff table alone chatters at 20 ms; without the hold the stiff
/// rows meet the 30 ms delay at every reversal in the move.
#[test]
fn sliding_gains_keep_a_30_ms_torque_delay_quiet_where_the_stiff_table_chatters() {
    use crane_controller::design::certificate::{self, TableFeedback};
    use crane_controller::model::OperatingPoint;
    let values = fmu::Values::from_start(crane_controller::interfaces::variables::VARIABLES);
    let controller = crane_controller::CraneController::configured(&values, None).unwrap();
    let cfg = controller.config().unwrap();
    let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    let table = TableFeedback::of(cfg).unwrap();
    let s = certificate::structure(cfg);
    let margin = |fb, s: &certificate::LoopStructure| certificate::delay_margin(&cfg.model, &op, fb, s, 60).unwrap();
    let creep = cfg.creep_slopes();
    let creeping = certificate::LoopStructure { plant_slope: creep, model_slope: creep, ..s };
    let (stiff_sliding, stiff_creeping, soft) =
        (margin(&table.at(&op), &s), margin(&table.at(&op), &creeping), margin(&table.sliding_at(&op).unwrap(), &s));
    println!(
        "delay margins (periods): stiff table sliding {stiff_sliding}, creeping {stiff_creeping}; sliding table {soft}"
    );
    // Against the delays of the runs below (20 and 30 periods of 1 ms): the stiff table with
    // the drives sliding cannot carry 20 (README: 5 ms), with them creeping it carries 30
    // (README: >= 60 ms), and the sliding table carries 20 with the drives sliding (README:
    // 27 ms at this point); the runs below show what each margin means in the loop.
    assert!(stiff_sliding < 20 && stiff_creeping >= 30 && soft > 20, "{stiff_sliding} {stiff_creeping} {soft}");

    let f = fmus();
    let dir = root().join("scenarios");
    let noise = |delay: usize, variant: Variant, settings: &[(&str, Value)]| {
        let mut s = scenario::find(&dir, "envelope-torque-delay").unwrap();
        for (name, value) in settings {
            s.controller.insert(name.to_string(), *value);
        }
        let case = s.cases.iter().find(|c| c.torque_delay_steps == Some(delay)).expect("the delay's case").clone();
        let t = cosim::run(&f, &s, Some(&case), variant, None).unwrap();
        let n = ["tau_MT", "tau_MC"].map(|c| metrics::rms_above_20_hz(&t.column(c), s.step));
        println!("{delay} ms, {variant:?}, {settings:?}: torque noise above 20 Hz {n:?} N.m");
        n
    };
    for variant in [Variant::Nominal, Variant::Mismatch] {
        for delay in [20, 30] {
            let [t, c] = noise(delay, variant, &[]);
            assert!(t < 0.1 && c < 0.1, "sliding gains at {delay} ms: {t} {c}");
        }
        let [t, c] = noise(20, variant, &[("sliding_gains", Value::Bool(false))]);
        assert!(t.max(c) > 0.3, "the stiff table alone at 20 ms: {t} {c}");
        let [t, c] = noise(30, variant, &[("sliding_hold_time", Value::Real(0.0))]);
        assert!(t.max(c) > 0.1, "sliding gains without the hold at 30 ms: {t} {c}");
    }
}

/// The sliding table at heavy loads (`bryson_s_heavy_mass`, `bryson_s_heavy_exponent`): with
/// the same carriage force maximum throughout its delay margin is shortest at 2000 kg, where a
/// 30 ms torque delay ends in a cycle at the torque limits that never stops (2 m rope, nominal
/// and mismatch); with the maximum falling as 1 / m_L above 1000 kg the margin is back at the
/// light loads' and the load comes to rest with the torques still. (Both carry a 6 Hz
/// oscillation during the move at this delay: README, the delay margin.)
#[test]
fn the_sliding_table_softened_at_heavy_loads_brings_a_30_ms_delay_to_rest_at_2000_kg() {
    use crane_controller::design::certificate::{self, TableFeedback};
    use crane_controller::model::OperatingPoint;
    let heavy = OperatingPoint { l_R0: 2.0, m_L: 2000.0 };
    let light = OperatingPoint { l_R0: 2.0, m_L: 930.0 };
    let margins = |exponent: Option<f64>| {
        let mut values = fmu::Values::from_start(crane_controller::interfaces::variables::VARIABLES);
        if let Some(e) = exponent {
            values.set_real(crane_controller::interfaces::variables::BRYSON_S_HEAVY_EXPONENT, e);
        }
        let controller = crane_controller::CraneController::configured(&values, None).unwrap();
        let cfg = controller.config().unwrap();
        let table = TableFeedback::of(cfg).unwrap();
        [heavy, light].map(|op| {
            certificate::delay_margin(
                &cfg.model,
                &op,
                &table.sliding_at(&op).unwrap(),
                &certificate::structure(cfg),
                60,
            )
            .unwrap()
        })
    };
    let ([soft_heavy, soft_light], [even_heavy, even_light]) = (margins(None), margins(Some(0.0)));
    println!(
        "sliding table delay margins (periods) at 2000 / 930 kg, 2 m: softened {soft_heavy} / {soft_light}, not {even_heavy} / {even_light}"
    );
    assert_eq!(soft_light, even_light, "light loads keep their table");
    assert!(even_heavy < even_light && soft_heavy >= soft_light, "{soft_heavy} {even_heavy} {soft_light}");

    let f = fmus();
    // The torques' peak-to-peak swing over the last 10 s of the run, trolley and carriage.
    let swing_at_rest = |variant: Variant, settings: &[(&str, Value)]| {
        let mut s = scenario::find(&root().join("scenarios"), "envelope-torque-delay").unwrap();
        s.plant.insert("m_L".into(), Value::Real(heavy.m_L));
        s.plant.insert("l_R0".into(), Value::Real(heavy.l_R0));
        for (name, value) in settings {
            s.controller.insert(name.to_string(), *value);
        }
        let case = s.cases.iter().find(|c| c.torque_delay_steps == Some(30)).expect("the 30 ms case").clone();
        let t = cosim::run(&f, &s, Some(&case), variant, None).unwrap();
        let swing = final_swings(&t, s.step, ["tau_MT", "tau_MC"]);
        println!("2000 kg, 2 m, 30 ms, {variant:?}, {settings:?}: torque swing in the last 10 s {swing:?} N.m");
        swing
    };
    for variant in [Variant::Nominal, Variant::Mismatch] {
        let [t, c] = swing_at_rest(variant, &[]);
        // The mismatch plant's encoder counts leave a jitter below 0.1 N.m.
        assert!(t < 0.5 && c < 0.5, "softened: {t} {c}");
        let [t, c] = swing_at_rest(variant, &[("bryson_s_heavy_exponent", Value::Real(0.0))]);
        assert!(t > 10.0 || c > 5.0, "not softened: {t} {c}");
    }
}

/// The peak-to-peak swing of each column over the last [`metrics::HOLD_WINDOW`] of a run
/// sampled at `step` (the `max_final_torque_swing` figure).
fn final_swings<const N: usize>(t: &Trace, step: f64, columns: [&str; N]) -> [f64; N] {
    columns.map(|c| metrics::final_swing(&t.column(c), step, metrics::HOLD_WINDOW))
}

/// A held tilt on the mismatch plant's encoders (0.1 mm / 0.01°): with the pull towards the
/// counts alone the law saw up to half a count of error at rest and y_T and b_C each
/// toggled by one count at 1.2 Hz (torques 0.51 / 0.20 N·m peak to peak, φ_L 0.0034°); with
/// the counts known (`encoder_resolution_*`, set in the scenario) the positions between
/// counts stay where the measured velocities put them and the hold is still.
#[test]
fn knowing_the_encoder_counts_stills_a_held_tilt() {
    let f = fmus();
    let hold = |counts_known: bool| {
        let mut s = scenario::find(&root().join("scenarios"), "envelope-tilt-930").unwrap();
        assert!(
            s.controller.contains_key("encoder_resolution_position"),
            "the scenario tells the controller its counts"
        );
        if !counts_known {
            for name in ["encoder_resolution_position", "encoder_resolution_angle"] {
                s.controller.insert(name.into(), Value::Real(0.0));
            }
        }
        let t = cosim::run(&f, &s, None, Variant::Mismatch, None).unwrap();
        let [tau_t, tau_c, phi_l] = final_swings(&t, s.step, ["tau_MT", "tau_MC", "phi_L"]);
        println!(
            "held tilt, mismatch, counts known {counts_known}: last 10 s peak to peak tau {tau_t:.3} / {tau_c:.3} N.m, phi_L {:.5} deg",
            phi_l.to_degrees()
        );
        [tau_t, tau_c, phi_l.to_degrees()]
    };
    let [t, c, phi] = hold(true);
    assert!(t < 0.2 && c < 0.05 && phi < 0.0005, "counts known: {t} {c} {phi}");
    let [t, c, phi] = hold(false);
    assert!(t > 0.3 && c > 0.1 && phi > 0.002, "pull alone: {t} {c} {phi}");
}

/// sliding_gains at a held tilt: the sliding rows at creep make a loop that is not stable at
/// rest, and on the move's speed scale its own small cycle keeps them (fig6's 6° hold,
/// mismatch, a cycle of about ±0.1°); on the rest scale (`sliding_rest_velocity`) the hold is
/// as still as the default's.
#[test]
fn sliding_gains_hold_a_tilt_without_a_cycle() {
    let f = fmus();
    let hold_error = |rest_velocity: Option<f64>| {
        let mut s = scenario::find(&root().join("scenarios"), "fig6").unwrap();
        if let Some(v) = rest_velocity {
            s.controller.insert("sliding_rest_velocity".into(), Value::Real(v));
        }
        let case = s.cases.iter().find(|c| c.name == "observer").expect("the observer case").clone();
        let t = cosim::run(&f, &s, Some(&case), Variant::Mismatch, None).unwrap();
        let (time, e) = (t.column("t"), t.column("e_phi"));
        // The last 10 s of the 6° hold (the target returns to 0 at 65 s).
        let worst =
            time.iter().zip(&e).filter(|(t, _)| (55.0..65.0).contains(*t)).map(|(_, e)| e.abs()).fold(0.0, f64::max);
        println!(
            "fig6 mismatch, sliding_gains, rest velocity {rest_velocity:?}: |phi_L error| in 55-65 s {:.4} deg",
            worst.to_degrees()
        );
        worst.to_degrees()
    };
    assert!(hold_error(None) < 0.01);
    assert!(hold_error(Some(0.001)) > 0.05);
}

fn sine(f: f64, t: f64) -> f64 {
    (std::f64::consts::TAU * f * t).sin()
}

/// A trace of `duration` s at 1 ms with only the commanded torques set, as functions of time.
fn torque_trace(duration: f64, tau_mt: &dyn Fn(f64) -> f64, tau_mc: &dyn Fn(f64) -> f64) -> Trace {
    let col = |name: &str| COLUMNS.iter().position(|c| *c == name).unwrap();
    let rows = (0..(duration * 1e3).round() as usize)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut r = [0.0; COLUMNS.len()];
            r[0] = t;
            r[col("tau_MT")] = tau_mt(t);
            r[col("tau_MC")] = tau_mc(t);
            r
        })
        .collect();
    Trace { rows, extra_names: Vec::new(), extra: Vec::new(), missing: Vec::new(), notes: Vec::new() }
}

/// The one check of `expect` on a synthetic trace at 1 ms steps: its verdict and the
/// torque figure it checked.
fn only_check(t: &Trace, expect: &Expect, figure: fn(&metrics::Envelope) -> [f64; 2]) -> (bool, [f64; 2]) {
    let e = metrics::envelope(t, 1e-3, expect);
    (metrics::check(&e, expect)[0].pass, figure(&e))
}

/// The torque-noise check: a 35 Hz torque ripple (the delayed loop's chatter) at 1 ms steps
/// fails a limit it exceeds on either drive, a slow torque swing of the same amplitude
/// (a move) passes.
#[test]
fn torque_chatter_above_20_hz_fails_the_noise_check_and_a_slow_swing_passes() {
    let trace = |f_t: f64, f_c: f64, amplitude: f64| {
        torque_trace(10.0, &|t| amplitude * sine(f_t, t), &|t| amplitude * sine(f_c, t))
    };
    let expect = Expect { max_torque_noise: Some([0.3, 0.1]), ..Default::default() };
    let verdict = |t: &Trace| only_check(t, &expect, |e| e.torque_noise);
    // 1 N·m at 35 Hz: rms 0.71 N·m above 20 Hz.
    let (pass, noise) = verdict(&trace(35.0, 0.5, 1.0));
    assert!(!pass && (noise[0] - 0.5f64.sqrt()).abs() < 0.03 && noise[1] < 0.01, "{noise:?}");
    let (pass, noise) = verdict(&trace(0.5, 35.0, 1.0));
    assert!(!pass && noise[1] > 0.6, "the carriage alone: {noise:?}");
    let (pass, noise) = verdict(&trace(0.5, 0.5, 1.0));
    assert!(pass && noise[0] < 0.01 && noise[1] < 0.01, "{noise:?}");
}

/// The swing check at rest: a hunt of 0.5 N·m at 0.5 Hz through the last 10 s fails it with
/// its peak to peak, a move that ends before them and a torque held at a level pass, and the
/// carriage is checked on its own.
#[test]
fn a_hunting_hold_fails_the_swing_check_and_a_still_one_passes() {
    let trace = |tau_mt: &dyn Fn(f64) -> f64, tau_mc: &dyn Fn(f64) -> f64| torque_trace(30.0, tau_mt, tau_mc);
    let expect = Expect { max_final_torque_swing: Some([0.2, 0.05]), ..Default::default() };
    let verdict = |t: &Trace| only_check(t, &expect, |e| e.final_torque_swing);
    let moving_until = |end: f64| move |t: f64| if t < end { 5.0 * sine(0.5, t) } else { 0.0 };
    let hunt = |t: f64| 0.25 * sine(0.5, t);
    let (pass, swing) = verdict(&trace(&|t| 3.9 + moving_until(15.0)(t) + hunt(t), &|_| 3.9));
    assert!(!pass && (swing[0] - 0.5).abs() < 0.01 && swing[1] == 0.0, "{swing:?}");
    let (pass, swing) = verdict(&trace(&moving_until(15.0), &|t| 3.9 + 0.1 * sine(1.2, t)));
    assert!(!pass && swing[0] == 0.0 && (swing[1] - 0.2).abs() < 0.01, "the carriage alone: {swing:?}");
    let (pass, swing) = verdict(&trace(&moving_until(19.0), &|_| 3.9));
    assert!(pass && swing == [0.0, 0.0], "{swing:?}");
}

/// The oscillation check: a 6 Hz burst of 1 N·m for 3 s on a trolley torque that otherwise
/// moves slowly (a lightly damped loop on a move) fails it with the burst's rms over 2 s, a
/// 35 Hz ripple (chatter, the noise check's) and a 0.5 Hz swing (a move's torques) do not
/// count, and the carriage is checked on its own.
#[test]
fn a_few_hertz_on_a_move_fails_the_oscillation_check_and_chatter_or_a_slow_swing_do_not() {
    let trace = |tau_mt: &dyn Fn(f64) -> f64, tau_mc: &dyn Fn(f64) -> f64| torque_trace(20.0, tau_mt, tau_mc);
    let expect = Expect { max_torque_oscillation: Some([0.3, 0.3]), ..Default::default() };
    let verdict = |t: &Trace| only_check(t, &expect, |e| e.torque_oscillation);
    let burst = |t: f64| if (5.0..8.0).contains(&t) { sine(6.0, t) } else { 0.0 };
    let slow = |t: f64| 5.0 * sine(0.5, t);
    let (pass, osc) = verdict(&trace(&|t| slow(t) + burst(t), &|_| 0.0));
    assert!(!pass && (osc[0] - 0.5f64.sqrt()).abs() < 0.05 && osc[1] == 0.0, "{osc:?}");
    let (pass, osc) = verdict(&trace(&|_| 0.0, &burst));
    assert!(!pass && osc[1] > 0.6, "the carriage alone: {osc:?}");
    let (pass, osc) = verdict(&trace(&|t| slow(t) + sine(35.0, t), &|t| sine(35.0, t)));
    assert!(pass && osc[0] < 0.1 && osc[1] < 0.1, "{osc:?}");
}
