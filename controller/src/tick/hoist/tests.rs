use super::*;
use crate::interfaces::variables::*;
use crate::tick::law::Controller;
use crane_interface::HoistDrive;

fn hoisting_values() -> fmu::Values {
    let mut v = fmu::Values::from_start(VARIABLES);
    v.set_boolean(HOIST, true);
    v
}

fn config() -> Config {
    Config::from_values(&hoisting_values()).unwrap()
}

/// The hoist of a point-mass crane hanging still (φ_R = 0), its equation written again here
/// with the plant's friction law: (J_MH k_GH² + m) l̈ = m g − F_MH − d_H l̇ − F_FH(l̇).
/// `plant_mass` and `plant_drive` may differ from the controller's. Returns the largest and
/// the last |l − l_ref|, the largest |τ_MH| and the largest |l̇|.
fn run(cfg: &Config, plant_mass: f64, plant_drive: HoistDrive, from: f64, to: f64, seconds: f64) -> [f64; 4] {
    let h = cfg.hoist.unwrap();
    let friction = plant_drive.friction(h.friction.regularisation_velocity);
    let inertia = plant_drive.J_MH * plant_drive.k_GH * plant_drive.k_GH + plant_mass;
    let (g, dt, m_measured) = (cfg.model.g, cfg.period, 930.0);
    let mut st = HoistState::start(from, from);
    let (mut l, mut v) = (from, 0.0f64);
    let (mut worst, mut last, mut torque, mut speed) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let substeps = 10;
    for k in 0..(seconds / dt).round() as usize {
        let t = k as f64 * dt;
        let w = st.reference(cfg, &h, to, m_measured, t, false, None);
        let out = st.control(&h, &w, (0.0, 0.0), (l, v), m_measured, g, dt);
        last = (l - w[0]).abs();
        worst = worst.max(last);
        torque = torque.max(out.torque.abs());
        speed = speed.max(v.abs());
        let force = out.torque * plant_drive.k_GH;
        // Semi-implicit Euler substeps over the held torque.
        let step = dt / substeps as f64;
        for _ in 0..substeps {
            let a = (plant_mass * g - force - plant_drive.d_H * v - friction.force(v)) / inertia;
            v += step * a;
            l += step * v;
        }
    }
    [worst, last, torque, speed]
}

#[test]
fn the_hoist_follows_a_lift_and_a_lowering_within_its_limits() {
    let cfg = config();
    let h = cfg.hoist.unwrap();
    for (from, to) in [(6.0, 3.0), (2.0, 8.0)] {
        let [worst, last, torque, speed] = run(&cfg, 930.0, h.drive, from, to, 20.0);
        // The model is the plant's: the feedback sees only the sampling and the friction's
        // regularisation; the tracking error stays sub-millimetre and settles.
        assert!(worst < 5e-4, "{from} -> {to}: max error {worst} m");
        assert!(last < 1e-5, "{from} -> {to}: final error {last} m");
        // Within the share of the torque limit the planner allows, and the speed limit.
        assert!(torque < cfg.envelope.transition_share * 200.0 + 1.0, "{from} -> {to}: {torque} N.m");
        assert!(speed <= h.speed_limit * 1.001, "{from} -> {to}: {speed} m/s");
    }
}

#[test]
fn the_integrator_takes_up_a_heavier_load_and_more_friction_than_modelled() {
    let cfg = config();
    let h = cfg.hoist.unwrap();
    let drive = HoistDrive {
        F_coulomb_H: 2.0 * h.drive.F_coulomb_H,
        F_static_H: 2.0 * h.drive.F_static_H,
        J_MH: 1.3 * h.drive.J_MH,
        ..h.drive
    };
    let [worst, last, _, _] = run(&cfg, 1.1 * 930.0, drive, 6.0, 3.0, 25.0);
    // 93 kg more than measured: 912 N the feedforward misses, taken by k_p at first
    // (912 N / k_p, 1.7 mm at ω_H = 12/s), then by the integrator.
    let k_p = gains(&h, 930.0)[0];
    assert!(worst < 1.5 * 0.1 * 930.0 * cfg.model.g / k_p, "max error {worst} m");
    // At rest the doubled static friction holds the drum within a band of a fraction of a
    // millimetre (stick: the integrator winds up to the breakaway force).
    assert!(last < 5e-4, "final error {last} m");
}

#[test]
fn transitions_keep_to_the_speed_acceleration_and_torque_limits() {
    let cfg = config();
    let h = cfg.hoist.unwrap();
    let g = cfg.model.g;
    for (distance, m_l) in [(0.1, 930.0), (3.0, 930.0), (6.0, 50.0), (7.5, 2000.0)] {
        let d = duration(&h, distance, m_l, g, cfg.envelope.transition_share).unwrap();
        assert!(d >= h.transition_time);
        assert!(PEAK_SPEED_FACTOR * distance / d <= h.speed_limit * (1.0 + 1e-12));
        assert!(PEAK_ACCELERATION_FACTOR * distance / (d * d) <= h.acceleration_limit * (1.0 + 1e-12));
        // The peak lifting force of the feedforward within the share of the limit.
        let peak = m_l * g
            + hoisted_mass(&h, m_l) * PEAK_ACCELERATION_FACTOR * distance / (d * d)
            + h.drive.d_H * PEAK_SPEED_FACTOR * distance / d
            + h.drive.F_static_H;
        assert!(
            peak <= cfg.envelope.transition_share * h.force_limit * (1.0 + 1e-9),
            "{distance} m, {m_l} kg: {peak} N"
        );
    }
    // A load the hoist cannot lift within the share is refused.
    let too_heavy = cfg.envelope.transition_share * h.force_limit / g;
    assert_eq!(duration(&h, 1.0, too_heavy, g, cfg.envelope.transition_share), None);
}

