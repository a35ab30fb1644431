//! What the tests and the bench of this crate share: the release `msqs` binary, and FMUs
//! written by its `msqs fmu` (the one way to make an FMU).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use msqs::fmi::variables::BuildOptions;

pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu-build sits in the workspace")
        .to_path_buf()
}

/// The release msqs binary, built (or found up to date) once per process.
pub fn msqs() -> &'static Path {
    static BINARY: OnceLock<PathBuf> = OnceLock::new();
    BINARY.get_or_init(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
        let status = std::process::Command::new(cargo)
            .args(["build", "-q", "--release", "-p", "msqs", "--bin", "msqs"])
            .current_dir(workspace())
            .status()
            .expect("run cargo");
        assert!(status.success(), "cargo build --release --bin msqs failed");
        std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| workspace().join("target"))
            .join("release/msqs")
    })
}

/// Writes `fmu` from the bundled deck `deck` with `msqs fmu DECK ARGS -o FMU`.
pub fn msqs_fmu(deck: &str, args: &[&str], fmu: &Path) {
    let out = std::process::Command::new(msqs())
        .arg("fmu")
        .arg(workspace().join("tests/data/decks").join(deck))
        .args(args)
        .arg("-o")
        .arg(fmu)
        .output()
        .expect("run msqs fmu");
    assert!(
        out.status.success(),
        "msqs fmu: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A file of the FMU (a zip), as text.
pub fn fmu_file(fmu: &Path, name: &str) -> String {
    let file = std::fs::File::open(fmu).expect("open the FMU");
    let mut zip = zip::ZipArchive::new(file).expect("the FMU is a zip");
    let mut text = String::new();
    std::io::Read::read_to_string(&mut zip.by_name(name).expect(name), &mut text)
        .expect("read a file of the FMU");
    text
}

/// The build options `msqs fmu` recorded in the FMU's resources/build.txt.
pub fn packaged_options(fmu: &Path) -> BuildOptions {
    BuildOptions::from_text(&fmu_file(fmu, "resources/build.txt")).expect("build.txt")
}
