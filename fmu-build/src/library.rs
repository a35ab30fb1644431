//! The FMU's binary, binaries/linux64/msqs.so: msqs's cdylib built with Cargo.toml's `fmu`
//! profile (no debug info, stripped, LTO) and linked with fmu-build/exports.map (build.rs: only
//! the fmi2* functions exported), by one of two toolchains:
//!
//! - `zig`: `cargo-zigbuild zigbuild --target x86_64-unknown-linux-gnu.2.17`, which links against
//!   glibc 2.17's symbol versions (manylinux2014: any Linux since about 2014) and zig's own
//!   libunwind (no libgcc_s). cargo-zigbuild and zig come from PyPI (`cargo-zigbuild`, `ziglang`:
//!   scripts/requirements-build.txt, installed into .venv by scripts/venv.sh);
//! - `host`: `cargo build --profile fmu`; the binary needs the glibc of the machine that built it.
//!
//! `auto` takes zig when cargo-zigbuild and a zig are found, else host. Every build says on
//! stderr which toolchain it used and what the binary needs (its highest GLIBC_ symbol version,
//! read from the built file).

use std::fmt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use object::read::elf::ElfFile64;
use object::{Endianness, Object, ObjectSymbol};

/// The cargo profile of the FMU's binary (Cargo.toml).
pub const PROFILE: &str = "fmu";
/// The oldest glibc the zig toolchain builds for.
pub const GLIBC_FLOOR: &str = "2.17";
/// The Rust target the zig toolchain builds for (with `.2.17` appended for cargo-zigbuild).
pub const ZIG_TARGET: &str = "x86_64-unknown-linux-gnu";

/// Which toolchain builds the library.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Toolchain {
    /// zig if found, else host.
    Auto,
    /// cargo build with the machine's linker and glibc.
    Host,
    /// cargo-zigbuild for glibc 2.17; an error if it or zig is missing.
    Zig,
}

impl Toolchain {
    pub fn parse(text: &str) -> Result<Toolchain, String> {
        match text {
            "auto" => Ok(Toolchain::Auto),
            "host" => Ok(Toolchain::Host),
            "zig" => Ok(Toolchain::Zig),
            _ => Err(format!("--toolchain must be auto, host or zig, got {text}")),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Toolchain::Auto => "auto",
            Toolchain::Host => "host",
            Toolchain::Zig => "zig",
        }
    }
}

/// A symbol version such as GLIBC_2.3.4, as its numbers (compared in order).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct GlibcVersion(pub Vec<u32>);

impl GlibcVersion {
    /// "GLIBC_2.14" -> 2.14; None for other names (GLIBC_PRIVATE, GCC_3.0, ...).
    pub fn parse(name: &str) -> Option<GlibcVersion> {
        let numbers = name.strip_prefix("GLIBC_")?;
        numbers
            .split('.')
            .map(|n| n.parse().ok())
            .collect::<Option<Vec<u32>>>()
            .map(GlibcVersion)
    }
}

impl fmt::Display for GlibcVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(|n| n.to_string()).collect();
        write!(f, "{}", parts.join("."))
    }
}

/// What a built library needs and offers, read from its ELF dynamic section.
#[derive(Clone, Debug)]
pub struct Elf {
    /// The highest GLIBC_ version among the symbol versions it requires (None: none).
    pub glibc: Option<GlibcVersion>,
    /// The libraries it needs (DT_NEEDED), in order.
    pub needed: Vec<String>,
    /// The symbols it exports (defined, non-local dynamic symbols), sorted.
    pub exports: Vec<String>,
}

