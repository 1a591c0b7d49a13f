//! The hoist-speed bound: how fast the rope length may change with the y/b loop staying
//! stable, although its gains are scheduled on l_R and its frozen-point certificates say
//! nothing about a varying one. A slowly-varying Lyapunov argument on the linear model of
//! the crane with a varying rope (the Lagrange equations exact in l(t), docs/model-and-control.md):
//!
//!   ẋ = (A_cl(l) + l̇ E(l) + l̈ F(l)) x,
//!
//! x = [q, q̇, z] with the coupled design's state feedback and integrators at the scheduled
//! (interpolated) gains; l̇ E is the rope's Coriolis force 2 m_L l̇ φ̇_R, l̈ F the apparent
//! gravity's change (rows of M q̈ gain m_L (2 l̇ φ̇_R + l̈ φ_R) and its moments). With P(l) from
//! A_clᵀ P + P A_cl = −Q, V = xᵀ P(l) x decreases along every trajectory if
//!
//!   |l̇| λ_max(N_E) + |l̈| λ_max(N_F) < λ_min(Q),  N_E = ∂P/∂l + EᵀP + PE,  N_F = FᵀP + PF
//!
//! at every l (λ of the symmetric parts, in the Bryson-scaled coordinates of the design so
//! that the units weigh nothing). The bound is sufficient, not necessary, and covers the
//! state feedback on the design model: the observers and the drives' friction are not in it.
//!
//! The measured side, [`cycle_multiplier`], takes Floquet multipliers of hoist cycles; and
//! [`mass_cycle_multiplier`] the same for the load's mass: pick-ups and set-downs with the
//! gains scheduled on a lagging load cell's reading.

use nalgebra::{DMatrix, DVector, SMatrix};

use crate::config::Config;
use crate::design::schedule::GainSchedule;
use crate::model::OperatingPoint;

/// The bound and where it is tightest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedBound {
    /// The largest |l̇| (m/s) the argument admits at the given |l̈|, over the table.
    pub speed: f64,
    pub at: OperatingPoint,
}

const N: usize = 10;

/// A_cl, E, F at an operating point, in the scaled coordinates x = S x̃.
fn matrices(cfg: &Config, schedule: &GainSchedule, op: &OperatingPoint) -> Option<[DMatrix<f64>; 3]> {
    matrices_scheduled_at(cfg, schedule, op, op)
}

/// [`matrices`] of the plant at `op` with the gains scheduled at `scheduled` (a load cell
/// that lags behind the load's mass).
fn matrices_scheduled_at(
    cfg: &Config,
    schedule: &GainSchedule,
    op: &OperatingPoint,
    scheduled: &OperatingPoint,
) -> Option<[DMatrix<f64>; 3]> {
    let p = &cfg.model;
    let coupled = schedule.coupled.as_ref()?;
    let gains = coupled.gains(scheduled);
    let (a, b) = p.full_state_space(op)?;
    let (mass_matrix, _, _) = p.linear(op);
    let minv = mass_matrix.try_inverse()?;
    let (m, l, s) = (op.m_L, op.l_R0, p.s_L);
    // x = [y_T, φ_R, b_C, φ_L, ẏ_T, φ̇_R, ḃ_C, φ̇_L, z_y, z_φ].
    let mut acl = DMatrix::<f64>::zeros(N, N);
    for i in 0..8 {
        for j in 0..8 {
            acl[(i, j)] = a[(i, j)] - (b.row(i) * gains.k.column(j))[0];
        }
        for j in 0..2 {
            acl[(i, 8 + j)] = -(b.row(i) * gains.k_i.column(j))[0];
        }
    }
    // ż_y = y_L = y_T + l φ_R + b_C + s φ_L (if its integrator runs), ż_φ = φ_L.
    let integrators = cfg.coupled.integrators();
    if integrators[0] {
        acl[(8, 0)] = 1.0;
        acl[(8, 1)] = l;
        acl[(8, 2)] = 1.0;
        acl[(8, 3)] = s;
    } else {
        // Off: a fast decay that no multiplier or bound is set by.
        acl[(8, 8)] = -100.0;
    }
    if integrators[1] {
        acl[(9, 3)] = 1.0;
    } else {
        acl[(9, 9)] = -100.0;
    }
    // M q̈ + … + l̇ C q̇ + l̈ K₂ q: C = 2 m_L [1, l, 1, s]ᵀ on φ̇_R; K₂ from the linearised rows.
    let c = nalgebra::Vector4::new(2.0 * m, 2.0 * m * l, 2.0 * m, 2.0 * m * s);
    let k2 = SMatrix::<f64, 4, 4>::new(0.0, m, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, m, 0.0, -m, 0.0, m * s, -m, -m * s);
    let (mc, mk2) = (minv * c, minv * k2);
    let mut e = DMatrix::<f64>::zeros(N, N);
    let mut f = DMatrix::<f64>::zeros(N, N);
    for i in 0..4 {
        e[(4 + i, 5)] = -mc[i];
        for j in 0..4 {
            f[(4 + i, j)] = -mk2[(i, j)];
        }
    }
    let t = &cfg.coupled;
    // The Bryson maxima of the design (its position weights are on y_L, not y_T: the trolley's
    // scale is taken as y_L's).
    let scale = DVector::from_vec(vec![
        t.position[0],
        t.position[2],
        t.position[3],
        t.position[1],
        t.velocity[0],
        t.velocity[1],
        t.velocity[2],
        t.velocity[3],
        t.integral[0],
        t.integral[1],
    ]);
    let scaled = |x: &DMatrix<f64>| DMatrix::from_fn(N, N, |i, j| x[(i, j)] * scale[j] / scale[i]);
    Some([scaled(&acl), scaled(&e), scaled(&f)])
}

