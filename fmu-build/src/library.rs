//! The FMU's library, binaries/linux64/msqs.so, read from its ELF: the highest glibc symbol
//! version it needs (2.17 for a library linked by zig for manylinux2014), the libraries it
//! needs and what it exports (only the fmi2* functions: fmu-build/exports.map).

use std::fmt;
use std::path::Path;

use object::read::elf::ElfFile64;
use object::{Endianness, Object, ObjectSymbol};

/// The glibc the wheel's library is linked for (scripts/build-wheel.sh: zig, manylinux2014).
pub const GLIBC_FLOOR: &str = "2.17";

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

/// Reads the file at `path` (an x86_64 ELF shared library): [`inspect`].
pub fn inspect_file(path: &Path) -> Result<Elf, String> {
    let data = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    inspect(&data).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads an x86_64 ELF shared library's bytes with the `object` crate.
pub fn inspect(data: &[u8]) -> Result<Elf, String> {
    let fail = |e: object::Error| e.to_string();
    let file = ElfFile64::<Endianness>::parse(data).map_err(fail)?;
    let endian = file.endian();
    let sections = file.elf_section_table();
    let mut glibc: Option<GlibcVersion> = None;
    let mut needed = Vec::new();
    if let Some((mut needs, link)) = sections.gnu_verneed(endian, data).map_err(fail)? {
        let strings = sections.strings(endian, data, link).map_err(fail)?;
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
