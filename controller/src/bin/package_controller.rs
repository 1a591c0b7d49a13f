//! `package-controller <libCraneController.so> <out.fmu>`: writes the CraneController FMU.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, so, out] = args.as_slice() else {
        eprintln!("usage: package-controller <path to the built cdylib> <output .fmu>");
        std::process::exit(2);
    };
    if let Err(e) = fmu::packaging::write_fmu::<crane_controller::CraneController>(so.as_ref(), out.as_ref()) {
        eprintln!("package-controller: {e}");
        std::process::exit(1);
    }
}
