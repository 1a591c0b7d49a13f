//! The runner's own FMI importer (runner/src/fmi2.rs) on the packaged FMUs: it reads what
//! the independent `fmi` crate reads, and every refusal of the FMU becomes an error that
//! names the call, the status and the FMU's message.

use std::io::Write;

use fmi::traits::FmiImport;
use runner::fmi2::{Fmu, ModelDescription, VarType};

fn load(name: &str) -> Fmu {
    Fmu::load(&fmu_tests::dist_fmu(name)).expect("the runner imports the packaged FMU")
}

#[test]
fn value_references_kinds_and_starts_agree_with_the_fmi_crate() {
    for name in ["CranePlant", "CraneController"] {
        let ours = load(name);
        let theirs = fmu_tests::import(name);
        let md = theirs.model_description();
        assert_eq!(ours.description.guid, md.guid);
        assert_eq!(ours.description.model_identifier, name);
        let vars: Vec<_> = md.get_model_variables().collect();
        assert_eq!(ours.description.variables.len(), vars.len());
        for (a, b) in ours.description.variables.iter().zip(vars) {
            assert_eq!((a.name.as_str(), a.value_reference), (b.name.as_str(), b.value_reference));
            use fmi::schema::fmi2::ScalarVariableElement as E;
            let (kind, start) = match &b.elem {
                E::Real(r) => (VarType::Real, r.start),
                // FMI 2.0 reads and writes an Enumeration as an Integer.
                E::Integer(_) | E::Enumeration => (VarType::Integer, None),
                E::Boolean(_) => (VarType::Boolean, None),
                _ => (VarType::Other, None),
            };
            assert_eq!((a.kind, a.start), (kind, start), "{}", a.name);
        }
    }
}

#[test]
fn a_refused_value_is_an_error_with_the_fmus_message() {
    let fmu = load("CraneController");
    let mut i = fmu.instantiate("refuse", false).unwrap();
    i.set_debug_logging(true, &["logStatusError"]).unwrap();
    let vr = fmu.description.variable("m_L").unwrap().value_reference;
    let e = i.set_real(&[vr], &[-1.0]).unwrap_err();
    assert!(matches!(e, runner::Error::Fmi { function: "fmi2SetReal", .. }), "{e:?}");
    let e = e.to_string();
    assert!(e.contains("fmi2SetReal") && e.contains("fmi2Error") && e.contains("m_L = -1 refused"), "{e}");
    // fmi2Error puts the instance in the error state: further calls say so, fmi2Reset
    // brings it back.
    let e = i.set_real(&[vr], &[930.0]).unwrap_err().to_string();
    assert!(e.contains("not allowed in state error"), "{e}");
    i.reset().unwrap();
    i.set_real(&[vr], &[930.0]).unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    let mut v = [0.0];
    i.get_real(&[vr], &mut v).unwrap();
    assert_eq!(v[0], 930.0);
    // A length mismatch never reaches the FMU.
    assert!(i.get_real(&[vr, vr], &mut v).unwrap_err().to_string().contains("2 value references but 1 values"));
    // A call in the wrong state (initialisation mode).
    let e = i.do_step(0.0, 1e-3, true).unwrap_err().to_string();
    assert!(e.contains("fmi2DoStep") && e.contains("fmi2Error"), "{e}");
}

#[test]
fn broken_archives_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("runner-importer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = Fmu::load(&dir.join("none.fmu")).err().unwrap().to_string();
    assert!(missing.contains("not found") && missing.contains("./package.sh"), "{missing}");
    let not_zip = dir.join("text.fmu");
    std::fs::write(&not_zip, "not an archive").unwrap();
    assert!(Fmu::load(&not_zip).err().unwrap().to_string().contains("not a zip archive"));
    // A valid archive without a binary for this platform.
    let no_binary = dir.join("nobinary.fmu");
    {
        let src = zip::ZipArchive::new(std::fs::File::open(fmu_tests::dist_fmu("CranePlant")).unwrap());
        let mut src = src.unwrap();
        let xml = std::io::read_to_string(src.by_name("modelDescription.xml").unwrap()).unwrap();
        let mut out = zip::ZipWriter::new(std::fs::File::create(&no_binary).unwrap());
        out.start_file("modelDescription.xml", zip::write::SimpleFileOptions::default()).unwrap();
        out.write_all(xml.as_bytes()).unwrap();
        out.finish().unwrap();
    }
    let e = Fmu::load(&no_binary).err().unwrap().to_string();
    assert!(e.contains("no binary for this platform") && e.contains("binaries/linux64/CranePlant.so"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn model_descriptions_it_cannot_run_are_refused() {
    let v3 = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" guid="g"><CoSimulation modelIdentifier="m"/></fmiModelDescription>"#;
    assert!(ModelDescription::parse(v3).unwrap_err().to_string().contains("fmiVersion \"3.0\""));
    let me = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelExchange modelIdentifier="m"/></fmiModelDescription>"#;
    assert!(ModelDescription::parse(me).unwrap_err().to_string().contains("not a Co-Simulation FMU"));
    let bad_start = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><CoSimulation modelIdentifier="m"/>
        <ModelVariables><ScalarVariable name="x" valueReference="1"><Real start="one"/></ScalarVariable></ModelVariables></fmiModelDescription>"#;
    assert!(ModelDescription::parse(bad_start).unwrap_err().to_string().contains("variable x"));
}

#[test]
fn the_unpacked_folder_goes_with_the_last_instance() {
    let fmu = load("CranePlant");
    let dir = fmu.unpacked_dir().to_path_buf();
    let instance = fmu.instantiate("keeps-it", false).unwrap();
    drop(fmu);
    assert!(dir.exists(), "an instance keeps the library and its folder");
    drop(instance);
    assert!(!dir.exists());
}
