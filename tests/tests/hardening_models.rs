//! Hardening of what the models compute, through the exported C functions of the packaged
//! FMUs:
//! - every parameter at its declared min and max, one at a time and in seeded random
//!   corners: initialisation refuses with fmi2Error and a message, or steps give finite
//!   outputs;
//! - forged FMU states (bytes edited and re-sealed with a recomputed checksum) are refused
//!   with fmi2Error and a message, never fmi2Fatal, never an abort (run in a child process),
//!   never NaN outputs with fmi2OK, and the instance recovers with fmi2Reset;
//! - the controller's gain design runs once per parameter set: not on every Get in
//!   initialization mode, not on a state round trip (counted through its logDesign message).

use std::ffi::CString;
use std::ptr::null_mut;
use std::sync::{Mutex, Once};
use std::time::Duration;

use fmu_tests::isolate::in_child;
use fmu_tests::raw::*;
use fmu_tests::DESIGN_PARAMETERS;

/// The time a test run in a child process may take (forgery runs are a few seconds).
const CHILD_LIMIT: Duration = Duration::from_secs(300);

// ---------------------------------------------------------------------------------------
// Messages: fmi-sys's logger callback forwards every FMU message to the `log` crate, with the
// instance name as target.

struct Capture;

static MESSAGES: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        MESSAGES.lock().unwrap().push((record.target().to_string(), record.level(), record.args().to_string()));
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

fn messages_of(instance: &str) -> Vec<String> {
    MESSAGES.lock().unwrap().iter().filter(|(t, _, _)| t == instance).map(|(_, _, m)| m.clone()).collect()
}

fn errors_of(instance: &str) -> Vec<String> {
    MESSAGES
        .lock()
        .unwrap()
        .iter()
        .filter(|(t, l, _)| t == instance && *l == log::Level::Error)
        .map(|(_, _, m)| m.clone())
        .collect()
}

// ---------------------------------------------------------------------------------------
// The variables as the packaged FMU's modelDescription.xml declares them.

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Debug)]
struct Var {
    name: String,
    vr: u32,
    causality: String,
    kind: Kind,
    min: Option<f64>,
    max: Option<f64>,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(tag[start..end].to_string())
}

fn declared_variables(model: &str) -> Vec<Var> {
    use fmi::traits::FmiImport;
    let import = fmu_tests::import(model);
    let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml")).unwrap();
    let mut vars = Vec::new();
    for block in xml.split("<ScalarVariable ").skip(1) {
        let block = &block[..block.find("</ScalarVariable>").expect("closed ScalarVariable")];
        let head = format!(" {}", &block[..block.find('>').unwrap()]);
        // An Enumeration is read and written as an Integer (FMI 2.0).
        let (kind, child) = ["Real", "Integer", "Boolean", "Enumeration"]
            .iter()
            .find_map(|k| block.find(&format!("<{k}")).map(|i| (*k, &block[i..])))
            .expect("a typed variable");
        let child = format!(" {}", &child[..child.find('>').unwrap()]);
        vars.push(Var {
            name: attr(&head, "name").unwrap().replace("&quot;", "\""),
            vr: attr(&head, "valueReference").unwrap().parse().unwrap(),
            causality: attr(&head, "causality").unwrap_or_else(|| "local".into()),
            kind: match kind {
                "Real" => Kind::Real,
                "Integer" | "Enumeration" => Kind::Integer,
                _ => Kind::Boolean,
            },
            min: attr(&child, "min").map(|m| m.parse().unwrap()),
            max: attr(&child, "max").map(|m| m.parse().unwrap()),
        });
    }
    assert!(vars.len() > 20, "{model}: parsed {} variables", vars.len());
    vars
}

fn set_value(lib: &Lib, c: fmi2Component, v: &Var, x: f64) -> u32 {
    unsafe {
        match v.kind {
            Kind::Real => lib.api.fmi2SetReal(c, &v.vr, 1, &x),
            Kind::Integer => lib.api.fmi2SetInteger(c, &v.vr, 1, &(x as i32)),
            Kind::Boolean => lib.api.fmi2SetBoolean(c, &v.vr, 1, &((x != 0.0) as i32)),
        }
    }
}

