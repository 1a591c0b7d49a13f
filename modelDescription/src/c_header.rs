//! A C header with the value reference of every variable, for C hosts that link the FMU
//! statically (no XML parser needed): `#define <MODEL>_VR_<NAME> <vr>u`.

use crate::variable::{ModelInfo, Variable};

fn macro_name(s: &str) -> String {
    let mut out: String =
        s.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_uppercase() } else { '_' }).collect();
    while out.ends_with('_') {
        out.pop();
    }
    out
}

pub fn value_reference_header(info: &ModelInfo, variables: &[Variable]) -> String {
    let model = macro_name(info.model_identifier);
    let guard = format!("{model}_VALUE_REFERENCES_H");
    let mut s = format!(
        "/* Value references of {id} (generated from its Rust declaration; GUID {guid}). */\n\
         #ifndef {guard}\n#define {guard}\n\n#define {model}_GUID \"{guid}\"\n\n",
        id = info.model_identifier,
        guid = crate::guid(info, variables),
    );
    for v in variables {
        s.push_str(&format!(
            "#define {model}_VR_{} {}u /* {}{} */\n",
            macro_name(v.name),
            v.value_reference,
            v.name,
            v.unit.map(|u| format!(" [{u}]")).unwrap_or_default()
        ));
    }
    s.push_str(&format!("\n#endif /* {guard} */\n"));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_c_macros() {
        assert_eq!(macro_name("k_y[1]"), "K_Y_1");
        assert_eq!(macro_name("tau_MT"), "TAU_MT");
    }
}