/// Reads `path` (an x86_64 ELF shared library) with the `object` crate.
pub fn inspect(path: &Path) -> Result<Elf, String> {
    let fail = |e: object::Error| format!("{}: {e}", path.display());
    let data = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let file = ElfFile64::<Endianness>::parse(&*data).map_err(fail)?;
    let endian = file.endian();
    let sections = file.elf_section_table();
    let mut glibc: Option<GlibcVersion> = None;
    let mut needed = Vec::new();
    if let Some((mut needs, link)) = sections.gnu_verneed(endian, &*data).map_err(fail)? {
        let strings = sections.strings(endian, &*data, link).map_err(fail)?;
        while let Some((_, mut versions)) = needs.next().map_err(fail)? {
            while let Some(version) = versions.next().map_err(fail)? {
                let name = version.name(endian, strings).map_err(fail)?;
                if let Some(v) = GlibcVersion::parse(&String::from_utf8_lossy(name)) {
                    glibc = glibc.max(Some(v));
                }
            }
        }
    }
    let dynamic = file.elf_dynamic_table().map_err(fail)?;
    for entry in dynamic.iter().filter(|d| d.tag == object::elf::DT_NEEDED) {
        let name = dynamic.string(entry).map_err(fail)?;
        needed.push(String::from_utf8_lossy(name).into_owned());
    }
    let mut exports: Vec<String> = file
        .dynamic_symbols()
        .filter(|s| s.is_definition() && !s.is_local())
        .filter_map(|s| s.name().ok().map(str::to_string))
        .filter(|name| !name.is_empty())
        .collect();
    exports.sort();
    exports.dedup();
    Ok(Elf {
        glibc,
        needed,
        exports,
    })
}

/// The library fmu-build packages, and how it was built.
#[derive(Clone, Debug)]
pub struct Library {
    pub path: PathBuf,
    /// `Host` or `Zig`: the toolchain that built it.
    pub toolchain: Toolchain,
    pub elf: Elf,
}

/// cargo-zigbuild, found, with the environment it needs to find zig.
struct ZigBuild {
    tool: PathBuf,
    env: Vec<(&'static str, PathBuf)>,
}

/// Finds cargo-zigbuild (on PATH, else in the workspace's .venv/bin) and checks that it finds a
/// zig (`cargo-zigbuild zig cc -- --version`, its own lookup: CARGO_ZIGBUILD_ZIG_PATH, `zig` on
/// PATH, or the `ziglang` package of CARGO_ZIGBUILD_PYTHON_PATH or python3). A cargo-zigbuild
/// installed by pip has the python of its environment beside it, which has ziglang: that one is
/// passed as CARGO_ZIGBUILD_PYTHON_PATH unless one of those variables is set.
fn find_zigbuild(workspace: &Path) -> Result<ZigBuild, String> {
    let venv_tool = workspace.join(".venv/bin/cargo-zigbuild");
    let on_path = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|dir| dir.join("cargo-zigbuild"))
            .find(|p| p.is_file())
    });
    let tool = on_path
        .or_else(|| venv_tool.is_file().then_some(venv_tool))
        .ok_or_else(|| {
            "cargo-zigbuild is neither on PATH nor in .venv/bin (scripts/venv.sh installs it \
             with ziglang, from scripts/requirements-build.txt)"
                .to_string()
        })?;
    let mut env = Vec::new();
    let python = tool.with_file_name("python3");
    if std::env::var_os("CARGO_ZIGBUILD_ZIG_PATH").is_none()
        && std::env::var_os("CARGO_ZIGBUILD_PYTHON_PATH").is_none()
        && python.is_file()
    {
        env.push(("CARGO_ZIGBUILD_PYTHON_PATH", python));
    }
    let probe = Command::new(&tool)
        .args(["zig", "cc", "--", "--version"])
        .envs(env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run {}: {e}", tool.display()))?;
    if !probe.status.success() {
        let reason = String::from_utf8_lossy(&probe.stderr);
        let reason = reason.lines().next().unwrap_or("").trim();
        return Err(format!(
            "{} finds no zig ({reason}; pip install ziglang next to it, or set \
             CARGO_ZIGBUILD_ZIG_PATH)",
            tool.display()
        ));
    }
    Ok(ZigBuild { tool, env })
}

