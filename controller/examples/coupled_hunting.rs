//! The coupled design's hunting at rest, measured: the loop linearised with an extra
//! viscous term σ on one drive (the friction law's describing function N_F(V) at the
//! velocity amplitude V), the rightmost pole over σ, with and without the integrators.
//!
//!     cargo run --release -p controller --example coupled_hunting

use crane_controller::config::CoupledTuning;
use crane_controller::design::coupled;
use crane_controller::design::rest_loop;
use crane_controller::interfaces::variables::VARIABLES;
use crane_controller::model::{ModelParameters, OperatingPoint};
use crane_controller::CraneController;
use fmu::Values;
use nalgebra::DMatrix;

fn rightmost(a: &DMatrix<f64>) -> nalgebra::Complex<f64> {
    a.complex_eigenvalues().iter().copied().fold(nalgebra::Complex::new(f64::NEG_INFINITY, 0.0), |m, z| {
        if z.re > m.re {
            z
        } else {
            m
        }
    })
}

fn main() {
    let mut v = Values::from_start(VARIABLES);
    v.set_enumeration(crane_controller::interfaces::variables::DESIGN, 1);
    v.set_boolean(crane_controller::interfaces::variables::INTEGRAL_ACTION, true);
    v.set_boolean(crane_controller::interfaces::variables::LOAD_MOMENT_OBSERVER, false);
    let c = CraneController::configured(&v, None).expect("coupled design");
    let cfg = c.config().unwrap().clone();
    let op = OperatingPoint { l_R0: 4.85, m_L: 930.0 };
    let p = cfg.model;
    let with = CoupledTuning { integral_y_l: true, ..cfg.coupled };
    let phi_only = CoupledTuning { integral_y_l: false, ..with };
    let without = CoupledTuning { integral_action: false, ..with };
    let variants = [("both", &with), ("phi_L only", &phi_only), ("none", &without)];
    encoder_steps(&p, &op, &phi_only);
    scan_pairs(&p, &op, &phi_only);
    scan(&p, &op, &phi_only);
    println!("rightmost pole (rad/s) with σ on one drive, the other drive free (σ = 0)");
    let mut head = format!("{:>10}", "σ N.s/m");
    for axis in ["T", "C"] {
        for (name, _) in variants {
            head += &format!(" {:>18}", format!("{axis}: {name}"));
        }
    }
    println!("{head}");
    for e in 0..=28 {
        let sigma = 10f64.powf(e as f64 * 0.25);
        let mut row = format!("{sigma:>10.0}");
        for axis in 0..2 {
            let s = if axis == 0 { [sigma, 0.0] } else { [0.0, sigma] };
            for (_, t) in variants {
                let r = rightmost(&rest_loop::coupled_closed_loop(&p, &op, t, s).expect("coupled lqr"));
                row += &format!(" {:>18}", format!("{:+.3}{:+.3}i", r.re, r.im.abs()));
            }
        }
        println!("{row}");
    }
}

/// The weights' effect on the loop with the trolley held (σ_T large) and at the nominal
/// friction's σ₀: one Bryson maximum scaled at a time.
pub fn scan(p: &ModelParameters, op: &OperatingPoint, base: &CoupledTuning) {
    println!(
        "\nweight scan, phi_L integrator only: rightmost pole at σ_T = 3.5e5, 5.25e5, 1e7 (carriage free), and σ = 0"
    );
    let names = ["y_L", "phi_L", "phi_R", "b_C", "v_T", "omega_R", "v_C", "omega_L", "F_MT", "F_MC", "int_phi_L"];
    for (i, name) in names.iter().enumerate() {
        for k in [0.25, 0.5, 1.0, 2.0, 4.0] {
            let mut t = *base;
            match i {
                0..=3 => t.position[i] *= k,
                4..=7 => t.velocity[i - 4] *= k,
                8 | 9 => t.force[i - 8] *= k,
                _ => t.integral[1] *= k,
            }
            let mut row = format!("{name:>10} x{k:<5}");
            for s in [3.5e5, 5.25e5, 1e7, 0.0] {
                let r = rightmost(&rest_loop::coupled_closed_loop(p, op, &t, [s, 0.0]).expect("coupled lqr"));
                row += &format!(" {:>16}", format!("{:+.3}{:+.3}i", r.re, r.im.abs()));
            }
            println!("{row}");
        }
    }
}

/// The force one encoder count of each position moves (N), per drive.
pub fn encoder_steps(p: &ModelParameters, op: &OperatingPoint, t: &CoupledTuning) {
    let g = coupled::lqr(p, op, t).unwrap();
    let counts = [1e-4, 1.7453292519943296e-4, 1e-4, 1.7453292519943296e-4];
    for (j, name) in ["y_T", "phi_R", "b_C", "phi_L"].iter().enumerate() {
        println!(
            "one count of {name}: trolley {:+.1} N, carriage {:+.1} N",
            g.k[(0, j)] * counts[j],
            g.k[(1, j)] * counts[j]
        );
    }
}

/// Pairs of scalings of the trolley-velocity and y_L maxima.
pub fn scan_pairs(p: &ModelParameters, op: &OperatingPoint, base: &CoupledTuning) {
    println!("\nv_T and y_L maxima scaled: rightmost pole at σ_T = 3.5e5, 5.25e5, 1e6, 1e7, and σ = 0");
    for kv in [1.0, 0.5, 0.35, 0.25] {
        for ky in [1.0, 2.0, 4.0] {
            let mut t = *base;
            t.velocity[0] *= kv;
            t.position[0] *= ky;
            let mut row = format!("v_T x{kv:<5} y_L x{ky:<4}");
            for s in [3.5e5, 5.25e5, 1e6, 1e7, 0.0] {
                let r = rightmost(&rest_loop::coupled_closed_loop(p, op, &t, [s, 0.0]).expect("coupled lqr"));
                row += &format!(" {:>15}", format!("{:+.3}{:+.3}i", r.re, r.im.abs()));
            }
            println!("{row}");
        }
    }
}
