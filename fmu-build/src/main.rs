//! `fmu-build DECK [--inputs nodes|pose] [--depth D] [--rho R] [--g G] [-o NAME.fmu]
//! [--toolchain auto|host|zig]`
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use msqs::fmi::variables::BuildOptions;

/// Package an msqs deck as an FMI 2.0 co-simulation FMU.
#[derive(Parser)]
#[command(name = "fmu-build", version)]
struct Args {
    /// The deck (the paper's format or MAP++'s).
    deck: PathBuf,
    /// Inputs: `nodes` (x, y, z of every Vessel node) or `pose` (platform x, y, z, roll, pitch,
    /// yaw about a reference point).
    #[arg(long, default_value = "nodes", value_parser = fmu_build::input_mode)]
    inputs: msqs::fmi::variables::InputMode,
    /// Water depth [m] (default: the deepest Fix node).
    #[arg(long)]
    depth: Option<f64>,
    /// Water density [kg/m^3] (default 1025).
    #[arg(long)]
    rho: Option<f64>,
    /// Gravity [m/s^2] (default 9.81).
    #[arg(long)]
    g: Option<f64>,
    /// The FMU to write (default: the deck's name with .fmu, in the current directory).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// How to build binaries/linux64/msqs.so: `zig` (cargo-zigbuild, for glibc 2.17: an error if
    /// it or zig is missing), `host` (cargo build: this machine's glibc) or `auto` (zig if found,
    /// else host).
    #[arg(long, default_value = "auto", value_parser = fmu_build::library::Toolchain::parse)]
    toolchain: fmu_build::library::Toolchain,
}

fn run(args: Args) -> Result<(), String> {
    let deck_bytes = std::fs::read(&args.deck)
        .map_err(|e| format!("cannot read {}: {e}", args.deck.display()))?;
    // As the msqs CLI reads a deck: bytes that are not UTF-8 are an error at their line and
    // column.
    let deck_text =
        msqs::deck::utf8(&deck_bytes).map_err(|e| format!("{}: {e}", args.deck.display()))?;
    let stem = args
        .deck
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("msqs")
        .to_string();
    let file_name = args
        .deck
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("deck.map")
        .to_string();
    let options = BuildOptions {
        input_mode: args.inputs,
        depth: args.depth,
        rho: args.rho,
        g: args.g,
        deck_file: file_name,
    };
    let description = fmu_build::model_description(deck_text, &options, &stem)
        .map_err(|e| format!("{}: {e}", args.deck.display()))?;
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .ok_or("cannot find the workspace")?;
    let library = fmu_build::library::build(&workspace, args.toolchain)?.path;
    let output = args
        .output
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.fmu")));
    fmu_build::package(&output, &description, &library, deck_text, &options)?;
    let count = |c| {
        description
            .model_variables
            .iter()
            .filter(|v| v.causality == c)
            .count()
    };
    eprintln!(
        "fmu-build: wrote {} ({} inputs, {} outputs, {} parameters; GUID {})",
        output.display(),
        count(model_description::Causality::Input),
        count(model_description::Causality::Output),
        count(model_description::Causality::Parameter),
        description.guid
    );
    Ok(())
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-build: {e}");
            ExitCode::from(2)
        }
    }
}
