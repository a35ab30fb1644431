//! `msqs fmu DECK [--inputs nodes|pose] [--depth D] [--rho R] [--g G] [-o NAME.fmu]`: writes an
//! FMI 2.0 co-simulation FMU of a deck, with the FMU library this binary carries (build.rs).
//! No compiler is involved: the library does not depend on the deck, which travels in the
//! FMU's resources/ with the build options.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;

use super::solve::EnvironmentArgs;
use msqs::fmi::description::{self, MODEL_IDENTIFIER};
use msqs::fmi::variables::{self, BuildOptions, InputMode};

/// The FMU library this binary carries (see build.rs): binaries/linux64/msqs.so of every FMU it
/// writes. Empty in a binary built by `cargo check`/`clippy` (no cdylib linked).
static LIBRARY: &[u8] = include_bytes!(env!("MSQS_FMU_LIBRARY_FILE"));

#[derive(Args)]
pub struct FmuArgs {
    /// The deck (the paper's format or MAP++'s).
    deck: PathBuf,
    /// Inputs: `nodes` (x, y, z of every Vessel node) or `pose` (x, y, z, roll, pitch, yaw of
    /// every body, about its reference point).
    #[arg(long, default_value = "nodes", value_name = "nodes|pose", value_parser = input_mode)]
    inputs: InputMode,
    #[command(flatten)]
    environment: EnvironmentArgs,
    /// The FMU to write (default: the deck's name with .fmu, in the current directory).
    #[arg(short = 'o', long = "output", value_name = "NAME.fmu")]
    output: Option<PathBuf>,
}

fn input_mode(text: &str) -> Result<InputMode, String> {
    InputMode::parse(text).ok_or_else(|| format!("must be nodes or pose, got {text}"))
}

/// The library this binary carries, or why there is none.
pub fn library() -> Result<&'static [u8], String> {
    if LIBRARY.is_empty() {
        Err(
            "this msqs binary carries no FMU library (it was built by `cargo check` or \
             `cargo clippy`, which link none): build it with `cargo build --release` or install \
             the msqs wheel"
                .to_string(),
        )
    } else {
        Ok(LIBRARY)
    }
}

pub fn run(args: &FmuArgs) -> Result<ExitCode, String> {
    let started = Instant::now();
    let library = library()?;
    let elf = fmu_build::library::inspect(library)
        .map_err(|e| format!("the FMU library this msqs carries is not a Linux library: {e}"))?;
    let deck_path = &args.deck;
    let located = |e: String| format!("{}: {e}", deck_path.display());
    let bytes = std::fs::read(deck_path)
        .map_err(|e| format!("cannot read {}: {e}", deck_path.display()))?;
    // As `msqs solve` reads a deck: bytes that are not UTF-8 are an error at their line and
    // column.
    let deck_text = msqs::deck::utf8(&bytes).map_err(|e| located(e.to_string()))?;
    let stem = deck_path
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .unwrap_or("msqs")
        .to_string();
    let deck_file = resource_name(deck_path);
    let options = BuildOptions {
        input_mode: args.inputs,
        depth: args.environment.depth,
        rho: args.environment.rho,
        g: args.environment.g,
        deck_file,
        library: variables::library_digest(library),
    };
    let (model, warnings) =
        description::model_description(deck_text, &options, &stem).map_err(located)?;
    for warning in &warnings {
        eprintln!("msqs: {}: {warning}", deck_path.display());
    }
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.fmu")));
    if output.extension().and_then(|e| e.to_str()) != Some("fmu") {
        return Err(format!(
            "-o {}: an FMU's file name ends in .fmu",
            output.display()
        ));
    }
    let build = options.to_text();
    let resources = [
        fmu_build::Resource {
            name: &options.deck_file,
            bytes: deck_text.as_bytes(),
        },
        fmu_build::Resource {
            name: variables::BUILD_OPTIONS_FILE,
            bytes: build.as_bytes(),
        },
    ];
    fmu_build::package(&output, &model, library, &resources)?;
    print_summary(&output, &model, &elf, warnings.len(), started);
    Ok(ExitCode::SUCCESS)
}

/// The deck's file name in resources/: its own name, unless that is the build options' file
/// or not plain (then `deck.map`).
fn resource_name(deck: &Path) -> String {
    match deck.file_name().and_then(|s| s.to_str()) {
        Some(name) if name != variables::BUILD_OPTIONS_FILE && !name.starts_with('.') => {
            name.to_string()
        }
        _ => "deck.map".to_string(),
    }
}

/// What was written, on stdout: the file, the variables by causality, the library's glibc
/// floor, the GUID, the warnings' count and the time taken.
fn print_summary(
    output: &Path,
    model: &model_description::ModelDescription,
    elf: &fmu_build::library::Elf,
    warnings: usize,
    started: Instant,
) {
    use model_description::Causality;
    let count = |c: Causality| {
        model
            .model_variables
            .iter()
            .filter(|v| v.causality == c)
            .count()
    };
    let size = std::fs::metadata(output).map_or(0, |m| m.len());
    let shown = std::fs::canonicalize(output).unwrap_or_else(|_| output.to_path_buf());
    println!(
        "msqs fmu: wrote {} ({:.1} kB, {:.2} s)",
        shown.display(),
        size as f64 / 1e3,
        started.elapsed().as_secs_f64()
    );
    println!(
        "  {} inputs, {} outputs, {} parameters; {} deck warning{}",
        count(Causality::Input),
        count(Causality::Output),
        count(Causality::Parameter),
        warnings,
        if warnings == 1 { "" } else { "s" }
    );
    println!(
        "  binaries/linux64/{MODEL_IDENTIFIER}.so: needs glibc >= {}, {} fmi2 exports; \
         GUID {}; {}",
        elf.glibc
            .as_ref()
            .map_or("(none)".to_string(), |v| v.to_string()),
        elf.exports.iter().filter(|e| e.starts_with("fmi2")).count(),
        model.guid,
        model.generation_tool.as_deref().unwrap_or("")
    );
}