/// P of Aᵀ P + P A = −I (Kronecker form; A is Hurwitz at a certified point).
fn lyapunov(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let big = eye.kronecker(&a.transpose()) + a.transpose().kronecker(&eye);
    let rhs = DVector::from_iterator(n * n, eye.iter().map(|x| -x));
    let p = big.lu().solve(&rhs)?;
    let p = DMatrix::from_column_slice(n, n, p.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

fn largest_eigenvalue(x: &DMatrix<f64>) -> f64 {
    let sym = (x + x.transpose()) * 0.5;
    sym.symmetric_eigen().eigenvalues.max()
}

/// The speed bound over the table's masses and ropes (its grid points and cell centres) at
/// rope acceleration `acceleration`; None without the coupled design or where the argument
/// fails (acceleration alone exhausts it).
pub fn speed_bound(cfg: &Config, schedule: &GainSchedule, acceleration: f64) -> Option<SpeedBound> {
    let (rope, mass) = (cfg.rope, cfg.mass);
    let mut worst: Option<SpeedBound> = None;
    for i in 0..(2 * rope.points - 1) {
        // Grid points and cell centres; ∂P/∂l one-sided into the cell for the edges.
        let l = rope.min + (rope.max - rope.min) * i as f64 / (2 * (rope.points - 1)) as f64;
        for j in 0..mass.points {
            let op = OperatingPoint { l_R0: l, m_L: mass.value(j) };
            let [acl, e, f] = matrices(cfg, schedule, &op)?;
            let p = lyapunov(&acl)?;
            let h = 1e-4 * (rope.max - rope.min);
            let (lo, hi) = ((l - h).max(rope.min), (l + h).min(rope.max));
            let at =
                |l: f64| matrices(cfg, schedule, &OperatingPoint { l_R0: l, ..op }).and_then(|[a, _, _]| lyapunov(&a));
            let dp = (at(hi)? - at(lo)?) / (hi - lo);
            let n_e = &dp + e.transpose() * &p + &p * &e;
            let n_f = f.transpose() * &p + &p * &f;
            let (ke, kf) = (largest_eigenvalue(&n_e).max(0.0), largest_eigenvalue(&n_f).max(0.0));
            let reserve = 1.0 - acceleration * kf;
            if reserve <= 0.0 {
                return None;
            }
            let speed = if ke > 0.0 { reserve / ke } else { f64::INFINITY };
            if worst.is_none_or(|w| speed < w.speed) {
                worst = Some(SpeedBound { speed, at: op });
            }
        }
    }
    worst
}

/// The measured side: the largest Floquet multiplier |μ| of the varying-rope loop over one
/// period of a hoist cycle at load mass m_L, from the monodromy matrix Φ(period) of
/// Φ̇ = (A_cl(l) + l̇ E + l̈ F) Φ (RK4 at 5 ms: the loop's fastest modes are far inside its
/// stability region). `rope(t)` is [l, l̇, l̈] along the cycle (the tests plan a lift and the
/// lowering back with the project's transitions). Below 1, that cycle repeated forever
/// decays; frozen stability alone does not imply it.
pub fn cycle_multiplier(
    cfg: &Config,
    schedule: &GainSchedule,
    m_l: f64,
    rope: &dyn Fn(f64) -> [f64; 3],
    period: f64,
) -> Option<f64> {
    let system = |t: f64| -> Option<DMatrix<f64>> {
        let l = rope(t);
        let [a, e, f] = matrices(cfg, schedule, &OperatingPoint { l_R0: l[0], m_L: m_l })?;
        Some(a + e * l[1] + f * l[2])
    };
    largest_multiplier(&system, period)
}

/// The largest |μ| of the monodromy matrix of Φ̇ = A(t) Φ over `period` (RK4 at 5 ms or
/// finer; `A` is evaluated at the steps and their midpoints only).
fn largest_multiplier(system: &dyn Fn(f64) -> Option<DMatrix<f64>>, period: f64) -> Option<f64> {
    let h = 5e-3;
    let steps = (period / h).ceil() as usize;
    let h = period / steps as f64;
    let mut phi = DMatrix::<f64>::identity(N, N);
    for k in 0..steps {
        let t = k as f64 * h;
        let (a0, a1, a2) = (system(t)?, system(t + 0.5 * h)?, system(t + h)?);
        let k1 = &a0 * &phi;
        let k2 = &a1 * (&phi + &k1 * (0.5 * h));
        let k3 = &a1 * (&phi + &k2 * (0.5 * h));
        let k4 = &a2 * (&phi + &k3 * h);
        phi += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    Some(phi.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// The rate of mass change, measured: the largest Floquet multiplier of the loop at rope
/// length `l` whose load mass `plant_mass(t)` changes over a `period` (repeated forever)
/// while its gains are scheduled on `scheduled_mass(t)` (the load cell's reading, which lags
/// behind). The plant's mass enters its mass matrix and weight alone (its state stays
/// continuous: a load taken up or set down at rest); nothing else of the loop changes.
pub fn mass_cycle_multiplier(
    cfg: &Config,
    schedule: &GainSchedule,
    l: f64,
    plant_mass: &dyn Fn(f64) -> f64,
    scheduled_mass: &dyn Fn(f64) -> f64,
    period: f64,
) -> Option<f64> {
    let system = |t: f64| -> Option<DMatrix<f64>> {
        let (op, at) =
            (OperatingPoint { l_R0: l, m_L: plant_mass(t) }, OperatingPoint { l_R0: l, m_L: scheduled_mass(t) });
        matrices_scheduled_at(cfg, schedule, &op, &at).map(|[a, _, _]| a)
    };
    largest_multiplier(&system, period)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::variables::*;
    use crate::tick::law::Controller;

    /// A lift from `rope[1]` to `rope[0]` and the lowering back, each a planned transition of
    /// `duration`, at m_L: its multiplier.
    fn cycle(cfg: &Config, schedule: &GainSchedule, m_l: f64, rope: [f64; 2], duration: f64) -> f64 {
        use crate::tick::trajectory::Transition;
        let [lo, hi] = rope;
        let up = Transition::new(0.0, duration, &[hi, 0.0, 0.0, 0.0, 0.0], lo).unwrap();
        let down = Transition::new(duration, duration, &[lo, 0.0, 0.0, 0.0, 0.0], hi).unwrap();
        let at = |t: f64| {
            let l = if t < duration { up.evaluate(t) } else { down.evaluate(t) };
            [l[0], l[1], l[2]]
        };
        cycle_multiplier(cfg, schedule, m_l, &at, 2.0 * duration).unwrap()
    }

    /// The planner's hoist cycles (any range, the speed limit at most [`SPEED_BOUND`], the
    /// acceleration limit) decay; so do full-range cycles at four times the bound's speed, and
    /// the frozen-point argument alone would not say so: the Lyapunov bound is far below.
    #[test]
    fn the_hoists_cycles_within_the_speed_bound_decay() {
        use crate::tick::hoist::{duration, SPEED_BOUND};
        use crate::tick::trajectory::PEAK_SPEED_FACTOR;
        let mut v = fmu::Values::from_start(VARIABLES);
        v.set_boolean(HOIST, true);
        v.set_real(V_MAX_HOIST, 10.0);
        let cfg = Config::from_values(&v).unwrap();
        let h = cfg.hoist.unwrap();
        assert_eq!(h.speed_limit, SPEED_BOUND);
        let law = Controller::designed(cfg.clone(), None).unwrap();
        let schedule = law.schedule().unwrap();
        let lyapunov = speed_bound(&cfg, schedule, 0.0).unwrap();
        assert!(lyapunov.speed < 0.01 * SPEED_BOUND, "{lyapunov:?}");
        let full = [cfg.rope.min, cfg.rope.max];
        for m_l in [cfg.mass.min, cfg.mass.max] {
            for rope in [full, [2.0, 3.0]] {
                let d = duration(&h, rope[1] - rope[0], m_l, cfg.model.g, cfg.envelope.transition_share).unwrap();
                let mu = cycle(&cfg, schedule, m_l, rope, d);
                eprintln!("m_L = {m_l} kg, {rope:?} m in 2 x {d:.2} s: |mu| = {mu:.3e}");
                assert!(mu < 1e-3, "{m_l} kg, {rope:?}: {mu}");
            }
            let fast = PEAK_SPEED_FACTOR * (full[1] - full[0]) / (4.0 * SPEED_BOUND);
            let mu = cycle(&cfg, schedule, m_l, full, fast);
            eprintln!("m_L = {m_l} kg, full range at 4 x the bound (2 x {fast:.2} s): |mu| = {mu:.3e}");
            assert!(mu < 0.1, "{m_l} kg at 4 x the bound: {mu}");
        }
    }

    /// Back-to-back pick-ups and set-downs between the empty hook and the rated load, the
    /// load's mass ramping over `ramp` each time, every `period / 2`; the gains scheduled on
    /// the load cell's reading (a first-order lag of `lag`, in its periodic steady state), or
    /// on the mass itself (`lag` 0).
    fn pick_ups(cfg: &Config, schedule: &GainSchedule, l: f64, period: f64, ramp: f64, lag: f64) -> f64 {
        let (lo, hi) = (cfg.mass.min, cfg.mass.max);
        let plant = move |t: f64| {
            let t = t.rem_euclid(period);
            let half = 0.5 * period;
            let up = |x: f64| (x / ramp).clamp(0.0, 1.0);
            if t < half {
                lo + (hi - lo) * up(t)
            } else {
                hi - (hi - lo) * up(t - half)
            }
        };
        // The reading on a 0.1 ms grid over ten periods (the last one is periodic to 1e-8 for
        // periods of a second and more), kept at the 2.5 ms the integration evaluates.
        let fine = 1e-4;
        let per = (period / fine).round() as usize;
        let mut reading = plant(0.0);
        let mut kept = vec![0.0; per / 25 + 1];
        for k in 0..10 * per {
            if k >= 9 * per && (k - 9 * per).is_multiple_of(25) {
                kept[(k - 9 * per) / 25] = reading;
            }
            let target = plant(k as f64 * fine + 0.5 * fine);
            reading += (target - reading) * if lag > 0.0 { 1.0 - (-fine / lag).exp() } else { 1.0 };
        }
        *kept.last_mut().unwrap() = kept[0];
        let scheduled =
            |t: f64| if lag > 0.0 { kept[((t / 2.5e-3).round() as usize).min(kept.len() - 1)] } else { plant(t) };
        mass_cycle_multiplier(cfg, schedule, l, &plant, &scheduled, period).unwrap()
    }

    /// The rate of mass change: pick-ups and set-downs between the empty hook and the rated
    /// load, repeated forever, decay at every rope length, as fast as the load cell can report
    /// them (its 0.5 s lag) and faster (an instant load cell, the load's mass ramping in 50 ms).
    #[test]
    fn repeated_pick_ups_and_set_downs_decay_however_fast_the_load_cell_reports_them() {
        let mut v = fmu::Values::from_start(VARIABLES);
        v.set_boolean(HOIST, true);
        let cfg = Config::from_values(&v).unwrap();
        let law = Controller::designed(cfg.clone(), None).unwrap();
        let schedule = law.schedule().unwrap();
        for l in [cfg.rope.min, 4.85, cfg.rope.max] {
            for period in [1.0, 2.0, 4.0, 10.0] {
                for lag in [0.5, 0.0] {
                    let mu = pick_ups(&cfg, schedule, l, period, 0.05, lag);
                    eprintln!("l_R = {l} m, a pick-up and a set-down every {period} s, load cell lag {lag} s: |mu| = {mu:.3e}");
                    // Measured at most 0.34 (every 2 s, 8.5 m, the lagging load cell).
                    assert!(mu < 0.5, "{l} m every {period} s, lag {lag} s: {mu}");
                    if period >= 10.0 {
                        assert!(mu < 1e-5, "{l} m every {period} s, lag {lag} s: {mu}");
                    }
                }
            }
        }
    }
}
