//! `msqs farm --rows R --cols C [...] -o DECK`: writes an R x C farm deck
//! (msqs::tools::farm) and says what it made.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use msqs::numfmt::Eng;
use msqs::tools::farm::{
    self, FarmError, FarmSpec, GridAxis, Hint, Item, LineKind, Link, NoSharedLines, Platform,
    Summary,
};

#[derive(Args)]
pub struct FarmArgs {
    /// Rows of platforms (along y; row 0 at the lowest y).
    #[arg(long, value_name = "R")]
    rows: usize,
    /// Columns of platforms (along x).
    #[arg(long, value_name = "C")]
    cols: usize,
    /// Grid pitch [m]. Default: with --shared, the largest multiple of 10 m at which a shared
    /// line's lowest point stays at least halfway from its fairleads down to the seabed (1020 m
    /// for the default spar); otherwise twice the anchor radius, rounded up to 10 m (1710 m).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    spacing: Option<f64>,
    /// One shared line between neighbours (fairlead to fairlead) instead of their two facing
    /// lines, sized to the same horizontal tension at rest. With --shared-anchors: between row
    /// neighbours (along x) only.
    #[arg(long)]
    shared: bool,
    /// The two facing lines of neighbours end on one anchor midway. With --shared: between
    /// column neighbours (along y) only.
    #[arg(long = "shared-anchors")]
    shared_anchors: bool,
    /// A buoy at the middle of every shared line (a Connect node solved for), its halves sized
    /// to the same horizontal tension.
    #[arg(long)]
    buoys: bool,
    /// The platform: a deck of one platform's lines (Vessel nodes are the fairleads, relative
    /// to its centre at the origin; Fix nodes the anchors). Default: an OC3-like spar with four
    /// lines at 0, 90, 180 and 270 degrees.
    #[arg(long, value_name = "DECK")]
    platform: Option<PathBuf>,
    /// Water depth [m] (default: 320 m for the built-in spar; the platform deck's deepest
    /// anchor otherwise, required if it writes `depth`).
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    depth: Option<f64>,
    /// The deck to write (MAP++ format with a BODIES section; overwritten if it exists).
    #[arg(short = 'o', long = "output", value_name = "DECK")]
    output: PathBuf,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The command line as typed, for the deck's header (words with spaces quoted).
fn command_line() -> String {
    let mut words: Vec<String> = std::env::args().collect();
    if let Some(first) = words.first_mut() {
        *first = "msqs".to_string();
    }
    words
        .iter()
        .map(|w| {
            if w.is_empty() || w.contains(char::is_whitespace) {
                format!("'{w}'")
            } else {
                w.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The option that sets a farm item.
fn flag(item: Item) -> &'static str {
    match item {
        Item::Spacing => "--spacing",
        Item::Depth => "--depth",
    }
}

/// A hint with the options that follow it.
fn hint(h: Hint) -> &'static str {
    match h {
        Hint::ShareOrWiden => "share them with --shared or --shared-anchors, or widen the spacing",
        Hint::AddBuoys => "or add midspan buoys with --buoys",
        Hint::GiveSpacing => "pass --spacing to try one",
    }
}

/// The error in the command line's words: the options that set the items it names.
pub fn message(e: &FarmError) -> String {
    match e {
        FarmError::EmptyGrid { rows, cols } => {
            format!("a farm needs at least 1 row and 1 column, got --rows {rows} --cols {cols}")
        }
        FarmError::NotPositive { item, value } => format!(
            "{} must be a positive number of metres, got {value}",
            flag(*item)
        ),
        FarmError::BuoysWithoutSharedLines(why) => match why {
            NoSharedLines::NotAsked => {
                "--buoys puts a buoy on every shared line: it needs --shared".to_string()
            }
            NoSharedLines::SinglePlatform => {
                "--buoys: a single platform has no shared lines".to_string()
            }
            NoSharedLines::AnchorsAlongY => "--buoys: this farm has no shared lines (with \
                                             --shared-anchors too, shared lines run along x \
                                             only: it needs at least 2 columns)"
                .to_string(),
        },
        FarmError::Buoys(reason) => format!("--buoys: {reason}"),
        FarmError::Spacing {
            spacing,
            reason,
            hint: h,
        } => {
            let given = spacing.map_or(String::new(), |s| format!("--spacing {} m: ", Eng(s)));
            let h = h.map_or(String::new(), |h| format!(" ({})", hint(h)));
            format!("{given}{reason}{h}")
        }
        _ => e.to_string(),
    }
}

pub fn run(args: &FarmArgs) -> Result<ExitCode, String> {
    let platform = match &args.platform {
        None => Platform::Oc3Spar,
        Some(path) => {
            let bytes = std::fs::read(path)
                .map_err(|e| format!("cannot read the platform deck {}: {e}", path.display()))?;
            let text = msqs::deck::utf8(&bytes)
                .map_err(|e| format!("platform deck {}: {e}", path.display()))?;
            Platform::Deck {
                name: path.display().to_string(),
                text: text.to_string(),
            }
        }
    };
    let spec = FarmSpec {
        rows: args.rows,
        cols: args.cols,
        spacing: args.spacing,
        shared: args.shared,
        shared_anchors: args.shared_anchors,
        buoys: args.buoys,
        platform,
        depth: args.depth,
        command: Some(command_line()),
    };
    let made = farm::generate(&spec).map_err(|e| message(&e))?;
    std::fs::write(&args.output, &made.deck)
        .map_err(|e| format!("cannot write {}: {e}", args.output.display()))?;
    if args.json {
        let mut v = serde_json::to_value(&made.summary).map_err(|e| e.to_string())?;
        v["output"] = serde_json::json!(args.output.display().to_string());
        super::output::json(&v);
    } else {
        print_summary(&made.summary);
        outln!(
            "wrote {} ({} lines of text)",
            args.output.display(),
            made.deck.lines().count()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn kn(x: f64) -> String {
    format!("{:.3}", x / 1e3)
}

fn link_words(link: Link, buoys: bool) -> &'static str {
    match link {
        Link::None => "own lines",
        Link::SharedLine if buoys => "shared lines with midspan buoys",
        Link::SharedLine => "shared lines",
        Link::SharedAnchor => "shared anchors",
    }
}

fn print_summary(s: &Summary) {
    print_counts(s);
    print_sizing(s);
    print_buoys(s);
    print_balance(s);
    for n in &s.notes {
        outln!("note: {n}");
    }
}

/// The farm's spacing, water, neighbours, and how many bodies, lines, anchors, buoys, nodes
/// and elements it has.
fn print_counts(s: &Summary) {
    outln!(
        "msqs farm: {} x {} platforms: {}",
        s.rows,
        s.cols,
        s.platform
    );
    outln!("  spacing        {} m ({})", Eng(s.spacing), s.spacing_rule);
    outln!(
        "  water          depth {} m, rho {} kg/m^3, g {} m/s^2",
        Eng(s.depth),
        s.rho,
        s.g
    );
    let buoys = s.buoys > 0;
    let mut joined = Vec::new();
    if s.cols > 1 {
        joined.push(format!("along x {}", link_words(s.link_x, buoys)));
    }
    if s.rows > 1 {
        joined.push(format!("along y {}", link_words(s.link_y, buoys)));
    }
    if !joined.is_empty() {
        outln!("  neighbours     {}", joined.join("; "));
    }
    outln!(
        "  bodies         {} (ids 1-{} row-major from the lowest y; reference points at the \
         platform centres, z = 0; {} Vessel nodes each)",
        s.bodies.len(),
        s.bodies.len(),
        s.bodies.first().map_or(0, |b| b.nodes.len())
    );
    outln!(
        "  anchor lines   {} (platform lines copied)",
        s.anchor_lines
    );
    outln!("  shared lines   {}", s.shared_lines);
    outln!(
        "  shared anchors {} ({} lines ending on them)",
        s.shared_anchors,
        s.shared_anchor_lines
    );
    outln!("  buoys          {}", s.buoys);
    outln!(
        "  nodes          {} ({} Vessel, {} Fix, {} Connect)",
        s.nodes,
        s.vessel_nodes,
        s.fix_nodes,
        s.connect_nodes
    );
    outln!("  elements       {}", s.elements);
}

/// The sizing table: every class of line at rest.
fn print_sizing(s: &Summary) {
    outln!(
        "sizing at rest (H: horizontal tension on the platform; L as written, shown to 1e-6 m):"
    );
    outln!(
        "  {:<22} {:>5} {:>9} {:>8} {:>14} {:>11} {:>11} {:>9} {:>9} {:>8} {:>9}",
        "line",
        "count",
        "span m",
        "h m",
        "L m",
        "H kN",
        "target kN",
        "T_max kN",
        "lowest m",
        "sag m",
        "clear m"
    );
    for z in &s.sizing {
        let axis = z.axis.map_or("", |a| match a {
            GridAxis::X => " x",
            GridAxis::Y => " y",
        });
        let name = match z.kind {
            LineKind::Platform => format!("platform line {}", z.platform_line),
            LineKind::Shared => format!("shared{axis}"),
            LineKind::BuoyHalf => format!("shared{axis} half (buoy)"),
            LineKind::SharedAnchor => format!("shared anchor{axis} (l{})", z.platform_line),
        };
        let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
        outln!(
            "  {:<22} {:>5} {:>9.3} {:>8.3} {:>14.6} {:>11} {:>11} {:>9} {:>9} {:>8} {:>9}",
            name,
            z.count,
            z.span,
            z.h,
            z.length,
            kn(z.H),
            kn(z.target_H),
            kn(z.fairlead_tension),
            opt(z.lowest_z),
            opt(z.sag),
            opt(z.clearance)
        );
    }
}

/// Each axis's buoy.
fn print_buoys(s: &Summary) {
    let mut seen = Vec::new();
    for z in &s.sizing {
        if let Some(b) = z.buoy {
            if seen.contains(&z.axis) {
                continue;
            }
            seen.push(z.axis);
            outln!(
                "  buoy{}: B {} m^3, M {} kg, net lift {} kN, rest z {} m",
                z.axis
                    .map_or("", |a| if a == GridAxis::X { " x" } else { " y" }),
                b.volume,
                b.mass,
                kn(b.net_lift),
                b.z
            );
        }
    }
}

/// The balance of the bodies at rest, or why it was not estimated.
fn print_balance(s: &Summary) {
    match &s.balance {
        Some(b) => {
            outln!(
                "balance at rest (each line's element solve at the deck's positions): largest \
                 horizontal load on a body {} N, yaw moment {} N m (the lone platform: {} N, \
                 {} N m); vertical load {} to {} kN (the lone platform {} kN)",
                Eng(b.max_horizontal),
                Eng(b.max_yaw),
                Eng(b.platform_horizontal),
                Eng(b.platform_yaw),
                kn(b.min_vertical),
                kn(b.max_vertical),
                kn(b.platform_vertical)
            );
        }
        None => outln!(
            "balance at rest: not estimated (the platform has Connect nodes or solved lengths; \
             solve the deck)"
        ),
    }
}