/// Every real output: (status, values).
fn real_outputs(lib: &Lib, c: fmi2Component, vars: &[Var]) -> Vec<(String, f64)> {
    vars.iter()
        .filter(|v| v.causality == "output" && v.kind == Kind::Real)
        .map(|v| {
            let mut x = f64::NAN;
            assert_eq!(unsafe { lib.api.fmi2GetReal(c, &v.vr, 1, &mut x) }, OK, "{}", v.name);
            (v.name.clone(), x)
        })
        .collect()
}

/// A small deterministic generator (xorshift64*), so that every run tries the same corners.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

// ---------------------------------------------------------------------------------------
// Finding 4: parameters at their limits.

#[derive(Debug, PartialEq)]
enum Outcome {
    Refused,
    Finite,
    /// The plant's integration diverged during a step, which fmi2DoStep reported with
    /// fmi2Error and a message (nothing stored): only in corners where a light or stiff mode
    /// appears in a configuration the load swings into after the start.
    Diverged,
}

/// Instantiates, sets `assignment`, initialises; if initialisation succeeds, moves the model
/// (torques on the plant, new targets on the controller) over a few steps of 1 ms and 0.1 s.
/// Panics unless initialisation is refused with fmi2Error and a message, or every step
/// returns fmi2OK with finite outputs.
fn try_parameters(lib: &Lib, vars: &[Var], instance: &str, assignment: &[(&Var, f64)]) -> Outcome {
    let c = lib.instantiate(instance);
    let what = || {
        format!(
            "{}: {}",
            lib.name,
            assignment.iter().map(|(v, x)| format!("{} = {x:e}", v.name)).collect::<Vec<_>>().join(", ")
        )
    };
    for (v, x) in assignment {
        assert_eq!(set_value(lib, c, v, *x), OK, "{}: in-range value refused by fmi2Set", what());
    }
    assert_eq!(lib.setup(c), OK);
    assert_eq!(lib.enter(c), OK);
    let status = lib.exit(c);
    if status != OK {
        assert_eq!(status, ERROR, "{}: initialisation gives fmi2Error, not {status}", what());
        let errors = errors_of(instance);
        assert!(
            errors.iter().any(|m| m.contains("fmi2ExitInitializationMode") && m.len() > 40),
            "{}: refused without a message: {errors:?}",
            what()
        );
        lib.free(c);
        return Outcome::Refused;
    }
    let moves: &[(&str, f64)] = if lib.name == "CranePlant" {
        &[("tau_MT", 1.0), ("tau_MC", -1.0)]
    } else {
        &[("y_L_target", 1.0), ("phi_L_target", 0.1)]
    };
    for (name, x) in moves {
        assert_eq!(lib.set_real(c, &[name], &[*x]), OK);
    }
    let mut t = 0.0;
    for h in [1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 0.1, 0.1] {
        let status = lib.step(c, t, h);
        if status == ERROR && lib.name == "CranePlant" {
            let errors = errors_of(instance);
            assert!(
                errors.iter().any(|m| m.starts_with("fmi2DoStep: at t = ")
                    && m.contains("the state became non-finite or the mass matrix singular")),
                "{}: a failed step says why: {errors:?}",
                what()
            );
            println!("diverged: {}", what());
            lib.free(c);
            return Outcome::Diverged;
        }
        assert_eq!(
            status,
            OK,
            "{}: fmi2DoStep({t}, {h}) after a successful initialisation: {:?}",
            what(),
            errors_of(instance)
        );
        t += h;
        for (name, x) in real_outputs(lib, c, vars) {
            assert!(x.is_finite(), "{}: output {name} = {x} after fmi2DoStep returned fmi2OK at t = {t}", what());
        }
    }
    lib.free(c);
    Outcome::Finite
}

fn parameters(vars: &[Var]) -> Vec<&Var> {
    vars.iter().filter(|v| v.causality == "parameter").collect()
}

