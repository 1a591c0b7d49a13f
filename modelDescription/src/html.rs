//! `documentation/index.html`: the model's own text (equations, sketch, wiring, a first
//! experiment: `ModelInfo::documentation`), then the variable tables and the enumeration
//! types, generated from the same declaration as the XML so that the two cannot disagree.

use crate::variable::{Causality, Kind, ModelInfo, Variable};
use crate::xml::format_real;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn value(v: &Variable, x: Option<f64>) -> String {
    match (v.kind, x) {
        (_, None) => String::new(),
        (Kind::Real, Some(x)) => format_real(x),
        (Kind::Integer, Some(x)) => match v.enumeration.and_then(|e| e.item(x as i32)) {
            Some(item) => format!("{} ({})", x as i64, escape(item.name)),
            None => format!("{}", x as i64),
        },
        (Kind::Boolean, Some(x)) => (if x != 0.0 { "true" } else { "false" }).to_string(),
    }
}

fn section(out: &mut String, title: &str, variables: &[&Variable]) {
    use std::fmt::Write;
    if variables.is_empty() {
        return;
    }
    let _ = write!(
        out,
        "<h2>{title}</h2>\n<table>\n<tr><th>name</th><th>vr</th><th>type</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>variability</th><th>description</th></tr>\n"
    );
    for v in variables {
        let _ = writeln!(
            out,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:?}</td><td>{}</td></tr>",
            escape(v.name),
            v.value_reference,
            v.enumeration.map_or(format!("{:?}", v.kind), |e| format!("Enumeration <code>{}</code>", escape(e.name))),
            escape(v.unit.unwrap_or("")),
            value(v, v.start),
            value(v, v.min),
            value(v, v.max),
            v.variability,
            escape(v.description),
        );
    }
    out.push_str("</table>\n");
}

/// The enumeration types: items with value, name and meaning (set and read through
/// fmi2SetInteger/fmi2GetInteger, as FMI 2.0 has it).
fn enumerations(out: &mut String, variables: &[Variable]) {
    use std::fmt::Write;
    let mut seen: Vec<&str> = Vec::new();
    for (v, e) in variables.iter().filter_map(|v| v.enumeration.map(|e| (v, e))) {
        if seen.contains(&e.name) {
            continue;
        }
        seen.push(e.name);
        let _ = write!(
            out,
            "<h2>Enumeration <code>{}</code></h2>\n<p>{} Used by <code>{}</code>; set and read with fmi2SetInteger/fmi2GetInteger.</p>\n\
             <table>\n<tr><th>value</th><th>item</th><th>description</th></tr>\n",
            escape(e.name),
            escape(e.description),
            escape(v.name)
        );
        for i in e.items {
            let _ = writeln!(
                out,
                "<tr><td>{}</td><td><code>{}</code></td><td>{}</td></tr>",
                i.value,
                escape(i.name),
                escape(i.description)
            );
        }
        out.push_str("</table>\n");
    }
}

pub fn documentation_html(info: &ModelInfo, variables: &[Variable]) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{name}</title>\n\
         <style>body{{font-family:sans-serif;max-width:72em;margin:2em auto}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #bbb;padding:.2em .5em;text-align:left;vertical-align:top}}</style>\n</head>\n<body>\n\
         <h1>{name}</h1>\n<p>{desc}</p>\n<p>FMI 2.0 Co-Simulation, model identifier <code>{id}</code>, version {ver}, GUID <code>{guid}</code>.</p>\n\
         <p>Default experiment: {t0} s to {t1} s, communication step {h} s. Any positive step size is accepted.</p>\n",
        name = escape(info.model_name),
        desc = escape(info.description),
        id = escape(info.model_identifier),
        ver = escape(info.version),
        guid = crate::guid(info, variables),
        t0 = format_real(info.default_experiment.start_time),
        t1 = format_real(info.default_experiment.stop_time),
        h = format_real(info.default_experiment.step_size),
    );
    out.push_str(info.documentation);
    let of = |c: Causality| variables.iter().filter(|v| v.causality == c).collect::<Vec<_>>();
    section(&mut out, "Inputs", &of(Causality::Input));
    section(&mut out, "Outputs", &of(Causality::Output));
    section(&mut out, "Parameters", &of(Causality::Parameter));
    section(&mut out, "Calculated parameters", &of(Causality::CalculatedParameter));
    section(&mut out, "Local variables", &of(Causality::Local));
    enumerations(&mut out, variables);
    out.push_str("</body>\n</html>\n");
    out
}
