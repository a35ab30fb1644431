//! Farms: an R x C array of floating platforms in one deck, each platform one body (what
//! `msqs farm` writes; the benchmarks and the stress generator call [`generate`] too).
//!
//! Layout: the platforms sit on a square grid of pitch `spacing`, centred on the origin; body
//! `r C + c + 1` (row r from the lowest y, column c from the lowest x, row-major) has its
//! reference point at its platform's centre, z = 0 (or at the z of the body of a platform deck
//! with a BODIES section, whose reference point is put above the origin). Every platform is a
//! copy of one platform's mooring (the built-in OC3-like spar with four lines at 0, 90, 180
//! and 270 degrees, or the lines of a one-body deck) translated to its place. Between grid
//! neighbours:
//!
//! - no option: each platform keeps all its lines (the spacing must then keep the anchor
//!   circles apart);
//! - `shared`: the two facing lines (the fairleads closest in azimuth to the neighbour, within
//!   30 degrees) are replaced by one line from fairlead to fairlead, optionally with a midspan
//!   buoy (`buoys`);
//! - `shared_anchors`: the two facing lines end on one anchor on the seabed midway between the
//!   platforms;
//! - both: shared lines between row neighbours (along x), shared anchors between column
//!   neighbours (along y).
//!
//! Every new line is sized (its unstretched length, by bisection on [`crate::element::solve`])
//! so that its horizontal tension on the platform at rest equals that of the line it replaces:
//! each platform's mean horizontal load and yaw moment are then those of the lone platform
//! (zero for the symmetric default), while the vertical loads differ (a shared line hangs
//! between two platforms). A shared line must hang clear of the seabed: one catenary element
//! has seabed contact only from an anchor on the seabed, so a free span touching the seabed
//! would be modelled as sagging through it.
//!
//! The deck is written in MAP++'s format with every anchor at a numeric z (so the water depth
//! is the deepest anchor's unless said otherwise), a BODIES section, and a comment header
//! saying what made it.
//!
//! The modules, in the order the generator uses them: `platform` reads the platform, `layout`
//! plans the grid, `rest` and `shared` size the lines, `spacing` picks the pitch, `build` lays
//! the deck out (`out`), `balance` estimates the loads at rest, `write` writes the text with
//! the numbers of `written`; `summary` is what the caller gets, `error` why it got nothing.

mod balance;
mod build;
mod error;
mod layout;
mod out;
mod platform;
mod rest;
mod shared;
mod spacing;
mod summary;
mod write;
mod written;

pub use error::{FarmError, Hint, Item, NoSharedLines};
pub use summary::{Balance, BodyInfo, Buoy, Farm, GridAxis, LineKind, Link, Sizing, Summary};

use layout::Layout;
use platform::PlatformModel;

/// The default platform: an OC3-Hywind-like spar (the line of OpenFAST's OC3Hywind_MAP.dat:
/// 0.09 m, 77.7066 kg/m, EA 384.243 MN, CB 0.001, fairleads 5.2 m from the centre at z = -70 m,
/// anchors 853.87 m from the centre on the seabed, 902.2 m long) with four lines instead of
/// three, at 0, 90, 180 and 270 degrees, so that a rectangular grid can share them. Its anchors
/// are at `depth` ([`OC3_DEPTH`] unless told otherwise).
pub const OC3_FOUR_LINE_SPAR: &str = "\
! OC3-Hywind-like spar with four lines (msqs farm's default platform)
---------------------- LINE DICTIONARY ---------------------------------------
LineType     Diam     MassDenInAir    EA        CB    CIntDamp   Ca   Cdn   Cdt
(-)          (m)      (kg/m)         (N)       (-)     (Pa-s)    (-)  (-)   (-)
Material     0.09      77.7066      384.243E6   0.001   1.0E8    0.6  -1.0  0.05
---------------------- NODE PROPERTIES ---------------------------------------
ID Attachment       X        Y       Z     M     B     FX    FY    FZ
(-)  (-)           (m)      (m)     (m)   (kg)  (m^3)  (N)   (N)   (N)
1    fix        853.87      0     depth   0     0     #     #     #
2    Vessel       5.2       0     -70.0   0     0     #     #     #
3    fix          0      853.87   depth   0     0     #     #     #
4    Vessel       0        5.2    -70.0   0     0     #     #     #
5    fix       -853.87      0     depth   0     0     #     #     #
6    Vessel      -5.2       0     -70.0   0     0     #     #     #
7    fix          0     -853.87   depth   0     0     #     #     #
8    Vessel       0       -5.2    -70.0   0     0     #     #     #
---------------------- LINE PROPERTIES ---------------------------------------
ID    LineType  UnstrLen    NodeAnch  NodeFair  Flags
(-)      (-)       (m)         (-)       (-)       (-)
1       Material   902.2        1         2        tension_fair tension_anch
2       Material   902.2        3         4        tension_fair tension_anch
3       Material   902.2        5         6        tension_fair tension_anch
4       Material   902.2        7         8        tension_fair tension_anch
";

/// The default platform's water depth [m] (OC3-Hywind's).
pub const OC3_DEPTH: f64 = 320.0;

/// A facing line may be replaced only if its fairlead's azimuth is within this of the
/// neighbour's direction [deg] (1e-6 deg more is let through: `repeat` copies at 120 deg are
/// 30 deg from the y axis only to rounding).
pub const MAX_MATCH_ANGLE_DEG: f64 = 30.0;

