//! The whole-loop certificate's and the rest-loop check's worst findings, in full precision,
//! for the default configuration and variants of each loop structure:
//! `cargo run --release -p controller --example certificate_report`. For comparing the
//! certificate's results across changes of its numerics.
use crane_controller::config::Config;
use crane_controller::design::certificate::{self, Outcome};
use crane_controller::interfaces::variables::*;
use crane_controller::model::OperatingPoint;
use fmu::Values;

fn main() {
    let variants = crane_controller::interfaces::variants::structure_variants();
    for (name, set) in variants {
        let mut v = Values::from_start(VARIABLES);
        set(&mut v);
        let c = Config::from_values(&v).unwrap();
        let p = &c.model;
        let table = certificate::TableFeedback::of(&c).unwrap();
        let feedback = |op: &OperatingPoint| table.at(op);
        let outcome = certificate::certify(
            p,
            &c.rope,
            &c.mass,
            &feedback,
            &certificate::structure(&c),
            &c.robust,
            c.certificate_margin,
        );
        let f = match outcome {
            Outcome::Certified { worst, checked } => format!(
                "certified ({checked}): {:?} {:?} {:.17e} {:+.17e}",
                worst.controller, worst.plant, worst.pole.re, worst.pole.im
            ),
            Outcome::Failed(f) => {
                format!("FAILED: {:?} {:?} {:.17e} {:+.17e}", f.controller, f.plant, f.pole.re, f.pole.im)
            }
        };
        println!("{name}: certify {f}");
        match certificate::certify_friction(&c, &feedback) {
            Ok(Some((w, slope))) => {
                println!("{name}: friction {:?} {slope:?} {:.17e} {:+.17e}", w.controller, w.pole.re, w.pole.im)
            }
            Ok(None) => println!("{name}: friction not checked"),
            Err(e) => println!("{name}: friction refused: {e}"),
        }
    }
}