/// The declared limits of a parameter (both values of a boolean).
fn limits(v: &Var) -> Vec<f64> {
    match v.kind {
        Kind::Boolean => vec![0.0, 1.0],
        _ => [v.min, v.max].into_iter().flatten().collect(),
    }
}

#[test]
fn every_parameter_at_its_min_and_max_is_refused_or_gives_finite_outputs() {
    capture_messages();
    for model in ["CranePlant", "CraneController"] {
        let lib = Lib::packaged(model);
        let vars = declared_variables(model);
        let (mut refused, mut finite) = (0, 0);
        for (i, v) in parameters(&vars).into_iter().enumerate() {
            for (j, x) in limits(v).into_iter().enumerate() {
                match try_parameters(&lib, &vars, &format!("limit-{model}-{i}-{j}"), &[(v, x)]) {
                    Outcome::Refused => refused += 1,
                    Outcome::Finite => finite += 1,
                    Outcome::Diverged => panic!(
                        "{model}: {} = {x}: a single parameter at its limit is refused at initialisation or runs",
                        v.name
                    ),
                }
            }
        }
        println!(
            "{model}: one parameter at a limit: {finite} ran with finite outputs, {refused} refused at initialisation"
        );
        assert!(finite > refused, "{model}: most single limits are usable ({finite} vs {refused})");
    }
}

