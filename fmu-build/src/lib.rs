//! Writes an FMI 2.0 co-simulation FMU: modelDescription.xml, the library
//! (binaries/linux64/NAME.so) and resources/ zipped into NAME.fmu. The packaging step of the
//! design card; it knows nothing about moorings: `msqs fmu` (src/cli/fmu.rs) gives it the
//! modelDescription (`msqs::fmi::description`), the library it carries and the resources.

pub mod library;

use std::io::Write;
use std::path::Path;

use model_description as md;

/// A file of the FMU's resources/ folder.
pub struct Resource<'a> {
    /// Its name inside resources/ (no folders).
    pub name: &'a str,
    pub bytes: &'a [u8],
}

/// Writes `output`: modelDescription.xml, `binaries/linux64/<modelIdentifier>.so` (mode 0755)
/// and `resources/<name>` for each resource (zip entry names use '/'). The file is written to a
/// temporary name beside `output` and renamed, so that a failed write leaves no half FMU.
pub fn package(
    output: &Path,
    description: &md::ModelDescription,
    library: &[u8],
    resources: &[Resource],
) -> Result<(), String> {
    if library.is_empty() {
        return Err("the FMU's library is empty".to_string());
    }
    let file_name = output
        .file_name()
        .ok_or_else(|| format!("{} names no file", output.display()))?;
    let partial = output.with_file_name(format!(".{}.partial", file_name.to_string_lossy()));
    let result = write_zip(&partial, description, library, resources);
    let result = result.and_then(|()| {
        std::fs::rename(&partial, output)
            .map_err(|e| format!("cannot write {}: {e}", output.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result
}

fn write_zip(
    path: &Path,
    description: &md::ModelDescription,
    library: &[u8],
    resources: &[Resource],
) -> Result<(), String> {
    let file = std::fs::File::create(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let xml = description.to_xml();
    let mut entries: Vec<(String, &[u8], zip::write::SimpleFileOptions)> = vec![
        ("modelDescription.xml".to_string(), xml.as_bytes(), deflated),
        (
            format!(
                "binaries/linux64/{}.so",
                description.co_simulation.model_identifier
            ),
            library,
            deflated.unix_permissions(0o755),
        ),
    ];
    for resource in resources {
        if resource.name.is_empty() || resource.name.contains(['/', '\\']) {
            return Err(format!("bad resource file name {:?}", resource.name));
        }
        entries.push((
            format!("resources/{}", resource.name),
            resource.bytes,
            deflated,
        ));
    }
    for (name, bytes, file_options) in entries {
        zip.start_file(name.clone(), file_options)
            .map_err(|e| format!("{}: {name}: {e}", path.display()))?;
        zip.write_all(bytes)
            .map_err(|e| format!("{}: {name}: {e}", path.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}
