//! The examples' variants: `VARIANTS="a=1,b=true;c=0"` is a `;`-separated list of variants,
//! each a `,`-separated list of `name=value` of Real, Enumeration or Boolean parameters (by
//! their FMU names); the default configuration comes first.

use crane_controller::config::Config;
use crane_controller::interfaces::variables::VARIABLES;
use crane_controller::CraneController;
use fmu::{BooleanRef, EnumerationRef, RealRef, Values};

/// Each variant's label and its configuration; a variant the controller refuses is printed
/// with the refusal and left out. `base` sets what every variant starts from (before its
/// own assignments).
pub fn configured(base: impl Fn(&mut Values)) -> impl Iterator<Item = (String, Config)> {
    let list = std::env::var("VARIANTS").unwrap_or_default();
    let mut variants = vec![String::new()];
    variants.extend(list.split(';').filter(|v| !v.is_empty()).map(String::from));
    variants.into_iter().filter_map(move |variant| {
        let mut v = Values::from_start(VARIABLES);
        base(&mut v);
        for kv in variant.split(',').filter(|s| !s.is_empty()) {
            let (name, x) = kv.split_once('=').expect("name=value");
            if let Some(r) = RealRef::named(VARIABLES, name) {
                v.set_real(r, x.parse().expect("a number"));
            } else if let Some(e) = EnumerationRef::named(VARIABLES, name) {
                v.set_enumeration(e, x.parse().expect("an integer"));
            } else if let Some(b) = BooleanRef::named(VARIABLES, name) {
                v.set_boolean(b, x.parse().expect("true or false"));
            } else {
                panic!("no Real, Enumeration or Boolean parameter {name}");
            }
        }
        let label = if variant.is_empty() { "default" } else { &variant };
        match CraneController::configured(&v, None) {
            Ok(c) => Some((label.to_string(), c.config().expect("configured").clone())),
            Err(e) => {
                println!("{label}: refused: {}", e.0);
                None
            }
        }
    })
}