#[test]
fn random_corners_of_the_parameter_space_are_refused_or_give_finite_outputs() {
    capture_messages();
    for (model, cases, seed) in
        [("CranePlant", 1000, 0x9e37_79b9_7f4a_7c15u64), ("CraneController", 300, 0x2545_f491_4f6c_dd1d)]
    {
        let lib = Lib::packaged(model);
        let vars = declared_variables(model);
        let params = parameters(&vars);
        let mut rng = Rng(seed);
        let (mut refused, mut finite, mut diverged) = (0, 0, 0);
        for case in 0..cases {
            // Two to eight parameters, each at its min or its max (a boolean at either value);
            // the rest at their defaults. (All parameters at limits at once is refused by the
            // relation checks nearly every time, which would test little.)
            let count = 2 + rng.below(7) as usize;
            let mut assignment: Vec<(&Var, f64)> = Vec::new();
            while assignment.len() < count {
                let v = params[rng.below(params.len() as u64) as usize];
                let l = limits(v);
                if l.is_empty() || assignment.iter().any(|(w, _)| w.vr == v.vr) {
                    continue;
                }
                assignment.push((v, l[rng.below(l.len() as u64) as usize]));
            }
            match try_parameters(&lib, &vars, &format!("corner-{model}-{case}"), &assignment) {
                Outcome::Refused => refused += 1,
                Outcome::Finite => finite += 1,
                Outcome::Diverged => diverged += 1,
            }
        }
        println!(
            "{model}: {cases} random corners: {finite} ran with finite outputs, {refused} refused at initialisation, \
             {diverged} diverged in a step (fmi2Error with a message)"
        );
        assert!(finite > 0 && refused > 0, "{model}: the corners exercise both outcomes ({finite}, {refused})");
        assert!(
            diverged * 50 <= cases,
            "{model}: the initialisation check catches nearly every diverging corner ({diverged} of {cases})"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Finding 5: forged FMU states. The sealed format: magic[8] | version u32 | guid_len u32 |
// guid | payload_len u64 | payload | fnv1a64 u64 over everything before it (little endian).
// Payload: state u32 | time f64 | stop defined u8 | stop f64 | initial outputs pending u8 |
// n u64 | n reals f64 | n integers i64 | n booleans u8 | model_len u64 | model state.

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// The payload of sealed bytes, checked against the checksum.
fn unseal(bytes: &[u8]) -> (Vec<u8>, Vec<u8>) {
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let header = 16 + guid_len;
    let len = u64_at(bytes, header) as usize;
    let payload = bytes[header + 8..header + 8 + len].to_vec();
    assert_eq!(bytes.len(), header + 16 + len, "the layout this test forges against");
    assert_eq!(u64_at(bytes, bytes.len() - 8), fnv1a64(&bytes[..bytes.len() - 8]));
    (bytes[..header].to_vec(), payload)
}

fn reseal(header: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = header.to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

struct Layout {
    n: usize,
}

impl Layout {
    fn of(payload: &[u8], vars: &[Var]) -> Layout {
        let n = u64_at(payload, 22) as usize;
        assert_eq!(n, vars.len(), "the payload holds every variable");
        Layout { n }
    }
    fn real(&self, vr: u32) -> usize {
        30 + 8 * vr as usize
    }
    fn integer(&self, vr: u32) -> usize {
        30 + 8 * self.n + 8 * vr as usize
    }
    fn model(&self) -> usize {
        30 + 17 * self.n + 8
    }
}

fn serialize(lib: &Lib, c: fmi2Component) -> Vec<u8> {
    unsafe {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(lib.api.fmi2GetFMUstate(c, &mut s), OK);
        let mut size = 0;
        assert_eq!(lib.api.fmi2SerializedFMUstateSize(c, s, &mut size), OK);
        let mut bytes = vec![0i8; size];
        assert_eq!(lib.api.fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size), OK);
        assert_eq!(lib.api.fmi2FreeFMUstate(c, &mut s), OK);
        bytes.into_iter().map(|b| b as u8).collect()
    }
}

/// Deserialises into `c` and sets the state: the status of whichever failed first.
fn restore(lib: &Lib, c: fmi2Component, bytes: &[u8]) -> u32 {
    unsafe {
        let mut s: fmi2FMUstate = null_mut();
        let status = lib.api.fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const i8, bytes.len(), &mut s);
        if status != OK {
            assert!(s.is_null(), "no state handed out on failure");
            return status;
        }
        let set = lib.api.fmi2SetFMUstate(c, s);
        lib.api.fmi2FreeFMUstate(c, &mut s);
        set
    }
}

/// The instance forged states are fed to, and the genuine state they were made from.
struct Target<'a> {
    lib: &'a Lib,
    c: fmi2Component,
    instance: &'a str,
    vars: &'a [Var],
    genuine: &'a [u8],
}

impl Target<'_> {
    /// A refused forgery: fmi2Error with a message containing `expect`, then fmi2Reset makes
    /// the instance usable again and the genuine state restores and steps with finite outputs.
    fn refuses(&self, forged: &[u8], expect: &str, what: &str) {
        let (lib, c, instance) = (self.lib, self.c, self.instance);
        let before = errors_of(instance).len();
        let status = restore(lib, c, forged);
        assert_eq!(status, ERROR, "{}: {what}: fmi2Error, not {status}", lib.name);
        let errors = errors_of(instance);
        let new = &errors[before..];
        assert!(
            new.iter().any(|m| m.contains("fmi2DeSerializeFMUstate") && m.contains(expect)),
            "{}: {what}: a message naming '{expect}': {new:?}",
            lib.name
        );
        assert_eq!(unsafe { lib.api.fmi2Reset(c) }, OK, "{}: {what}: fmi2Reset recovers", lib.name);
        assert_eq!(
            restore(lib, c, self.genuine),
            OK,
            "{}: {what}: the genuine state still restores: {:?}",
            lib.name,
            errors_of(instance)
        );
        let t = time_of(self.genuine);
        assert_eq!(lib.step(c, t, 1e-3), OK);
        assert!(real_outputs(lib, c, self.vars).iter().all(|(_, x)| x.is_finite()));
    }
}

fn time_of(sealed: &[u8]) -> f64 {
    let (_, payload) = unseal(sealed);
    f64::from_bits(u64_at(&payload, 4))
}

/// A plant and a controller after some steps of a move, and the instance to restore into.
fn running(lib: &Lib, instance: &str) -> fmi2Component {
    let c = lib.ready(instance);
    let (name, x) = if lib.name == "CranePlant" { ("tau_MT", 2.0) } else { ("y_L_target", 1.0) };
    assert_eq!(lib.set_real(c, &[name], &[x]), OK);
    for k in 0..50 {
        assert_eq!(lib.step(c, k as f64 * 1e-3, 1e-3), OK);
    }
    c
}

fn var<'a>(vars: &'a [Var], name: &str) -> &'a Var {
    vars.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}"))
}