/// Builds the library with `toolchain` (cargo decides whether anything needs rebuilding),
/// reads what it needs, and says so on stderr: which toolchain, the glibc it needs, and any
/// export besides the fmi2* functions.
pub fn build(workspace: &Path, toolchain: Toolchain) -> Result<Library, String> {
    let zig = match toolchain {
        Toolchain::Host => None,
        Toolchain::Zig => {
            Some(find_zigbuild(workspace).map_err(|e| format!("--toolchain zig: {e}"))?)
        }
        Toolchain::Auto => match find_zigbuild(workspace) {
            Ok(zig) => Some(zig),
            Err(e) => {
                eprintln!("fmu-build: no zig toolchain: {e}");
                None
            }
        },
    };
    // --no-default-features: the library without the binary's `png` feature (resvg), which
    // it never uses: the FMU's build does not compile it.
    let common = [
        "--profile",
        PROFILE,
        "--lib",
        "-p",
        "msqs",
        "--no-default-features",
        "--message-format=json-render-diagnostics",
    ];
    let (mut command, description) = match &zig {
        Some(zig) => {
            let target = format!("{ZIG_TARGET}.{GLIBC_FLOOR}");
            let mut command = Command::new(&zig.tool);
            command
                .arg("zigbuild")
                .args(common)
                .args(["--target", &target]);
            command.envs(zig.env.iter().map(|(k, v)| (k, v)));
            // Not from the workspace's root: zig writes its include paths (which cargo-zigbuild
            // hands to bindgen, for fmi-sys's build script) relative to the working directory
            // when zig lies below it (.venv/...), and the build script runs elsewhere.
            command.current_dir(workspace.join("fmu-build"));
            let description = format!(
                "{} zigbuild --profile {PROFILE} --target {target}",
                zig.tool.display()
            );
            (command, description)
        }
        None => {
            let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
            let mut command = Command::new(cargo);
            command.arg("build").args(common).current_dir(workspace);
            (command, format!("cargo build --profile {PROFILE}"))
        }
    };
    let output = command
        .stderr(Stdio::inherit())
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run {description}: {e}"))?;
    if !output.status.success() {
        return Err(format!("{description} failed (see above)"));
    }
    let path = cdylib(&String::from_utf8_lossy(&output.stdout))
        .ok_or("cargo built msqs but reported no .so (is crate-type cdylib set?)")?;
    let elf = inspect(&path)?;
    let used = if zig.is_some() {
        Toolchain::Zig
    } else {
        Toolchain::Host
    };
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let needs = elf
        .glibc
        .as_ref()
        .map_or("?".to_string(), |v| v.to_string());
    eprintln!(
        "fmu-build: toolchain {} ({description}): {} ({} kB), needs glibc >= {needs}",
        used.name(),
        path.display(),
        size.div_ceil(1000),
    );
    let floor = GlibcVersion::parse(&format!("GLIBC_{GLIBC_FLOOR}")).expect("a glibc version");
    if used == Toolchain::Host {
        eprintln!(
            "fmu-build: the host toolchain links against this machine's glibc: the FMU loads \
             only where glibc >= {needs}; for glibc {GLIBC_FLOOR}, install cargo-zigbuild and \
             ziglang (./demo and ./run-tests put them in .venv) and use --toolchain zig"
        );
    } else if elf.glibc.as_ref().is_some_and(|v| *v > floor) {
        eprintln!("fmu-build: warning: the zig build needs glibc {needs}, above {GLIBC_FLOOR}");
    }
    let extra: Vec<&str> = elf
        .exports
        .iter()
        .filter(|s| !s.starts_with("fmi2"))
        .map(String::as_str)
        .collect();
    if !extra.is_empty() {
        eprintln!(
            "fmu-build: warning: {} exports {} besides the fmi2* functions (name them in \
             fmu-build/exports.map's local list)",
            path.display(),
            extra.join(", ")
        );
    }
    Ok(Library {
        path,
        toolchain: used,
        elf,
    })
}

/// The .so among cargo's JSON messages for the msqs library.
fn cdylib(messages: &str) -> Option<PathBuf> {
    messages
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == "msqs")
        .filter_map(|m| m["filenames"].as_array().cloned())
        .flatten()
        .filter_map(|f| f.as_str().map(PathBuf::from))
        .find(|f| f.extension().is_some_and(|e| e == "so"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_versions_compare_by_number() {
        let v = |s: &str| GlibcVersion::parse(s).expect(s);
        assert!(v("GLIBC_2.14") > v("GLIBC_2.3.4"));
        assert!(v("GLIBC_2.3.4") > v("GLIBC_2.3"));
        assert!(v("GLIBC_2.17") < v("GLIBC_2.35"));
        assert_eq!(v("GLIBC_2.3.4").to_string(), "2.3.4");
        assert_eq!(GlibcVersion::parse("GLIBC_PRIVATE"), None);
        assert_eq!(GlibcVersion::parse("GCC_3.0"), None);
    }

    #[test]
    fn toolchain_names_round_trip() {
        for t in [Toolchain::Auto, Toolchain::Host, Toolchain::Zig] {
            assert_eq!(Toolchain::parse(t.name()), Ok(t));
        }
        assert!(Toolchain::parse("gcc").is_err());
    }
}
