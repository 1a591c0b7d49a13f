//! Writes the `.fmu` archive: modelDescription.xml, the binary, the generated
//! documentation. Deterministic: fixed order, fixed timestamps, fixed permissions, so two
//! builds of the same sources give the same bytes.

use std::io::Write;
use std::path::Path;

use crate::CoSimModel;

/// The FMI 2.0 platform folders of `binaries/` and their library suffix. The standard names
/// linux64, win64, darwin64 (and the 32-bit ones); `aarch64-linux` is the name fmpy and
/// FMI 3.0 use for 64-bit ARM Linux, which FMI 2.0 does not name.
pub const PLATFORMS: [(&str, &str); 6] = [
    ("linux64", "so"),
    ("linux32", "so"),
    ("win64", "dll"),
    ("win32", "dll"),
    ("darwin64", "dylib"),
    ("aarch64-linux", "so"),
];

/// The library suffix of a platform folder, or an error listing the known ones.
pub fn platform_suffix(platform: &str) -> Result<&'static str, String> {
    PLATFORMS.iter().find(|(p, _)| *p == platform).map(|(_, s)| *s).ok_or_else(|| {
        let known: Vec<&str> = PLATFORMS.iter().map(|(p, _)| *p).collect();
        format!("unknown platform {platform:?} (known: {})", known.join(", "))
    })
}

/// Writes the FMU with the Linux x86-64 binary only.
pub fn write_fmu<M: CoSimModel>(shared_library: &Path, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    write_fmu_binaries::<M>(&[("linux64".into(), shared_library.to_path_buf())], out)
}

/// Parses the command line of a packaging binary: `--binary PLATFORM=PATH ... OUT.fmu`, or
/// the short form `LIBRARY OUT.fmu` (the library for linux64).
pub fn parse_args(args: &[String]) -> Result<(Vec<(String, std::path::PathBuf)>, std::path::PathBuf), String> {
    let mut binaries = Vec::new();
    let mut rest = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--binary" {
            let spec = it.next().ok_or("--binary needs PLATFORM=PATH")?;
            let (platform, path) =
                spec.split_once('=').ok_or_else(|| format!("--binary {spec}: expected PLATFORM=PATH"))?;
            platform_suffix(platform)?;
            if binaries.iter().any(|(p, _): &(String, _)| p == platform) {
                return Err(format!("two binaries for {platform}"));
            }
            binaries.push((platform.to_string(), path.into()));
        } else {
            rest.push(a.clone());
        }
    }
    match (binaries.is_empty(), rest.as_slice()) {
        (true, [library, out]) => Ok((vec![("linux64".into(), library.into())], out.into())),
        (false, [out]) => Ok((binaries, out.into())),
        _ => Err("expected --binary PLATFORM=PATH ... OUT.fmu, or LIBRARY OUT.fmu".into()),
    }
}

/// Writes a deflated zip archive of `entries` in their order, with fixed timestamps and
/// permissions (two runs give the same bytes), through a `.partial` file renamed at the end,
/// so that a failed write never leaves a truncated archive under `out`'s name. Used for the
/// FMUs and for the runner's SSP archive.
pub fn write_archive<N: AsRef<str>, B: AsRef<[u8]>>(out: &Path, entries: &[(N, B)]) -> std::io::Result<()> {
    let mut tmp = out.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let file = std::fs::File::create(&tmp)?;
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(0o644);
        for (name, bytes) in entries {
            zip.start_file(name.as_ref(), options)?;
            zip.write_all(bytes.as_ref())?;
        }
        zip.finish()?;
    }
    std::fs::rename(&tmp, out)
}

/// Writes the FMU with one binary per platform folder (`binaries/<platform>/<id>.<suffix>`).
pub fn write_fmu_binaries<M: CoSimModel>(
    binaries: &[(String, std::path::PathBuf)],
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let xml = crate::model_description_xml::<M>()?;
    let html = model_description::documentation_html(&M::INFO, M::VARIABLES);
    let id = M::INFO.model_identifier;
    if binaries.is_empty() {
        return Err("no binary to package".into());
    }
    for (platform, _) in binaries {
        platform_suffix(platform)?;
    }
    let mut files = Vec::new();
    // Platform folders in a fixed order, whatever the command line's order.
    for (platform, suffix) in PLATFORMS {
        if let Some((_, path)) = binaries.iter().find(|(p, _)| p == platform) {
            let bytes = std::fs::read(path)
                .map_err(|e| format!("cannot read the {platform} library {}: {e}", path.display()))?;
            files.push((format!("binaries/{platform}/{id}.{suffix}"), bytes));
        }
    }
    let mut entries: Vec<(String, &[u8])> = vec![("modelDescription.xml".into(), xml.as_bytes())];
    entries.extend(files.iter().map(|(n, b)| (n.clone(), b.as_slice())));
    entries.push(("documentation/index.html".into(), html.as_bytes()));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    write_archive(out, &entries)?;
    // Beside the archive, for C hosts that link the model statically.
    let include = out.parent().unwrap_or(Path::new(".")).join("include");
    std::fs::create_dir_all(&include)?;
    std::fs::write(include.join(format!("{id}.h")), model_description::value_reference_header(&M::INFO, M::VARIABLES))?;
    Ok(())
}

/// The FMI 3.0 name of an FMI 2.0 platform folder (FMI 3.0 names platforms
/// `<architecture>-<operating system>`).
pub fn fmi3_platform(platform: &str) -> Result<&'static str, String> {
    Ok(match platform {
        "linux64" => "x86_64-linux",
        "linux32" => "x86-linux",
        "win64" => "x86_64-windows",
        "win32" => "x86-windows",
        "darwin64" => "x86_64-darwin",
        "aarch64-linux" => "aarch64-linux",
        other => return Err(format!("no FMI 3.0 name for platform {other:?}")),
    })
}

/// Writes the FMI 3.0 archive: the FMI 3.0 modelDescription.xml and buildDescription.xml of
/// the same declaration, the FMI 3.0 build of the library (it exports the `fmi3*` names),
/// named by the FMI 3.0 platform names, and the documentation. `binaries` name their
/// platforms as for [`write_fmu_binaries`].
pub fn write_fmu3_binaries<M: CoSimModel>(
    binaries: &[(String, std::path::PathBuf)],
    interfaces: model_description::Fmi3Interfaces,
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let xml = model_description::model_description_xml_fmi3(&M::INFO, M::VARIABLES, interfaces)?;
    let build = model_description::build_description_xml(&M::INFO)?;
    let html = model_description::documentation_html(&M::INFO, M::VARIABLES);
    let id = M::INFO.model_identifier;
    if binaries.is_empty() {
        return Err("no binary to package".into());
    }
    let mut files = Vec::new();
    for (platform, suffix) in PLATFORMS {
        if let Some((_, path)) = binaries.iter().find(|(p, _)| p == platform) {
            let bytes = std::fs::read(path)
                .map_err(|e| format!("cannot read the {platform} library {}: {e}", path.display()))?;
            files.push((format!("binaries/{}/{id}.{suffix}", fmi3_platform(platform)?), bytes));
        }
    }
    let mut entries: Vec<(String, &[u8])> = vec![("modelDescription.xml".into(), xml.as_bytes())];
    entries.extend(files.iter().map(|(n, b)| (n.clone(), b.as_slice())));
    entries.push(("documentation/index.html".into(), html.as_bytes()));
    entries.push(("sources/buildDescription.xml".into(), build.as_bytes()));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    write_archive(out, &entries)?;
    Ok(())
}