#[test]
fn forged_plant_states_are_refused_with_a_message() {
    if !in_child("forged_plant_states_are_refused_with_a_message", CHILD_LIMIT) {
        return;
    }
    capture_messages();
    let lib = Lib::packaged("CranePlant");
    let vars = declared_variables("CranePlant");
    let source = running(&lib, "plant-source");
    let genuine = serialize(&lib, source);
    let (header, payload) = unseal(&genuine);
    let layout = Layout::of(&payload, &vars);
    let target = lib.instantiate("plant-target");
    assert_eq!(restore(&lib, target, &genuine), OK, "the genuine state restores");
    let on = Target { lib: &lib, c: target, instance: "plant-target", vars: &vars, genuine: &genuine };

    let real_edit = |name: &str, x: f64| {
        let mut p = payload.clone();
        let at = layout.real(var(&vars, name).vr);
        p[at..at + 8].copy_from_slice(&x.to_le_bytes());
        reseal(&header, &p)
    };
    for (name, x, expect) in [
        ("m_L_meas_error", f64::NAN, "m_L_meas_error"),
        ("m_T", -5.0, "m_T"),
        ("encoder_resolution_position", f64::INFINITY, "encoder_resolution_position"),
        ("max_substep", 0.0, "max_substep"),
        // Relations, as initialisation checks them.
        ("y_T_min", 20.0, "y_T_min"),
        ("F_static_T", 10.0, "F_static_T"),
        // Outputs must be what the model state implies.
        ("y_T", 0.5, "y_T"),
        ("m_L_meas", 931.0, "m_L_meas"),
    ] {
        on.refuses(&real_edit(name, x), expect, &format!("{name} = {x}"));
    }
    // The model state: a position outside the travel, a non-finite velocity.
    for (offset, x, expect) in [(0, 11.0, "y_T"), (8 * 4, f64::NAN, "v_T")] {
        let mut p = payload.clone();
        let at = layout.model() + offset;
        p[at..at + 8].copy_from_slice(&x.to_le_bytes());
        on.refuses(&reseal(&header, &p), expect, &format!("model state {expect} = {x}"));
    }
    // A snapshot of a just instantiated plant relabelled stepComplete.
    let fresh = lib.instantiate("plant-fresh");
    let (h0, mut p0) = unseal(&serialize(&lib, fresh));
    p0[0..4].copy_from_slice(&4u32.to_le_bytes());
    on.refuses(&reseal(&h0, &p0), "model state", "instantiated relabelled stepComplete");
    // And the reverse: a running state relabelled instantiated.
    let mut p = payload.clone();
    p[0..4].copy_from_slice(&1u32.to_le_bytes());
    on.refuses(&reseal(&header, &p), "model state", "stepComplete relabelled instantiated");
    for c in [source, target, fresh] {
        lib.free(c);
    }
}

