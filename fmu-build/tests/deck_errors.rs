//! `fmu-build` refuses a deck it cannot read before it builds anything, with the line and
//! column of the fault, as `msqs check` reports it.

use std::path::Path;
use std::process::Command;

#[test]
fn a_deck_that_is_not_utf8_is_located() {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut bytes = std::fs::read(workspace.join("tests/data/decks/OC3Hywind_MAP.dat")).unwrap();
    // A Latin-1 degree sign (0xb0) after "ok, " on a new second line: line 2, column 5.
    let first_line_end = bytes.iter().position(|&b| b == b'\n').unwrap();
    bytes.splice(
        first_line_end + 1..first_line_end + 1,
        b"ok, \xb0C\n".iter().copied(),
    );
    let dir = std::env::temp_dir().join(format!("fmu-build-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let deck = dir.join("latin1.dat");
    std::fs::write(&deck, bytes).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fmu-build"))
        .arg(&deck)
        .args(["--depth", "320", "-o"])
        .arg(dir.join("latin1.fmu"))
        .output()
        .expect("run fmu-build");
    let err = String::from_utf8_lossy(&out.stderr);
    let wrote = dir.join("latin1.fmu").exists();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("latin1.dat: deck line 2, column 5: expected UTF-8") && err.contains("\\xb0"),
        "{err}"
    );
    assert!(!wrote, "no FMU for a bad deck");
}
