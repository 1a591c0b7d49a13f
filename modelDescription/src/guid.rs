//! The GUID is a fingerprint of the interface: FNV-1a (128 bit) over a canonical text of
//! the model identifier, version and every field of every variable. Any change to the
//! variable table gives another GUID, so an importer holding an old modelDescription.xml
//! is refused by `fmi2Instantiate` instead of silently exchanging the wrong values.

use crate::variable::{ModelInfo, Variable};

const FNV128_OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
const FNV128_PRIME: u128 = 0x0000000001000000000000000000013b;

fn fnv1a_128(bytes: impl IntoIterator<Item = u8>) -> u128 {
    bytes.into_iter().fold(FNV128_OFFSET, |h, b| (h ^ b as u128).wrapping_mul(FNV128_PRIME))
}

fn canonical_text(info: &ModelInfo, variables: &[Variable]) -> String {
    use std::fmt::Write;
    let mut s = format!("{}\u{1e}{}\u{1e}", info.model_identifier, info.version);
    let opt = |x: Option<f64>| x.map_or(String::from("-"), |x| format!("{:016x}", x.to_bits()));
    for v in variables {
        let _ = write!(
            s,
            "{}\u{1f}{}\u{1f}{:?}\u{1f}{:?}\u{1f}{:?}\u{1f}{:?}\u{1f}{}\u{1f}{}\u{1f}{}\u{1f}{}\u{1f}{}\u{1f}{}\u{1f}{}\u{1e}",
            v.name,
            v.value_reference,
            v.kind,
            v.causality,
            v.variability,
            v.initial,
            opt(v.start),
            v.unit.unwrap_or("-"),
            v.display_unit.unwrap_or("-"),
            opt(v.min),
            opt(v.max),
            v.description,
            v.initial_from_inputs,
        );
        // Only where set, so that a model without continuous states keeps its GUID.
        if let Some(state) = v.derivative_of {
            let _ = write!(s, "der\u{1f}{state}\u{1e}");
        }
        if let Some(e) = v.enumeration {
            let _ = write!(s, "{}\u{1f}{}", e.name, e.description);
            for i in e.items {
                let _ = write!(s, "\u{1f}{}\u{1f}{}\u{1f}{}", i.name, i.value, i.description);
            }
            s.push('\u{1e}');
        }
    }
    s
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` as FMI 2.0 tools print it.
pub fn guid(info: &ModelInfo, variables: &[Variable]) -> String {
    let h = fnv1a_128(canonical_text(info, variables).into_bytes());
    let hex = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variable::DefaultExperiment;

    const INFO: ModelInfo = ModelInfo {
        model_name: "T",
        model_identifier: "T",
        description: "",
        version: "1",
        author: "",
        license: "",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 },
        log_categories: &[],
        documentation: "",
    };

    #[test]
    fn fnv_matches_the_published_test_vector() {
        // FNV-1a 128 of the empty string is the offset basis; of "a" the published value.
        assert_eq!(fnv1a_128(*b""), FNV128_OFFSET);
        assert_eq!(fnv1a_128(*b"a"), 0xd228cb696f1a8caf78912b704e4a8964);
    }

    #[test]
    fn every_field_changes_the_guid() {
        let base = [Variable::real("x", "m", "d").parameter(1.0).range(0.0, 2.0)];
        let g0 = guid(&INFO, &base);
        let variants = [
            Variable::real("y", "m", "d").parameter(1.0).range(0.0, 2.0),
            Variable::real("x", "kg", "d").parameter(1.0).range(0.0, 2.0),
            Variable::real("x", "m", "e").parameter(1.0).range(0.0, 2.0),
            Variable::real("x", "m", "d").parameter(1.5).range(0.0, 2.0),
            Variable::real("x", "m", "d").parameter(1.0).range(0.5, 2.0),
            Variable::real("x", "m", "d").parameter(1.0).range(0.0, 3.0),
            Variable::real("x", "m", "d").parameter(1.0).range(0.0, 2.0).tunable(),
            Variable::real("x", "m", "d").input(1.0).range(0.0, 2.0),
            Variable::real("x", "m", "d").parameter(1.0).range(0.0, 2.0).with_value_reference(7),
            Variable::real("x", "m", "d").parameter(1.0).range(0.0, 2.0).initially_from_parameters(),
        ];
        let mut seen = std::collections::HashSet::from([g0.clone()]);
        for v in variants {
            assert!(seen.insert(guid(&INFO, &[v])), "{v:?} gives a GUID already seen");
        }
        // An Enumeration: its type name and every field of every item count too.
        use crate::variable::{EnumerationItem as I, EnumerationType as E};
        const ITEMS: [&[I]; 4] = [
            &[I { name: "a", value: 0, description: "" }, I { name: "b", value: 1, description: "" }],
            &[I { name: "a", value: 0, description: "" }, I { name: "c", value: 1, description: "" }],
            &[I { name: "a", value: 0, description: "" }, I { name: "b", value: 1, description: "x" }],
            &[I { name: "a", value: 1, description: "" }, I { name: "b", value: 2, description: "" }],
        ];
        const TYPES: [E; 5] = [
            E { name: "T", description: "", items: ITEMS[0] },
            E { name: "U", description: "", items: ITEMS[0] },
            E { name: "T", description: "", items: ITEMS[1] },
            E { name: "T", description: "", items: ITEMS[2] },
            E { name: "T", description: "", items: ITEMS[3] },
        ];
        for t in &TYPES {
            let v = Variable::enumeration("x", t, "d").parameter(1.0);
            assert!(seen.insert(guid(&INFO, &[v])), "{t:?} gives a GUID already seen");
        }
        assert_eq!(g0, guid(&INFO, &base), "the GUID is deterministic");
        assert_eq!(g0.len(), 38);
    }
}