#[test]
fn forged_controller_states_are_refused_with_a_message() {
    if !in_child("forged_controller_states_are_refused_with_a_message", CHILD_LIMIT) {
        return;
    }
    capture_messages();
    let lib = Lib::packaged("CraneController");
    let vars = declared_variables("CraneController");
    let source = running(&lib, "ctrl-source");
    let genuine = serialize(&lib, source);
    let (header, payload) = unseal(&genuine);
    let layout = Layout::of(&payload, &vars);
    let target = lib.instantiate("ctrl-target");
    assert_eq!(restore(&lib, target, &genuine), OK, "the genuine state restores");
    let on = Target { lib: &lib, c: target, instance: "ctrl-target", vars: &vars, genuine: &genuine };

    // Table sizes: refused before anything is allocated (2^31 - 1 points once aborted the
    // process on a 68 GB allocation, -1 gave fmi2Fatal).
    for n in [300i64, -1, i32::MAX as i64, 0, 1] {
        let mut p = payload.clone();
        let at = layout.integer(var(&vars, "m_L_points").vr);
        p[at..at + 8].copy_from_slice(&n.to_le_bytes());
        on.refuses(&reseal(&header, &p), "m_L_points", &format!("m_L_points = {n}"));
    }
    let real_edit = |name: &str, x: f64| {
        let mut p = payload.clone();
        let at = layout.real(var(&vars, name).vr);
        p[at..at + 8].copy_from_slice(&x.to_le_bytes());
        reseal(&header, &p)
    };
    for (name, x, expect) in [
        ("T_s", f64::NAN, "T_s"),
        ("m_T", -5.0, "m_T"),
        ("bryson_F_MT", f64::INFINITY, "bryson_F_MT"),
        ("m_L_min", 3000.0, "m_L_min"),
        ("tau_MT", 1.0, "tau_MT"),
        // (The coupled default reports k_y as 0: a forged 1 is not its design.)
        ("k_y[1]", 1.0, "k_y[1]"),
    ] {
        on.refuses(&real_edit(name, x), expect, &format!("{name} = {x}"));
    }
    // The model state: reference target, observer state, the tick counter.
    let m = layout.model();
    let edits: [(usize, Vec<u8>, &str); 5] = [
        (m, f64::NAN.to_le_bytes().to_vec(), "reference"),
        (m + 226, f64::NAN.to_le_bytes().to_vec(), "rho_T"),
        (m + 226, 1e300f64.to_le_bytes().to_vec(), "rho_T"),
        (m + 250, u64::MAX.to_le_bytes().to_vec(), "next tick"),
        (m + 250, 0u64.to_le_bytes().to_vec(), "next tick"),
    ];
    for (at, bytes, expect) in edits {
        let mut p = payload.clone();
        p[at..at + bytes.len()].copy_from_slice(&bytes);
        on.refuses(&reseal(&header, &p), expect, &format!("model state {expect}"));
    }
    // A snapshot of a just instantiated controller relabelled stepComplete.
    let fresh = lib.instantiate("ctrl-fresh");
    let (h0, mut p0) = unseal(&serialize(&lib, fresh));
    p0[0..4].copy_from_slice(&4u32.to_le_bytes());
    on.refuses(&reseal(&h0, &p0), "model state", "instantiated relabelled stepComplete");
    for c in [source, target, fresh] {
        lib.free(c);
    }
}

/// Random edits of re-sealed states of both models: whatever is accepted steps with finite
/// outputs; whatever is refused gets fmi2Error and a message; never fmi2Fatal, never an abort.
#[test]
fn randomly_edited_resealed_states_never_give_nan_with_ok() {
    if !in_child("randomly_edited_resealed_states_never_give_nan_with_ok", CHILD_LIMIT) {
        return;
    }
    capture_messages();
    let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 1e-310, -5.0, 0.0, -0.0, 1e9, 2.0];
    for (model, cases, seed) in [("CranePlant", 400, 7u64), ("CraneController", 250, 11)] {
        let lib = Lib::packaged(model);
        let vars = declared_variables(model);
        let source = running(&lib, &format!("fuzz-source-{model}"));
        let genuine = serialize(&lib, source);
        let (header, payload) = unseal(&genuine);
        let layout = Layout::of(&payload, &vars);
        let instance = format!("fuzz-target-{model}");
        let target = lib.instantiate(&instance);
        let mut rng = Rng(seed);
        let (mut accepted, mut refused) = (0, 0);
        for _ in 0..cases {
            let mut p = payload.clone();
            let edits = 1 + rng.below(3);
            for _ in 0..edits {
                match rng.below(4) {
                    // A real variable to a special value.
                    0 | 1 => {
                        let at = layout.real(rng.below(layout.n as u64) as u32);
                        p[at..at + 8]
                            .copy_from_slice(&specials[rng.below(specials.len() as u64) as usize].to_le_bytes());
                    }
                    // An 8-byte word of the model state to a special value.
                    2 => {
                        let words = (p.len() - layout.model()) / 8;
                        let at = layout.model() + 8 * rng.below(words as u64) as usize;
                        p[at..at + 8]
                            .copy_from_slice(&specials[rng.below(specials.len() as u64) as usize].to_le_bytes());
                    }
                    // Any byte of the payload.
                    _ => {
                        let at = rng.below(p.len() as u64) as usize;
                        p[at] = rng.next() as u8;
                    }
                }
            }
            let before = errors_of(&instance).len();
            let status = restore(&lib, target, &reseal(&header, &p));
            match status {
                OK => {
                    accepted += 1;
                    let t = f64::from_bits(u64_at(&p, 4));
                    for k in 0..3 {
                        let s = lib.step(target, t + k as f64 * 1e-3, 1e-3);
                        assert_ne!(s, FATAL, "{model}: a restored state steps without fmi2Fatal");
                        if s != OK {
                            break;
                        }
                        for (name, x) in real_outputs(&lib, target, &vars) {
                            assert!(x.is_finite(), "{model}: {name} = {x} with fmi2OK after restoring an edited state");
                        }
                    }
                }
                ERROR => {
                    refused += 1;
                    assert!(errors_of(&instance).len() > before, "{model}: refused with a message");
                }
                s => panic!("{model}: fmi2DeSerializeFMUstate/fmi2SetFMUstate gave {s}"),
            }
            assert_eq!(unsafe { lib.api.fmi2Reset(target) }, OK);
        }
        println!("{model}: {cases} edited states: {accepted} accepted (finite), {refused} refused");
        assert!(refused > cases / 2, "{model}: most edits are refused ({refused})");
        lib.free(source);
        lib.free(target);
    }
}