/// The default spacing with shared lines: the largest multiple of 10 m at which every shared
/// line (without buoys) keeps at least this fraction of the drop from its fairleads to the
/// seabed below its lowest point (0.5: the line's lowest point is at most halfway down).
pub const DEFAULT_CLEARANCE_FRACTION: f64 = 0.5;

/// A spacing is rejected when a shared line (or half of one, with a buoy) would come closer to
/// the seabed than this fraction of the drop from its fairleads to the seabed.
pub const MIN_CLEARANCE_FRACTION: f64 = 0.1;

/// A midspan buoy's net lift, as a fraction of the submerged weight of a line as long as the
/// fairlead-to-fairlead span (0.5 puts the buoy at about the fairleads' depth, the shared line
/// in a W whose halves each sag a quarter as much as the whole would).
pub const BUOY_LIFT_FRACTION: f64 = 0.5;

/// A buoy's mass as a fraction of the water it displaces (a steel buoy: M = 0.25 rho B).
pub const BUOY_MASS_FRACTION: f64 = 0.25;

/// At most this many bodies (a 100 x 100 farm; the deck's own caps on nodes and lines,
/// [`crate::deck::MAX_NODES`] and [`crate::deck::MAX_LINES`], are checked too).
pub const MAX_BODIES: usize = 10_000;

/// Which platform every body is a copy of.
#[derive(Debug, Clone, PartialEq)]
pub enum Platform {
    /// [`OC3_FOUR_LINE_SPAR`].
    Oc3Spar,
    /// The lines of a one-body deck (either format): its Vessel nodes are the fairleads,
    /// relative to the body's reference point (the origin, or its BODIES section's one body's);
    /// its Fix nodes are anchors.
    /// `name` names it in messages (e.g. the file name).
    Deck { name: String, text: String },
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct FarmSpec {
    /// Rows (along y), at least 1.
    pub rows: usize,
    /// Columns (along x), at least 1.
    pub cols: usize,
    /// Grid pitch [m]; `None`: the default (see [`generate`]).
    pub spacing: Option<f64>,
    /// Shared lines between neighbours (with `shared_anchors` too: between row neighbours,
    /// along x, only).
    pub shared: bool,
    /// Shared anchors between neighbours (with `shared` too: between column neighbours,
    /// along y, only).
    pub shared_anchors: bool,
    /// A midspan buoy on every shared line (needs `shared`).
    pub buoys: bool,
    /// The platform.
    pub platform: Platform,
    /// Water depth [m]: where a platform deck's `depth` anchors are, and the seabed the lines
    /// are sized against. Default: [`OC3_DEPTH`] for the built-in spar; for a platform deck,
    /// its deepest numeric anchor (a deck that writes `depth` needs it).
    pub depth: Option<f64>,
    /// The command line (or other provenance) written into the deck's comment header.
    pub command: Option<String>,
}

impl FarmSpec {
    /// A `rows` x `cols` farm of the default spar, no shared lines or anchors, default spacing.
    pub fn new(rows: usize, cols: usize) -> FarmSpec {
        FarmSpec {
            rows,
            cols,
            spacing: None,
            shared: false,
            shared_anchors: false,
            buoys: false,
            platform: Platform::Oc3Spar,
            depth: None,
            command: None,
        }
    }
}

/// The four grid directions, in azimuth order.
const EAST: usize = 0;
const NORTH: usize = 1;
const WEST: usize = 2;
const SOUTH: usize = 3;
const DIRECTION_NAMES: [&str; 4] = ["+x", "+y", "-x", "-y"];

/// Generates the farm.
///
/// The default spacing: with shared lines, the largest multiple of 10 m at which every shared
/// line (sized without buoys) keeps [`DEFAULT_CLEARANCE_FRACTION`] of the drop from its
/// fairleads to the seabed (for the default spar: 1020 m, sag 122.8 m of 250); without, twice
/// the largest anchor radius rounded up to 10 m (the anchor circles just apart: 1710 m), which
/// also caps the first. Errors (bad numbers, a platform that cannot be shared, a spacing at
/// which a line cannot be sized or a shared line would come within
/// [`MIN_CLEARANCE_FRACTION`] of the drop of the seabed) say why, with the numbers
/// ([`FarmError`]).
pub fn generate(spec: &FarmSpec) -> Result<Farm, FarmError> {
    check_spec(spec)?;
    let platform = PlatformModel::load(&spec.platform, spec.depth)?;
    let layout = Layout::new(spec, &platform)?;
    let (spacing, spacing_rule) = layout.spacing()?;
    layout.build(spacing, spacing_rule)
}

/// The spec's numbers, checked.
fn check_spec(spec: &FarmSpec) -> Result<(), FarmError> {
    if spec.rows == 0 || spec.cols == 0 {
        return Err(FarmError::EmptyGrid {
            rows: spec.rows,
            cols: spec.cols,
        });
    }
    if spec.rows.saturating_mul(spec.cols) > MAX_BODIES {
        return Err(FarmError::TooManyBodies {
            rows: spec.rows,
            cols: spec.cols,
        });
    }
    for (item, value) in [(Item::Spacing, spec.spacing), (Item::Depth, spec.depth)] {
        if let Some(value) = value {
            if !(value.is_finite() && value > 0.0) {
                return Err(FarmError::NotPositive { item, value });
            }
        }
    }
    if spec.buoys && !spec.shared {
        return Err(FarmError::BuoysWithoutSharedLines(NoSharedLines::NotAsked));
    }
    Ok(())
}
