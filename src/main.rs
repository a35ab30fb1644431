//! The `msqs` command line. Parsing arguments and printing results only: no solver logic.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

#[derive(Parser)]
#[command(
    name = "msqs",
    version,
    about = "Multisegmented quasi-static (MSQS) mooring model: elastic catenary lines with \
             seabed contact and friction, joined at nodes whose force balance is solved together"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve one catenary element (paper Eqs. 1-10) for its spans, or every case of a file.
    ///
    /// Signs: H >= 0 pulls the fairlead towards the anchor, V > 0 pulls the fairlead down,
    /// HA pulls the anchor towards the fairlead, VA > 0 pulls the anchor up. K_fairlead is
    /// [[dH/dl, dH/dh], [dV/dl, dV/dh]] with the anchor fixed [N/m]; in JSON an infinite
    /// entry (a line lying flat on the seabed, dV/dh) is written as null.
    Element(cli::element::ElementArgs),
    /// Solve a mooring system from a deck (the paper's format or MAP++'s), at a vessel pose.
    Solve(cli::solve::SolveArgs),
    /// Read a deck and report its unknowns and equations without solving.
    Check(cli::solve::CheckArgs),
    /// Seeded random scenes in families, each solved and checked independently of the solver.
    Stress(cli::stress::StressArgs),
    /// Run time against error for the benchmark scenes and tolerances, and what the FMU
    /// skips, measured: a markdown report (`--write docs`: docs/benchmarks.md and .svg).
    Bench(cli::bench::BenchArgs),
    /// Write an R x C farm of platforms (one body each) as a deck: anchor lines on the outside,
    /// shared lines (optionally with midspan buoys) or shared anchors between neighbours, each
    /// sized to the horizontal tension at rest of the lines it replaces; prints what it made.
    Farm(cli::farm::FarmArgs),
    /// Write an FMI 2.0 co-simulation FMU of a deck (the paper's format or MAP++'s) with the
    /// FMU library this program carries: no compiler needed. Prints the deck's warnings, the
    /// FMU's variables, the glibc its library needs and where it wrote it.
    Fmu(cli::fmu::FmuArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Element(args) => cli::element::run(&args),
        Command::Solve(args) => cli::solve::run(&args),
        Command::Check(args) => cli::solve::check(&args),
        Command::Stress(args) => cli::stress::run(&args),
        Command::Bench(args) => cli::bench::run(&args),
        Command::Farm(args) => cli::farm::run(&args),
        Command::Fmu(args) => cli::fmu::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(message) => {
            eprintln!("msqs: {message}");
            ExitCode::from(2)
        }
    }
}
