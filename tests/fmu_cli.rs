//! `msqs fmu`: what it writes (the library it carries, the deck, the build options with the
//! library's digest), what it prints (the deck's warnings, the variables, the glibc floor) and
//! what it refuses (a deck it cannot read, with the line and column, and no FMU left behind).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use msqs::fmi::variables::{library_digest, BuildOptions};

fn deck(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/decks")
        .join(name)
}

/// A fresh empty folder under the system's temporary folder.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("msqs-fmu-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `msqs fmu ARGS` in `dir`: (exit code, stdout, stderr).
fn msqs_fmu(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_msqs"))
        .arg("fmu")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run msqs fmu");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn zip_entry(fmu: &Path, name: &str) -> Vec<u8> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut bytes = Vec::new();
    zip.by_name(name).unwrap().read_to_end(&mut bytes).unwrap();
    bytes
}

#[test]
fn writes_the_library_it_carries_and_records_its_digest() {
    let dir = scratch("digest");
    let oc3 = deck("OC3Hywind_MAP.dat");
    let (code, out, err) = msqs_fmu(
        &dir,
        &[oc3.to_str().unwrap(), "--inputs", "pose", "--depth", "320"],
    );
    assert_eq!(code, 0, "{err}");
    // Default name: the deck's, in the current folder.
    let fmu = dir.join("OC3Hywind_MAP.fmu");
    assert!(
        out.contains(&format!("wrote {}", fmu.canonicalize().unwrap().display())),
        "{out}"
    );
    assert!(out.contains("6 inputs,"), "{out}");
    assert!(out.contains("0 deck warnings"), "{out}");
    assert!(out.contains("needs glibc >= 2."), "{out}");
    let library = zip_entry(&fmu, "binaries/linux64/msqs.so");
    assert!(library.starts_with(b"\x7fELF"), "an ELF library");
    let options = BuildOptions::from_text(
        &String::from_utf8(zip_entry(&fmu, "resources/build.txt")).unwrap(),
    )
    .unwrap();
    assert_eq!(options.library, library_digest(&library));
    assert_eq!(options.depth, Some(320.0));
    assert_eq!(
        zip_entry(&fmu, "resources/OC3Hywind_MAP.dat"),
        std::fs::read(&oc3).unwrap()
    );
    let xml = String::from_utf8(zip_entry(&fmu, "modelDescription.xml")).unwrap();
    assert!(
        xml.contains(&format!(
            "generationTool=\"msqs {} (",
            env!("CARGO_PKG_VERSION")
        )),
        "{}",
        &xml[..400]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn prints_the_decks_warnings() {
    let dir = scratch("warnings");
    let mut text = std::fs::read_to_string(deck("OC3Hywind_MAP.dat")).unwrap();
    text.push_str("wave_kinematics\n");
    std::fs::write(dir.join("oc3.dat"), text).unwrap();
    let (code, out, err) = msqs_fmu(&dir, &["oc3.dat", "--depth", "320", "-o", "w.fmu"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("oc3.dat: deck line 18, column 1: warning: option 'wave_kinematics'"),
        "{err}"
    );
    assert!(out.contains("; 1 deck warning\n"), "{out}");
    assert!(dir.join("w.fmu").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_deck_that_is_not_utf8_is_located_and_no_fmu_is_left() {
    let dir = scratch("utf8");
    let mut bytes = std::fs::read(deck("OC3Hywind_MAP.dat")).unwrap();
    // A Latin-1 degree sign (0xb0) after "ok, " on a new second line: line 2, column 5.
    let first_line_end = bytes.iter().position(|&b| b == b'\n').unwrap();
    bytes.splice(
        first_line_end + 1..first_line_end + 1,
        b"ok, \xb0C\n".iter().copied(),
    );
    std::fs::write(dir.join("latin1.dat"), bytes).unwrap();
    let (code, _, err) = msqs_fmu(&dir, &["latin1.dat", "--depth", "320"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("latin1.dat: deck line 2, column 5: expected UTF-8") && err.contains("\\xb0"),
        "{err}"
    );
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(left.len(), 1, "only the deck: no FMU, no partial file");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn refuses_an_output_that_is_not_an_fmu_and_a_deck_without_vessel_nodes() {
    let dir = scratch("refuses");
    let fig8 = deck("fig8.map");
    let (code, _, err) = msqs_fmu(&dir, &[fig8.to_str().unwrap(), "-o", "fig8.zip"]);
    assert_eq!(code, 2);
    assert!(err.contains("ends in .fmu"), "{err}");
    let text = std::fs::read_to_string(deck("fig4.map")).unwrap();
    let no_vessel = text.replace("Vessel", "Fix").replace("vessel", "fix");
    std::fs::write(dir.join("fixed.map"), no_vessel).unwrap();
    let (code, _, err) = msqs_fmu(&dir, &["fixed.map"]);
    assert_eq!(code, 2, "{err}");
    assert!(!dir.join("fixed.fmu").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
