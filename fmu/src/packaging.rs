//! Writes the `.fmu` archive: modelDescription.xml, the binary, the generated
//! documentation. Deterministic: fixed order, fixed timestamps, fixed permissions, so two
//! builds of the same sources give the same bytes.

use std::io::Write;
use std::path::Path;

use crate::CoSimModel;

pub fn write_fmu<M: CoSimModel>(shared_library: &Path, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let xml = crate::model_description_xml::<M>()?;
    let html = model_description::documentation_html(&M::INFO, M::VARIABLES);
    let binary = std::fs::read(shared_library)
        .map_err(|e| format!("cannot read the shared library {}: {e}", shared_library.display()))?;
    let id = M::INFO.model_identifier;
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/linux64/{id}.so"), &binary),
        ("documentation/index.html".into(), html.as_bytes()),
    ];
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = out.with_extension("fmu.partial");
    {
        let file = std::fs::File::create(&tmp)?;
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(0o644);
        for (name, bytes) in entries {
            zip.start_file(name, options)?;
            zip.write_all(bytes)?;
        }
        zip.finish()?;
    }
    std::fs::rename(&tmp, out)?;
    // Beside the archive, for C hosts that link the model statically.
    let include = out.parent().unwrap_or(Path::new(".")).join("include");
    std::fs::create_dir_all(&include)?;
    std::fs::write(include.join(format!("{id}.h")), model_description::value_reference_header(&M::INFO, M::VARIABLES))?;
    Ok(())
}
