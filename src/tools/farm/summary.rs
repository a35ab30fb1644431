//! What a generated farm holds: its bodies, its classes of lines with their rest numbers, the
//! balance of its bodies at rest (serialized for `msqs farm --json`).

use serde::Serialize;

/// A generated farm: the deck and what it holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Farm {
    /// The deck text (MAP++ format with a BODIES section).
    pub deck: String,
    /// What was made.
    pub summary: Summary,
}

/// How neighbours along one grid axis are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Link {
    /// Each keeps its own lines.
    None,
    /// One shared line (fairlead to fairlead) instead of the two facing lines.
    SharedLine,
    /// The two facing lines end on one anchor midway.
    SharedAnchor,
}

/// A grid axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GridAxis {
    /// Between row neighbours (columns c and c + 1).
    X,
    /// Between column neighbours (rows r and r + 1).
    Y,
}

impl GridAxis {
    pub(super) fn name(self) -> &'static str {
        match self {
            GridAxis::X => "x",
            GridAxis::Y => "y",
        }
    }
}

/// One body of the farm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyInfo {
    /// Body id (1-based, row-major).
    pub id: usize,
    /// Row (0 = lowest y) and column (0 = lowest x).
    pub row: usize,
    pub col: usize,
    /// Reference point [m].
    pub reference: [f64; 3],
    /// Its Vessel nodes' ids (1-based deck numbers).
    pub nodes: Vec<usize>,
}

/// What a sized (or copied) line is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LineKind {
    /// A platform line copied as is (an anchor line on the outside, or every line without
    /// shared lines or anchors).
    Platform,
    /// A shared line from fairlead to fairlead.
    Shared,
    /// One half of a shared line with a midspan buoy (from the buoy to a fairlead).
    BuoyHalf,
    /// A line from a fairlead to an anchor shared with the neighbour.
    SharedAnchor,
}

/// A midspan buoy (a Connect node).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Buoy {
    /// Displaced volume B [m^3].
    pub volume: f64,
    /// Mass M [kg].
    pub mass: f64,
    /// Net lift g (rho B - M) [N].
    pub net_lift: f64,
    /// Its rest position's z (the `#` guess written) [m].
    pub z: f64,
}

/// The numbers of one class of lines at rest (every line of a class has the same geometry).
#[allow(non_snake_case)] // H: the paper's horizontal tension
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sizing {
    pub kind: LineKind,
    /// The grid axis of a shared line or anchor (`None` for platform lines).
    pub axis: Option<GridAxis>,
    /// The platform line it is (platform lines) or replaces (the first of the two facing lines
    /// for a shared line), its number in the platform deck (repeats expanded).
    pub platform_line: usize,
    /// How many lines of the farm are of this class.
    pub count: usize,
    /// Horizontal span l and vertical span h (fairlead above anchor end) [m].
    pub span: f64,
    pub h: f64,
    /// Unstretched length L [m] (as written in the deck).
    pub length: f64,
    /// Horizontal tension on the platform at rest [N], and the one it was sized for.
    pub H: f64,
    pub target_H: f64,
    /// The fairlead tension at rest [N].
    pub fairlead_tension: f64,
    /// For a line that hangs free (shared lines and halves): its lowest point's z, its sag
    /// below its lower end and its clearance above the seabed [m].
    pub lowest_z: Option<f64>,
    pub sag: Option<f64>,
    pub clearance: Option<f64>,
    /// For a buoy half, the buoy.
    pub buoy: Option<Buoy>,
}

/// How far the farm's bodies are from balance at rest, from the lines at their rest geometry
/// (element solves only; `None` when the platform has Connect nodes, whose rest positions
/// only a solve of the system knows).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Balance {
    /// The largest horizontal load on a body [N] and yaw moment [N m].
    pub max_horizontal: f64,
    pub max_yaw: f64,
    /// The same for the lone platform.
    pub platform_horizontal: f64,
    pub platform_yaw: f64,
    /// The smallest and largest vertical load on a body [N] (positive up).
    pub min_vertical: f64,
    pub max_vertical: f64,
    /// The lone platform's vertical load [N].
    pub platform_vertical: f64,
}

/// What [`generate`](super::generate) made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub rows: usize,
    pub cols: usize,
    /// The platform in words.
    pub platform: String,
    /// The spacing [m] and how it was chosen.
    pub spacing: f64,
    pub spacing_rule: String,
    /// Water depth, density and gravity the lines are sized for.
    pub depth: f64,
    pub rho: f64,
    pub g: f64,
    /// How neighbours are joined along x and along y.
    pub link_x: Link,
    pub link_y: Link,
    pub bodies: Vec<BodyInfo>,
    /// Platform lines copied (the anchor lines on the outside).
    pub anchor_lines: usize,
    /// Shared lines (a line with a buoy counts once; it is two elements).
    pub shared_lines: usize,
    /// Anchors shared by two lines, and the lines ending on them.
    pub shared_anchors: usize,
    pub shared_anchor_lines: usize,
    pub buoys: usize,
    /// Deck nodes in all and by kind, and elements.
    pub nodes: usize,
    pub vessel_nodes: usize,
    pub fix_nodes: usize,
    pub connect_nodes: usize,
    pub elements: usize,
    /// Every class of line, at rest.
    pub sizing: Vec<Sizing>,
    pub balance: Option<Balance>,
    /// Things worth knowing (what was not copied, what the user must pass to solve it, ...).
    pub notes: Vec<String>,
}