#[test]
fn rope_targets_are_clamped_to_the_hoists_range() {
    let cfg = config();
    let h = cfg.hoist.unwrap();
    for (target, expect) in [(0.2, h.rope[0]), (20.0, h.rope[1]), (f64::NAN, 5.0)] {
        let mut st = HoistState::start(5.0, 5.0);
        st.reference(&cfg, &h, target, 930.0, 0.0, false, None);
        assert_eq!(st.reference.target(), expect, "{target}");
    }
}

#[test]
fn the_hoist_holds_the_measured_rope_at_start_and_moves_on_a_change_of_target() {
    let cfg = config();
    let h = cfg.hoist.unwrap();
    let mut st = HoistState::start(6.0, 4.85);
    let w = st.reference(&cfg, &h, 4.85, 930.0, 0.5, false, None);
    assert_eq!((w, st.reference.target()), ([6.0, 0.0, 0.0, 0.0, 0.0], 6.0));
    st.reference(&cfg, &h, 3.0, 930.0, 1.0, false, None);
    assert_eq!(st.reference.target(), 3.0);
    assert!(st.reference.moving(1.5));
}

#[test]
fn the_table_spans_the_hoists_reach() {
    let cfg = config();
    let h = cfg.hoist.unwrap();
    assert_eq!((cfg.mass.min, cfg.mass.max), (h.drive.m_hook, 2000.0));
    assert_eq!((cfg.rope.min, cfg.rope.max), (1.0, 8.5));
    // Without the hoist, the table is today's.
    let fixed = Config::from_values(&fmu::Values::from_start(VARIABLES)).unwrap();
    assert!(fixed.hoist.is_none());
    assert_eq!((fixed.mass.min, fixed.mass.max, fixed.rope.min, fixed.rope.max), (400.0, 2000.0, 2.0, 8.0));
    assert_eq!((fixed.mass.points, fixed.rope.points), (9, 7));
}

/// A log that counts warnings.
#[derive(Default)]
struct Count(std::cell::Cell<usize>, std::cell::RefCell<String>);

impl Log for Count {
    fn design(&self, _: &str) {}
    fn warn(&self, message: &str) {
        self.0.set(self.0.get() + 1);
        *self.1.borrow_mut() = message.to_string();
    }
}

#[test]
fn outside_the_table_every_move_is_refused_held_flagged_and_reported_once() {
    // The load is set down in one tick below: the supervision would take that for a load-cell
    // fault and keep the last trusted mass; this test is about the refusal alone.
    let mut cfg = config();
    cfg.supervision.enabled = false;
    let mut law = Controller::designed(cfg.clone(), None).unwrap();
    let log = Count::default();
    // A rated load read 3 % high: on the table's edge, within what its certificate covers
    // (robust_m_L = 20 %): no refusal.
    assert!(!beyond_certified(&cfg, &crate::model::OperatingPoint { l_R0: 5.0, m_L: 2060.0 }));
    assert!(!beyond_certified(&cfg, &crate::model::OperatingPoint { l_R0: 8.7, m_L: 40.5 }));
    // 2500 kg: beyond the rated load m_L_max = 2000 kg by more than 20 %.
    let mut m = crate::config::Measurement {
        q: [0.0; 4],
        qd: [0.0; 4],
        op: crate::model::OperatingPoint { l_R0: 5.0, m_L: 2500.0 },
        targets: [0.0, 0.0],
    };
    law.set_hoist_input(HoistInput { rope_speed: 0.0, target: 5.0 });
    law.start(&m, 0.0);
    m.targets = [2.0, 0.05];
    law.set_hoist_input(HoistInput { rope_speed: 0.0, target: 3.0 });
    for k in 0..2000 {
        let out = law.tick(&m, k as f64 * 1e-3, Some(&log));
        assert!(out.hoist.outside_table, "tick {k}");
        assert_eq!((out.y_l_ref, out.phi_l_ref, out.hoist.rope_reference), (0.0, 0.0, 5.0), "tick {k}");
    }
    assert_eq!(log.0.get(), 1, "{}", log.1.borrow());
    assert!(log.1.borrow().contains("refused"), "{}", log.1.borrow());
    // Back inside (the load set down), the moves that were asked for start.
    m.op.m_L = 930.0;
    let out = law.tick(&m, 2.0, Some(&log));
    assert!(!out.hoist.outside_table);
    let later = law.tick(&m, 4.0, Some(&log));
    assert!(later.y_l_ref > 0.0 && later.hoist.rope_reference < 5.0, "{later:?}");
}

#[test]
fn without_the_hoist_the_law_is_unchanged_and_reports_the_measured_rope() {
    // hoist = false: the hoist's parameters are not read and the outputs show no hoist.
    let mut v = fmu::Values::from_start(VARIABLES);
    v.set_real(L_R_MIN, 50.0); // inconsistent with l_R_max, but unused without the hoist
    let cfg = Config::from_values(&v).unwrap();
    let mut law = Controller::designed(cfg, None).unwrap();
    let m = crate::config::Measurement {
        q: [0.0; 4],
        qd: [0.0; 4],
        op: crate::model::OperatingPoint { l_R0: 4.85, m_L: 930.0 },
        targets: [1.0, 0.0],
    };
    law.start(&m, 0.0);
    law.set_hoist_input(HoistInput { rope_speed: 0.3, target: 2.0 });
    let out = law.tick(&m, 0.001, None);
    assert_eq!(out.hoist, HoistOutput { rope_reference: 4.85, ..Default::default() });
}
