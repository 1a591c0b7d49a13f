//! Whether a Stein inequality could stand in for the certificate's eigenvalues (an analysis
//! for docs/performance.md, not run at initialisation):
//!
//!     cargo run --release -p controller --example stein_certificate
//!
//! W²P − ΦᵀPΦ ≻ 0 with P ≻ 0 proves ρ(Φ) < W. With W the whole-loop certificate's worst |z|,
//! a loop so proven neither fails nor is the worst, and only the loops left unproven would
//! need their eigenvalues. A P for each loop costs a Stein solve (more than the loop's
//! eigenvalues), so P is solved once per point, for the loop of the plant equal to the
//! controller's model (W²P − Φ₀ᵀPΦ₀ = I), and tried on the loops of the other eight plants
//! of the load-data errors. Printed, for the stiff table's feedback and the sliding table's:
//! W, the spread of the loops' |z|, and how many of those loops the inequality proves (a
//! Cholesky factorisation of W²P − ΦᵀPΦ that succeeds).

use nalgebra::DMatrix;

use crane_controller::design::certificate;
use crane_controller::model::OperatingPoint;
use crane_controller::Config;

/// The solution of W²P − AᵀPA = I (column-major vec: (W² I − Aᵀ ⊗ Aᵀ) vec P = vec I),
/// symmetrised.
fn stein(a: &DMatrix<f64>, w: f64) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let system = DMatrix::<f64>::identity(n * n, n * n) * (w * w) - at.kronecker(&at);
    let identity = DMatrix::<f64>::identity(n, n);
    let p = system.lu().solve(&nalgebra::DVector::from_column_slice(identity.as_slice()))?;
    let p = DMatrix::from_column_slice(n, n, p.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

/// W²P − ΦᵀPΦ ≻ 0 by a Cholesky factorisation.
fn proves(p: &DMatrix<f64>, phi: &DMatrix<f64>, w: f64) -> bool {
    let m = p * (w * w) - phi.transpose() * p * phi;
    ((&m + m.transpose()) * 0.5).cholesky().is_some()
}

fn main() {
    let c = Config::from_values(&fmu::Values::from_start(crane_controller::interfaces::variables::VARIABLES))
        .expect("the defaults");
    let table = certificate::TableFeedback::of(&c).expect("designed");
    let s = certificate::structure(&c);
    let points = certificate::points(&c.rope, &c.mass);
    let stiff = |op: &OperatingPoint| table.at(op);
    let sliding = |op: &OperatingPoint| table.sliding_at(op).expect("the defaults slide");
    let feedbacks: [(&str, certificate::Feedback); 2] = [("stiff table", &stiff), ("sliding table", &sliding)];
    for (name, feedback) in feedbacks {
        // Each point's loops (the nominal plant first) with their spectral radii.
        let loops: Vec<Vec<(DMatrix<f64>, f64)>> = points
            .iter()
            .map(|(op, _)| {
                let fb = feedback(op);
                let mut v = Vec::new();
                for fm in [0.0, -1.0, 1.0] {
                    for fl in [0.0, -1.0, 1.0] {
                        let plant = OperatingPoint {
                            l_R0: op.l_R0 * (1.0 + fl * c.robust.rope),
                            m_L: op.m_L * (1.0 + fm * c.robust.mass),
                        };
                        let phi = certificate::closed_loop(&c.model, op, &plant, &fb, &s).expect("a regular plant");
                        let radius = (certificate::worst_pole(&phi, s.period).re * s.period).exp();
                        v.push((phi, radius));
                    }
                }
                v
            })
            .collect();
        let radii = loops.iter().flatten().map(|(_, r)| *r);
        let worst = radii.clone().fold(0.0, f64::max);
        let least = radii.fold(1.0, f64::min);
        let (mut proven, mut tried) = (0, 0);
        for point in &loops {
            let (nominal, radius) = &point[0];
            if *radius >= worst {
                continue;
            }
            let Some(p) = stein(nominal, worst) else { continue };
            for (phi, radius) in &point[1..] {
                if *radius < worst {
                    tried += 1;
                    proven += usize::from(proves(&p, phi, worst));
                }
            }
        }
        println!(
            "{name}: worst |z| = {worst:.6} (pole {:.4} rad/s), the loops' |z| from {least:.6}; P of the nominal plant's loop proves {proven} of {tried} loops of the other plants",
            worst.ln() / s.period
        );
    }
}
