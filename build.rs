//! 1. Links the cdylib (the FMU's library, binaries/linux64/msqs.so) with fmu-build/exports.map,
//!    so that it exports the fmi2* functions only. The rlib, the CLI and the tests are unaffected.
//! 2. Tells the `msqs` binary which library it carries (`msqs fmu` writes it into every FMU):
//!    `MSQS_FMU_LIBRARY` at build time if set (scripts/build-wheel.sh: the library built with
//!    the `fmu` profile for glibc 2.17), else the cdylib of this same build. Cargo compiles the
//!    lib target (rlib and cdylib in one rustc run) before the binary that depends on it, so
//!    the file exists when the binary's `include_bytes!` reads it; a `cargo check`/`clippy`
//!    links no cdylib, so an empty placeholder stands in (`msqs fmu` then says it has none).
//! 3. Records the git commit for `generationTool` (`msqs VERSION (COMMIT)`).

use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let map = manifest.join("fmu-build/exports.map");
    println!("cargo:rerun-if-changed=fmu-build/exports.map");
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!(
            "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
            map.display()
        );
    }
    println!(
        "cargo:rustc-env=MSQS_FMU_LIBRARY_FILE={}",
        library().display()
    );
    println!("cargo:rustc-env=MSQS_COMMIT={}", commit(&manifest));
}

/// The FMU library the binary embeds.
fn library() -> PathBuf {
    println!("cargo:rerun-if-env-changed=MSQS_FMU_LIBRARY");
    if let Some(path) = std::env::var_os("MSQS_FMU_LIBRARY").filter(|p| !p.is_empty()) {
        let path = PathBuf::from(path);
        if !path.is_file() {
            panic!("MSQS_FMU_LIBRARY={} is not a file", path.display());
        }
        println!("cargo:rerun-if-changed={}", path.display());
        return path;
    }
    // OUT_DIR is <target dir>/<profile dir>/build/msqs-<hash>/out; the cdylib is linked to
    // <profile dir>/deps/libmsqs.so (no hash in a cdylib's file name).
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let deps = out
        .ancestors()
        .nth(3)
        .map(|profile| profile.join("deps"))
        .expect("OUT_DIR has a profile folder");
    let file = deps.join(cdylib_name());
    if !file.exists() {
        std::fs::create_dir_all(&deps).expect("cannot create the deps folder");
        std::fs::write(&file, b"").expect("cannot write the placeholder library");
    }
    file
}

fn cdylib_name() -> &'static str {
    match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("windows") => "msqs.dll",
        Ok("macos") => "libmsqs.dylib",
        _ => "libmsqs.so",
    }
}

/// The short git commit of the source tree, `MSQS_COMMIT` if set (scripts/build-wheel.sh sets
/// it), or `unknown` outside a git checkout. Read when this script runs, which is not after every
/// commit (tracking HEAD would rebuild the whole crate at each one): a development build may
/// carry an older commit; the wheel and `cargo install` (a fresh build) carry the right one.
fn commit(manifest: &Path) -> String {
    println!("cargo:rerun-if-env-changed=MSQS_COMMIT");
    if let Some(commit) = std::env::var("MSQS_COMMIT").ok().filter(|c| !c.is_empty()) {
        return commit;
    }
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(manifest)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|c| !c.is_empty())
        .unwrap_or_else(|| "unknown".to_string())
}