/// A genuine state taken after the scheduling inputs changed between steps (the gains of the
/// last tick no longer match the inputs) restores, into the same and into a fresh instance,
/// and continues bit-identically.
#[test]
fn genuine_states_restore_after_inputs_changed_between_steps() {
    capture_messages();
    let lib = Lib::packaged("CraneController");
    let vars = declared_variables("CraneController");
    let c = running(&lib, "ctrl-genuine");
    assert_eq!(lib.set_real(c, &["m_L", "l_R0", "y_T"], &[1200.0, 3.0, 0.1]), OK);
    let bytes = serialize(&lib, c);
    let t = time_of(&bytes);
    assert_eq!(lib.step(c, t, 1e-3), OK);
    let expected = real_outputs(&lib, c, &vars);
    for target in [c, lib.instantiate("ctrl-genuine-fresh")] {
        assert_eq!(restore(&lib, target, &bytes), OK, "{:?}", errors_of("ctrl-genuine-fresh"));
        assert_eq!(lib.step(target, t, 1e-3), OK);
        let got = real_outputs(&lib, target, &vars);
        for ((name, a), (_, b)) in expected.iter().zip(&got) {
            assert_eq!(a.to_bits(), b.to_bits(), "{name}");
        }
        lib.free(target);
    }
}

// ---------------------------------------------------------------------------------------
// Finding 7: the gain design once per parameter set.

const DESIGNED: &str = "gain schedule certified";

fn designs(instance: &str) -> usize {
    messages_of(instance).iter().filter(|m| m.contains(DESIGNED)).count()
}

fn with_design_log(lib: &Lib, instance: &str) -> fmi2Component {
    let c = lib.instantiate(instance);
    let category = CString::new("logDesign").unwrap();
    assert_eq!(unsafe { lib.api.fmi2SetDebugLogging(c, 1, 1, &category.as_ptr()) }, OK);
    // The paper's per-axis design, whose tables DESIGN_PARAMETERS alter (the coupled default
    // designs from its own weights).
    assert_eq!(unsafe { lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &0) }, OK);
    // The references at rest at the targets (not at the measured load): what the checks of
    // the outputs before the first step below assume.
    assert_eq!(unsafe { lib.api.fmi2SetBoolean(c, &lib.vr("bumpless_start"), 1, &0) }, OK);
    c
}

