//! `package-plant [--binary PLATFORM=LIBRARY ...] <out.fmu>` (or `package-plant <library> <out.fmu>`
//! for linux64 alone; `--fmi3` first for the FMI 3.0 archive): writes the CranePlant FMU with one binary per platform folder.
fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    // `--fmi3` first: the FMI 3.0 archive, from the FMI 3.0 build of the library.
    let fmi3 = args.first().is_some_and(|a| a == "--fmi3");
    if fmi3 {
        args.remove(0);
    }
    let (binaries, out) = match fmu::packaging::parse_args(&args) {
        Ok(parsed) => parsed,
        Err(e) => {
            eprintln!("package-plant: {e}");
            eprintln!("usage: package-plant --binary linux64=<built cdylib> [--binary win64=<dll> ...] <output .fmu>");
            eprintln!("       package-plant <built cdylib for linux64> <output .fmu>");
            std::process::exit(2);
        }
    };
    let written = if fmi3 {
        fmu::packaging::write_fmu3_binaries::<crane_plant::CranePlant>(
            &binaries,
            fmu::fmi3::model_exchange::interfaces::<crane_plant::CranePlant>(),
            &out,
        )
    } else {
        fmu::packaging::write_fmu_binaries::<crane_plant::CranePlant>(&binaries, &out)
    };
    if let Err(e) = written {
        eprintln!("package-plant: {e}");
        std::process::exit(1);
    }
}
