//! `package-plant <libCranePlant.so> <out.fmu>`: writes the CranePlant FMU.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, so, out] = args.as_slice() else {
        eprintln!("usage: package-plant <path to the built cdylib> <output .fmu>");
        std::process::exit(2);
    };
    if let Err(e) = fmu::packaging::write_fmu::<crane_plant::CranePlant>(so.as_ref(), out.as_ref()) {
        eprintln!("package-plant: {e}");
        std::process::exit(1);
    }
}