#[test]
fn the_gain_design_runs_once_per_parameter_set() {
    capture_messages();
    let lib = Lib::packaged("CraneController");
    let vars = declared_variables("CraneController");
    let outputs: Vec<&str> =
        vars.iter().filter(|v| v.causality == "output" && v.kind == Kind::Real).map(|v| v.name.as_str()).collect();

    // The same parameters set before initialisation: the reference outputs.
    let reference = with_design_log(&lib, "design-reference");
    for (name, x) in DESIGN_PARAMETERS {
        assert_eq!(lib.set_real(reference, &[name], &[x]), OK);
    }
    assert_eq!(lib.set_real(reference, &["y_L_target"], &[0.7]), OK);
    assert_eq!(lib.setup(reference), OK);
    assert_eq!(lib.enter(reference), OK);
    assert_eq!(lib.exit(reference), OK);
    assert_eq!(designs("design-reference"), 1);
    let (_, expected) = lib.get_real(reference, &outputs);

    // One variable at a time in initialization mode, each Set followed by a Get.
    let c = with_design_log(&lib, "design-one-at-a-time");
    assert_eq!(lib.setup(c), OK);
    assert_eq!(lib.enter(c), OK);
    assert_eq!(lib.set_real(c, &["y_L_target"], &[0.7]), OK);
    for (name, x) in DESIGN_PARAMETERS {
        assert_eq!(lib.set_real(c, &[name], &[x]), OK);
        let (s, got) = lib.get_real(c, &["tau_MT", "y_L_ref", "y_T_ref", "b_C_ref"]);
        assert_eq!(s, OK);
        // Consistent with the values set so far: at rest at the target.
        assert_eq!((got[0], got[1]), (0.0, 0.7), "{name}");
    }
    assert_eq!(designs("design-one-at-a-time"), 0, "no design for outputs that do not need one");
    // A scheduled gain needs the design: once, and not again while nothing changes.
    let (_, k1) = lib.get_real(c, &["k_y[1]"]);
    let (_, k2) = lib.get_real(c, &["k_b[2]", "k_y[1]"]);
    assert_eq!(designs("design-one-at-a-time"), 1);
    assert_eq!(k1[0].to_bits(), k2[1].to_bits());
    assert_eq!(lib.exit(c), OK);
    assert_eq!(
        designs("design-one-at-a-time"),
        1,
        "fmi2ExitInitializationMode reuses the design of the same parameters"
    );
    let (_, after_exit) = lib.get_real(c, &outputs);
    for ((name, a), b) in outputs.iter().zip(&expected).zip(&after_exit) {
        assert_eq!(a.to_bits(), b.to_bits(), "{name}: one variable at a time gives what setting all at once gives");
    }
    assert_eq!(k1[0].to_bits(), after_exit[outputs.iter().position(|n| *n == "k_y[1]").unwrap()].to_bits());

    // State round trips into the same instance: no design.
    for k in 0..20 {
        assert_eq!(lib.step(c, k as f64 * 1e-3, 1e-3), OK);
    }
    for _ in 0..5 {
        let bytes = serialize(&lib, c);
        assert_eq!(restore(&lib, c, &bytes), OK);
    }
    assert_eq!(designs("design-one-at-a-time"), 1, "a state round trip with unchanged parameters does not redesign");

    // A changed parameter in initialization mode designs again, once.
    assert_eq!(unsafe { lib.api.fmi2Reset(c) }, OK);
    assert_eq!(lib.setup(c), OK);
    assert_eq!(lib.enter(c), OK);
    // fmi2Reset brought back the start values: the paper's design again.
    assert_eq!(unsafe { lib.api.fmi2SetInteger(c, &lib.vr("design"), 1, &0) }, OK);
    assert_eq!(unsafe { lib.api.fmi2SetBoolean(c, &lib.vr("bumpless_start"), 1, &0) }, OK);
    for (name, x) in DESIGN_PARAMETERS {
        assert_eq!(lib.set_real(c, &[name], &[x]), OK);
    }
    assert_eq!(lib.set_real(c, &["bryson_F_MC"], &[4400.0]), OK);
    let (_, changed) = lib.get_real(c, &["k_b[1]"]);
    assert_eq!(lib.exit(c), OK);
    assert_eq!(designs("design-one-at-a-time"), 2);
    assert_ne!(
        changed[0],
        expected[outputs.iter().position(|n| *n == "k_b[1]").unwrap()],
        "the new weight changes the gain"
    );
    lib.free(c);
    lib.free(reference);
}
