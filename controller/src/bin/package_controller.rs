//! `package-controller [--binary PLATFORM=LIBRARY ...] <out.fmu>` (or `package-controller <library> <out.fmu>`
//! for linux64 alone): writes the CraneController FMU with one binary per platform folder.
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (binaries, out) = match fmu::packaging::parse_args(&args) {
        Ok(parsed) => parsed,
        Err(e) => {
            eprintln!("package-controller: {e}");
            eprintln!(
                "usage: package-controller --binary linux64=<built cdylib> [--binary win64=<dll> ...] <output .fmu>"
            );
            eprintln!("       package-controller <built cdylib for linux64> <output .fmu>");
            std::process::exit(2);
        }
    };
    if let Err(e) = fmu::packaging::write_fmu_binaries::<crane_controller::CraneController>(&binaries, &out) {
        eprintln!("package-controller: {e}");
        std::process::exit(1);
    }
}
