//! Links the cdylib (the FMU binary, binaries/linux64/msqs.so) with fmu-build/exports.map, so
//! that it exports the fmi2* functions only. The rlib, the CLI and the tests are unaffected.

fn main() {
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu-build/exports.map");
    println!("cargo:rerun-if-changed=fmu-build/exports.map");
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!(
            "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
            map.display()
        );
    }
}
