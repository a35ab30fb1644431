//! Farms: an R x C array of floating platforms in one deck, each platform one body (issue 14,
//! item 3; `msqs farm`). Benchmarks and the stress generator call [`generate`] too.
//!
//! Layout: the platforms sit on a square grid of pitch `spacing`, centred on the origin; body
//! `r C + c + 1` (row r from the lowest y, column c from the lowest x, row-major) has its
//! reference point at its platform's centre, z = 0 (or at the z of the body of a platform deck
//! with a BODIES section, whose reference point is put above the origin). Every platform is a copy of one platform's
//! mooring (the built-in OC3-like spar with four lines at 0, 90, 180 and 270 degrees, or the
//! lines of a one-body deck) translated to its place. Between grid neighbours:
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
#![allow(non_snake_case)]

use std::fmt::Write as _;

use serde::Serialize;

use crate::catenary::{profile_point, LineProperties};
use crate::deck::{self, Deck, Height, LineType, Material, NodeKind, Value};
use crate::element::{self, ElementOptions, ElementSolution};
use crate::model::{Environment, EnvironmentSettings, System};
use crate::numfmt::Eng;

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
/// [`deck::MAX_NODES`] and [`deck::MAX_LINES`], are checked too).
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
    fn name(self) -> &'static str {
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

/// What [`generate`] made.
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
/// [`MIN_CLEARANCE_FRACTION`] of the drop of the seabed) say why, with the numbers.
pub fn generate(spec: &FarmSpec) -> Result<Farm, String> {
    check_spec(spec)?;
    let platform = PlatformModel::load(&spec.platform, spec.depth)?;
    let link_x = if spec.cols > 1 {
        if spec.shared {
            Link::SharedLine
        } else if spec.shared_anchors {
            Link::SharedAnchor
        } else {
            Link::None
        }
    } else {
        Link::None
    };
    let link_y = if spec.rows > 1 {
        if spec.shared_anchors {
            Link::SharedAnchor
        } else if spec.shared {
            Link::SharedLine
        } else {
            Link::None
        }
    } else {
        Link::None
    };
    if spec.buoys && link_x != Link::SharedLine && link_y != Link::SharedLine {
        let why = if spec.rows * spec.cols == 1 {
            "a single platform has no shared lines".to_string()
        } else {
            "this farm has no shared lines (with --shared-anchors too, shared lines run along \
             x only: it needs at least 2 columns)"
                .to_string()
        };
        return Err(format!("--buoys: {why}"));
    }
    // The facing lines each direction replaces.
    let mut facing: [Option<usize>; 4] = [None; 4];
    for (axis_link, dirs) in [(link_x, [EAST, WEST]), (link_y, [NORTH, SOUTH])] {
        if axis_link != Link::None {
            for d in dirs {
                facing[d] = Some(platform.facing_line(d, &facing)?);
            }
        }
    }
    let layout = Layout {
        spec,
        platform: &platform,
        link: [link_x, link_y],
        facing,
    };
    let (spacing, spacing_rule) = layout.spacing()?;
    layout.build(spacing, spacing_rule)
}

/// The spec's numbers, checked.
fn check_spec(spec: &FarmSpec) -> Result<(), String> {
    if spec.rows == 0 || spec.cols == 0 {
        return Err(format!(
            "a farm needs at least 1 row and 1 column, got --rows {} --cols {}",
            spec.rows, spec.cols
        ));
    }
    let bodies = spec.rows.saturating_mul(spec.cols);
    if bodies > MAX_BODIES {
        return Err(format!(
            "at most {MAX_BODIES} platforms, got {} x {} = {bodies}",
            spec.rows, spec.cols
        ));
    }
    if let Some(s) = spec.spacing {
        if !(s.is_finite() && s > 0.0) {
            return Err(format!(
                "--spacing must be a positive number of metres, got {s}"
            ));
        }
    }
    if let Some(d) = spec.depth {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!(
                "--depth must be a positive number of metres, got {d}"
            ));
        }
    }
    if spec.buoys && !spec.shared {
        return Err("--buoys puts a buoy on every shared line: it needs --shared".to_string());
    }
    Ok(())
}

/// The platform's mooring, read and resolved.
struct PlatformModel {
    description: String,
    /// The z of the platform's reference point (its deck's body's; 0 without BODIES) [m].
    reference_z: f64,
    deck: Deck,
    env: Environment,
    /// Node positions (deck values; guesses for `#` coordinates) [m].
    positions: Vec<[f64; 3]>,
    /// Per line.
    props: Vec<LineProperties>,
    /// Whether any node is a Connect node (the rest state then needs a solve).
    has_connect: bool,
    notes: Vec<String>,
}

/// A line's state at rest between two known positions.
struct AtRest {
    solution: ElementSolution,
    l: f64,
    h: f64,
    /// Unit plan direction from the anchor end to the fairlead end.
    direction: [f64; 2],
}

impl AtRest {
    fn fairlead_force(&self) -> [f64; 3] {
        let s = &self.solution;
        [-s.H * self.direction[0], -s.H * self.direction[1], -s.V]
    }

    fn anchor_force(&self) -> [f64; 3] {
        let s = &self.solution;
        [s.HA * self.direction[0], s.HA * self.direction[1], s.VA]
    }
}

/// Solves one line between `anchor` and `fairlead` (positions) [m].
fn at_rest(anchor: [f64; 3], fairlead: [f64; 3], p: &LineProperties) -> Result<AtRest, String> {
    let (dx, dy) = (fairlead[0] - anchor[0], fairlead[1] - anchor[1]);
    let l = dx.hypot(dy);
    let h = fairlead[2] - anchor[2];
    let direction = if l > 0.0 {
        [dx / l, dy / l]
    } else {
        [1.0, 0.0]
    };
    let solution = element::solve(l, h, p, None, &ElementOptions::default()).map_err(|e| {
        format!(
            "a line of L = {} m over l = {} m, h = {} m: {e}",
            Eng(p.L),
            Eng(l),
            Eng(h)
        )
    })?;
    Ok(AtRest {
        solution,
        l,
        h,
        direction,
    })
}

impl PlatformModel {
    fn load(platform: &Platform, depth: Option<f64>) -> Result<PlatformModel, String> {
        let (description, name, text, depth) = match platform {
            Platform::Oc3Spar => (
                "OC3-like spar with 4 lines at 0, 90, 180, 270 deg (0.09 m, 77.7066 kg/m, EA \
                 384.243 MN; fairleads 5.2 m out at z = -70 m, anchors 853.87 m out, 902.2 m)"
                    .to_string(),
                "the built-in spar",
                OC3_FOUR_LINE_SPAR,
                Some(depth.unwrap_or(OC3_DEPTH)),
            ),
            Platform::Deck { name, text } => (
                format!("the lines of {name}"),
                name.as_str(),
                text.as_str(),
                depth,
            ),
        };
        let parsed = deck::parse(text).map_err(|e| format!("platform deck {name}: {e}"))?;
        let mut notes: Vec<String> = parsed
            .warnings
            .iter()
            .map(|w| format!("platform deck {name}: {w}"))
            .collect();
        let raw = parsed.deck;
        let deck = raw.expand_repeats();
        let mut warnings = Vec::new();
        let settings = EnvironmentSettings {
            depth,
            ..EnvironmentSettings::default()
        };
        let system = System::from_deck(&deck, &settings, &mut warnings)
            .map_err(|e| format!("platform deck {name}: {e}"))?;
        notes.extend(
            warnings
                .iter()
                .map(|w| format!("platform deck {name}: {w}")),
        );
        if !system.nodes.iter().any(|n| n.kind == NodeKind::Vessel) {
            return Err(format!(
                "platform deck {name}: expected at least one Vessel node (a fairlead), found none"
            ));
        }
        if raw
            .options
            .raw
            .iter()
            .any(|o| o.name.eq_ignore_ascii_case("no_node_contact"))
        {
            notes.push(
                "the platform deck's no_node_contact option is not copied (its node numbers \
                 change); every Connect node of the farm has seabed contact"
                    .to_string(),
            );
        }
        // A platform deck with BODIES: one body; the platform is moved in plan so that its
        // reference point is above the origin, and every farm body's reference point takes
        // its z.
        let origin = match system.bodies.as_slice() {
            [one] => one.reference,
            many => {
                return Err(format!(
                    "platform deck {name}: expected one platform, found {} bodies in its \
                     BODIES section ({})",
                    many.len(),
                    many.iter()
                        .map(|b| b.id.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
        };
        if origin != [0.0; 3] {
            notes.push(format!(
                "the platform deck's body has its reference point at ({}, {}, {}) m: the \
                 platform is moved by ({}, {}) m in plan, and the bodies' reference points are \
                 at z = {} m",
                Eng(origin[0]),
                Eng(origin[1]),
                Eng(origin[2]),
                Eng(-origin[0]),
                Eng(-origin[1]),
                Eng(origin[2])
            ));
        }
        let positions = system
            .nodes
            .iter()
            .map(|n| {
                [
                    n.position[0] - origin[0],
                    n.position[1] - origin[1],
                    n.position[2],
                ]
            })
            .collect();
        let mut deck = deck;
        for node in &mut deck.nodes {
            let shift = |v: Value, by: f64| match v {
                Value::Fixed(x) => Value::Fixed(x - by),
                Value::Iterated { guess } => Value::Iterated {
                    guess: guess.map(|g| g - by),
                },
            };
            node.x = shift(node.x, origin[0]);
            node.y = shift(node.y, origin[1]);
        }
        Ok(PlatformModel {
            description,
            reference_z: origin[2],
            has_connect: system.nodes.iter().any(|n| n.kind == NodeKind::Connect),
            positions,
            props: system.elements.iter().map(|e| e.properties).collect(),
            env: system.environment,
            deck,
            notes,
        })
    }

    /// The Vessel end and the Fix end of line `i`, if it is a single element between them
    /// with a fixed length (a line that can be replaced and whose rest tension is known).
    fn simple(&self, i: usize) -> Option<(usize, usize)> {
        let line = &self.deck.lines[i];
        if line.unstretched_length.is_iterated() {
            return None;
        }
        let kind = |n: usize| self.deck.nodes[n].kind;
        match (kind(line.anchor), kind(line.fairlead)) {
            (NodeKind::Fix, NodeKind::Vessel) => Some((line.fairlead, line.anchor)),
            (NodeKind::Vessel, NodeKind::Fix) => Some((line.anchor, line.fairlead)),
            _ => None,
        }
    }

    /// The rest state of a simple line `i` and the force on its Vessel end [N].
    fn simple_at_rest(&self, i: usize) -> Result<(AtRest, [f64; 3]), String> {
        let line = &self.deck.lines[i];
        let s = at_rest(
            self.positions[line.anchor],
            self.positions[line.fairlead],
            &self.props[i],
        )
        .map_err(|e| format!("platform line {}: {e}", line.id))?;
        let vessel_is_fairlead = self.deck.nodes[line.fairlead].kind == NodeKind::Vessel;
        let force = if vessel_is_fairlead {
            s.fairlead_force()
        } else {
            s.anchor_force()
        };
        Ok((s, force))
    }

    /// The horizontal tension of simple line `i` on its Vessel end at rest [N].
    fn vessel_H(&self, i: usize) -> Result<f64, String> {
        let (_, f) = self.simple_at_rest(i)?;
        Ok(f[0].hypot(f[1]))
    }

    /// The line whose fairlead is closest in azimuth to direction `d` (within
    /// [`MAX_MATCH_ANGLE_DEG`]), not already taken by another direction.
    fn facing_line(&self, d: usize, taken: &[Option<usize>; 4]) -> Result<usize, String> {
        let want = (d as f64) * 90.0;
        let mut best: Option<(f64, usize)> = None;
        for i in 0..self.deck.lines.len() {
            let Some((vessel, _)) = self.simple(i) else {
                continue;
            };
            let p = self.positions[vessel];
            if p[0].hypot(p[1]) == 0.0 {
                continue;
            }
            let azimuth = p[1].atan2(p[0]).to_degrees();
            let off = ((azimuth - want).rem_euclid(360.0) + 180.0).rem_euclid(360.0) - 180.0;
            if best.is_none_or(|(b, _)| off.abs() < b) {
                best = Some((off.abs(), i));
            }
        }
        let name = DIRECTION_NAMES[d];
        match best {
            Some((off, i)) if off <= MAX_MATCH_ANGLE_DEG + 1e-6 => {
                if let Some(other) = taken.iter().position(|t| *t == Some(i)) {
                    return Err(format!(
                        "platform line {} is the closest to both the {} and the {name} \
                         neighbour: a shared line or anchor needs its own line in each \
                         direction",
                        self.deck.lines[i].id, DIRECTION_NAMES[other]
                    ));
                }
                Ok(i)
            }
            Some((off, i)) => Err(format!(
                "the platform has no line towards the {name} neighbour: the closest fairlead \
                 (line {}) is {:.1} deg from {name}, more than {MAX_MATCH_ANGLE_DEG} deg",
                self.deck.lines[i].id, off
            )),
            None => Err(format!(
                "the platform has no line to share towards the {name} neighbour: a shared \
                 line or anchor replaces a single Vessel-to-Fix line of fixed length whose \
                 fairlead is off the reference point, and it has none"
            )),
        }
    }

    /// The largest plan distance of an anchor (Fix node) from the reference point [m].
    fn anchor_radius(&self) -> f64 {
        self.deck
            .nodes
            .iter()
            .zip(&self.positions)
            .filter(|(n, _)| n.kind == NodeKind::Fix)
            .map(|(_, p)| p[0].hypot(p[1]))
            .fold(0.0, f64::max)
    }

    /// The largest plan distance of a fairlead (Vessel node) from the reference point [m].
    fn fairlead_radius(&self) -> f64 {
        self.deck
            .nodes
            .iter()
            .zip(&self.positions)
            .filter(|(n, _)| n.kind == NodeKind::Vessel)
            .map(|(_, p)| p[0].hypot(p[1]))
            .fold(0.0, f64::max)
    }

    /// The Vessel node of simple line `i`.
    fn vessel_of(&self, i: usize) -> usize {
        self.simple(i)
            .map(|(v, _)| v)
            .expect("a facing line is simple")
    }
}

/// The value as written in the deck: rounded to 1e-6 (of the unit), and read back.
fn r6(x: f64) -> f64 {
    let v: f64 = format!("{x:.6}").parse().unwrap_or(x);
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

/// A length as written in the deck: rounded to 1e-9 m (a sized line's H is then exact to
/// about 1e-11 of itself), and read back.
fn r9(x: f64) -> f64 {
    format!("{x:.9}").parse().unwrap_or(x)
}

/// A number as written in the deck (1e-6 of the unit, trailing zeros dropped).
fn num(x: f64) -> String {
    let text = format!("{:.6}", r6(x));
    let t = text.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" {
        "0".to_string()
    } else {
        t.to_string()
    }
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Fixed(x) => num(*x),
        Value::Iterated { guess: Some(g) } => format!("#{}", num(*g)),
        Value::Iterated { guess: None } => "#".to_string(),
    }
}

/// The unstretched length at which the line over (l, h) pulls its fairlead with horizontal
/// tension `target` [N]: bisection on L (H falls as L grows), then rounded as written (r9).
fn size_length(
    l: f64,
    h: f64,
    p: &LineProperties,
    target: f64,
    what: &str,
) -> Result<(f64, ElementSolution), String> {
    let opts = ElementOptions::default();
    let solve_at = |L: f64| {
        element::solve(l, h, &LineProperties { L, ..*p }, None, &opts).map_err(|e| {
            format!(
                "{what}: no line of L = {} m over l = {} m, h = {} m: {e}",
                Eng(L),
                Eng(l),
                Eng(h)
            )
        })
    };
    let chord = l.hypot(h);
    if chord <= 0.0 {
        return Err(format!("{what}: its ends coincide"));
    }
    // Bracket: H(lo) > target > H(hi).
    let mut lo = chord;
    let mut k = 0;
    while solve_at(lo)?.H <= target {
        k += 1;
        lo = chord * (1.0 - 1e-3 * 2f64.powi(k));
        if k > 9 {
            return Err(format!(
                "{what}: even a line of {} m over a span of {} m (h = {} m) pulls with less \
                 than H = {} N",
                Eng(lo),
                Eng(l),
                Eng(h),
                Eng(target)
            ));
        }
    }
    let mut hi = chord * 1.001;
    k = 0;
    while solve_at(hi)?.H >= target {
        k += 1;
        hi = chord * (1.0 + 1e-3 * 2f64.powi(k));
        if k > 14 {
            return Err(format!(
                "{what}: even a line of {} m over a span of {} m (h = {} m) pulls with more \
                 than H = {} N",
                Eng(hi),
                Eng(l),
                Eng(h),
                Eng(target)
            ));
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if solve_at(mid)?.H > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let L = r9(0.5 * (lo + hi));
    Ok((L, solve_at(L)?))
}

/// The lowest point of a line hanging free from its anchor end at height `z_anchor` [m].
fn lowest_z(z_anchor: f64, s: &AtRest, p: &LineProperties) -> f64 {
    let sol = &s.solution;
    let ends = z_anchor.min(z_anchor + s.h);
    if p.W <= 0.0 {
        return ends;
    }
    // The vertical tension vanishes at s0 = -VA / W from the anchor.
    let s0 = -sol.VA / p.W;
    if s0 <= 0.0 || s0 >= p.L {
        return ends;
    }
    let q = profile_point(sol.H, sol.V, sol.regime, p, s.l, s0);
    ends.min(z_anchor + q.z)
}

/// A shared line's (or pair of halves') rest state.
struct SharedSized {
    /// Without a buoy: one element; with: the two halves (to the A and the B fairlead).
    parts: Vec<Sizing>,
    /// The buoy's plan position relative to fairlead A, and its z.
    buoy: Option<(Buoy, [f64; 2])>,
    /// The lowest clearance above the seabed [m] and the drop it is measured against.
    clearance: f64,
    drop: f64,
}

struct Layout<'a> {
    spec: &'a FarmSpec,
    platform: &'a PlatformModel,
    /// How neighbours are joined along x and y.
    link: [Link; 2],
    /// The platform line each direction replaces.
    facing: [Option<usize>; 4],
}

impl Layout<'_> {
    fn depth(&self) -> f64 {
        self.platform.env.depth
    }

    /// The body reference points' grid coordinates (centred on the origin).
    fn reference(&self, row: usize, col: usize, spacing: f64) -> [f64; 3] {
        let x = (col as f64 - (self.spec.cols as f64 - 1.0) / 2.0) * spacing;
        let y = (row as f64 - (self.spec.rows as f64 - 1.0) / 2.0) * spacing;
        [r6(x), r6(y), r6(self.platform.reference_z)]
    }

    /// A platform node's position on the body at `reference`, as written.
    fn placed(&self, node: usize, reference: [f64; 3]) -> [f64; 3] {
        let p = self.platform.positions[node];
        [r6(p[0] + reference[0]), r6(p[1] + reference[1]), r6(p[2])]
    }

    /// The two directions of an axis: (from the lower body, from the upper body).
    fn directions(axis: GridAxis) -> (usize, usize) {
        match axis {
            GridAxis::X => (EAST, WEST),
            GridAxis::Y => (NORTH, SOUTH),
        }
    }

    /// The offset between neighbours along `axis` [m].
    fn step(axis: GridAxis, spacing: f64) -> [f64; 3] {
        match axis {
            GridAxis::X => [spacing, 0.0, 0.0],
            GridAxis::Y => [0.0, spacing, 0.0],
        }
    }

    /// The facing lines' fairleads of two neighbours along `axis` at `spacing`, relative to
    /// the lower body's reference point at the grid position of body 1 (so that every pair is
    /// sized with the coordinates it is written with, to rounding).
    fn facing_fairleads(&self, axis: GridAxis, spacing: f64) -> (usize, usize, [f64; 3], [f64; 3]) {
        let (da, db) = Self::directions(axis);
        let (ia, ib) = (self.facing[da].unwrap(), self.facing[db].unwrap());
        let ref_a = self.reference(0, 0, spacing);
        let s = Self::step(axis, spacing);
        let ref_b = [r6(ref_a[0] + s[0]), r6(ref_a[1] + s[1]), ref_a[2]];
        let pa = self.placed(self.platform.vessel_of(ia), ref_a);
        let pb = self.placed(self.platform.vessel_of(ib), ref_b);
        (ia, ib, pa, pb)
    }

    /// Sizes the shared line along `axis` at `spacing` (with a buoy if `buoy`).
    fn size_shared(&self, axis: GridAxis, spacing: f64, buoy: bool) -> Result<SharedSized, String> {
        let pl = self.platform;
        let (ia, ib, pa, pb) = self.facing_fairleads(axis, spacing);
        let (ha, hb) = (pl.vessel_H(ia)?, pl.vessel_H(ib)?);
        let (id_a, id_b) = (pl.deck.lines[ia].id, pl.deck.lines[ib].id);
        if (ha - hb).abs() > 1e-3 * ha.max(hb) {
            return Err(format!(
                "the facing platform lines {id_a} and {id_b} pull with different horizontal \
                 tensions at rest (H = {} N and {} N): one shared line along {} cannot \
                 balance both",
                Eng(ha),
                Eng(hb),
                axis.name()
            ));
        }
        let target = 0.5 * (ha + hb);
        let props = LineProperties {
            anchor_on_seabed: false,
            ..pl.props[ia]
        };
        let depth = self.depth();
        let drop = pa[2].min(pb[2]) + depth;
        let l = (pb[0] - pa[0]).hypot(pb[1] - pa[1]);
        let what = format!(
            "the shared line along {} (spacing {} m, fairlead span {} m)",
            axis.name(),
            Eng(spacing),
            Eng(l)
        );
        if pb[0] - pa[0] < 0.0 || pb[1] - pa[1] < 0.0 || l <= 0.0 {
            return Err(format!(
                "--spacing {} m: the facing fairleads of neighbours along {} pass each other \
                 (the platform's fairleads are {} m from its centre)",
                Eng(spacing),
                axis.name(),
                Eng(pl.fairlead_radius())
            ));
        }
        if !buoy {
            let (L, _) = size_length(l, pb[2] - pa[2], &props, target, &what)?;
            let p = LineProperties { L, ..props };
            let s = at_rest(pa, pb, &p)?;
            let low = lowest_z(pa[2], &s, &p);
            let sizing = Sizing {
                kind: LineKind::Shared,
                axis: Some(axis),
                platform_line: id_a,
                count: 0,
                span: s.l,
                h: s.h,
                length: L,
                H: s.solution.H,
                target_H: target,
                fairlead_tension: s
                    .solution
                    .fairlead_tension()
                    .max(s.solution.anchor_tension()),
                lowest_z: Some(low),
                sag: Some(pa[2].min(pb[2]) - low),
                clearance: Some(low + depth),
                buoy: None,
            };
            return Ok(SharedSized {
                parts: vec![sizing],
                buoy: None,
                clearance: low + depth,
                drop,
            });
        }
        if (pa[2] - pb[2]).abs() > 1e-9 * depth {
            return Err(format!(
                "--buoys: the facing fairleads along {} are at different depths (z = {} m and \
                 {} m); a midspan buoy needs them level",
                axis.name(),
                Eng(pa[2]),
                Eng(pb[2])
            ));
        }
        // The buoy: net lift a fraction of the span's line weight, M = 0.25 rho B.
        let (rho, g) = (pl.env.rho, pl.env.g);
        let wanted = BUOY_LIFT_FRACTION * props.W.max(0.0) * l;
        let volume = (wanted / ((1.0 - BUOY_MASS_FRACTION) * rho * g) * 10.0).ceil() / 10.0;
        let mass = (BUOY_MASS_FRACTION * rho * volume).round();
        let lift = g * (rho * volume - mass);
        if lift <= 0.0 {
            return Err(format!("--buoys: {what} has no weight for a buoy to lift"));
        }
        let half = r6(0.5 * l);
        let z_f = pa[2];
        // Each half: anchor end at the buoy, fairlead end at a platform; find the buoy depth
        // at which the half sized for `target` pulls the buoy down by lift / 2 (VA = -lift/2;
        // VA rises with h = z_f - z_buoy).
        let what_half = format!("{what}, half from the buoy");
        let half_at = |h: f64| -> Result<(f64, ElementSolution), String> {
            size_length(half, h, &props, target, &what_half)
        };
        let want_VA = -0.5 * lift;
        let min_clear = MIN_CLEARANCE_FRACTION * drop;
        let (mut h_lo, mut h_hi) = (z_f + 1.0, z_f + depth - min_clear);
        let va_lo = half_at(h_lo)?.1.VA;
        let va_hi = half_at(h_hi)?.1.VA;
        if va_lo > want_VA {
            return Err(format!(
                "--buoys: {what}: a buoy of net lift {} N would float up to the surface",
                Eng(lift)
            ));
        }
        if va_hi < want_VA {
            return Err(format!(
                "--buoys: {what}: a buoy of net lift {} N would sink to within {} m of the \
                 seabed",
                Eng(lift),
                Eng(min_clear)
            ));
        }
        for _ in 0..100 {
            let mid = 0.5 * (h_lo + h_hi);
            if h_hi - h_lo < 1e-9 * depth || mid <= h_lo || mid >= h_hi {
                break;
            }
            if half_at(mid)?.1.VA < want_VA {
                h_lo = mid;
            } else {
                h_hi = mid;
            }
        }
        let z_b = r6(z_f - 0.5 * (h_lo + h_hi));
        let (L, _) = half_at(z_f - z_b)?;
        let p = LineProperties { L, ..props };
        let buoy_pos = match axis {
            GridAxis::X => [r6(pa[0] + half), pa[1], z_b],
            GridAxis::Y => [pa[0], r6(pa[1] + half), z_b],
        };
        let info = Buoy {
            volume,
            mass,
            net_lift: lift,
            z: z_b,
        };
        let mut parts = Vec::new();
        let mut clearance = f64::INFINITY;
        for (fair, line_id) in [(pa, id_a), (pb, id_b)] {
            let s = at_rest(buoy_pos, fair, &p)?;
            let low = lowest_z(z_b, &s, &p);
            clearance = clearance.min(low + depth);
            parts.push(Sizing {
                kind: LineKind::BuoyHalf,
                axis: Some(axis),
                platform_line: line_id,
                count: 0,
                span: s.l,
                h: s.h,
                length: L,
                H: s.solution.H,
                target_H: target,
                fairlead_tension: s.solution.fairlead_tension(),
                lowest_z: Some(low),
                sag: Some(z_f.min(z_b) - low),
                clearance: Some(low + depth),
                buoy: Some(info),
            });
        }
        Ok(SharedSized {
            parts,
            buoy: Some((info, [buoy_pos[0] - pa[0], buoy_pos[1] - pa[1]])),
            clearance,
            drop,
        })
    }

    /// Sizes the two lines to the anchor shared along `axis` at `spacing`.
    fn size_shared_anchor(&self, axis: GridAxis, spacing: f64) -> Result<[Sizing; 2], String> {
        let pl = self.platform;
        let (ia, ib, pa, pb) = self.facing_fairleads(axis, spacing);
        let ref_a = self.reference(0, 0, spacing);
        let anchor = self.shared_anchor_position(axis, ref_a, spacing);
        let mut out = Vec::new();
        for (i, fair, sign) in [(ia, pa, 1.0), (ib, pb, -1.0)] {
            let target = pl.vessel_H(i)?;
            let props = LineProperties {
                anchor_on_seabed: true,
                ..pl.props[i]
            };
            // The fairlead must lie on its own side of the anchor.
            let along = match axis {
                GridAxis::X => anchor[0] - fair[0],
                GridAxis::Y => anchor[1] - fair[1],
            };
            if along * sign <= 0.0 {
                return Err(format!(
                    "--spacing {} m: the anchor shared along {} (midway, {} m from each \
                     platform's centre) would lie inside the fairleads ({} m from the centre)",
                    Eng(spacing),
                    axis.name(),
                    Eng(0.5 * spacing),
                    Eng(pl.fairlead_radius())
                ));
            }
            let l = (anchor[0] - fair[0]).hypot(anchor[1] - fair[1]);
            let what = format!(
                "the line to the anchor shared along {} (spacing {} m, span {} m)",
                axis.name(),
                Eng(spacing),
                Eng(l)
            );
            let (L, _) = size_length(l, fair[2] - anchor[2], &props, target, &what)?;
            let s = at_rest(anchor, fair, &LineProperties { L, ..props })?;
            out.push(Sizing {
                kind: LineKind::SharedAnchor,
                axis: Some(axis),
                platform_line: pl.deck.lines[i].id,
                count: 0,
                span: s.l,
                h: s.h,
                length: L,
                H: s.solution.H,
                target_H: target,
                fairlead_tension: s.solution.fairlead_tension(),
                lowest_z: None,
                sag: None,
                clearance: None,
                buoy: None,
            });
        }
        let b = out.pop().unwrap();
        let a = out.pop().unwrap();
        Ok([a, b])
    }

    /// Where the anchor shared by the body at `ref_a` and its neighbour along `axis` is.
    fn shared_anchor_position(&self, axis: GridAxis, ref_a: [f64; 3], spacing: f64) -> [f64; 3] {
        let s = Self::step(axis, spacing);
        [
            r6(ref_a[0] + 0.5 * s[0]),
            r6(ref_a[1] + 0.5 * s[1]),
            -self.depth(),
        ]
    }

    /// The axes with shared lines.
    fn shared_axes(&self) -> Vec<GridAxis> {
        [GridAxis::X, GridAxis::Y]
            .into_iter()
            .zip(self.link)
            .filter(|(_, l)| *l == Link::SharedLine)
            .map(|(a, _)| a)
            .collect()
    }

    /// The smallest clearance fraction (clearance / drop) of the shared lines at `spacing`.
    fn clearance_fraction(&self, spacing: f64, buoys: bool) -> Result<f64, String> {
        let mut worst = f64::INFINITY;
        for axis in self.shared_axes() {
            let s = self.size_shared(axis, spacing, buoys)?;
            worst = worst.min(s.clearance / s.drop);
        }
        Ok(worst)
    }

    /// The smallest spacing at which facing fairleads are apart [m].
    fn min_spacing(&self) -> f64 {
        2.0 * self.platform.fairlead_radius() + 1.0
    }

    /// The largest spacing in [lo, hi] at which the shared lines keep `fraction` of the drop
    /// (bisection; `None` if not even at `lo`).
    fn max_spacing_for(
        &self,
        fraction: f64,
        lo: f64,
        hi: f64,
        buoys: bool,
    ) -> Result<Option<f64>, String> {
        let ok = |s: f64| -> Result<bool, String> {
            Ok(self.clearance_fraction(s, buoys).unwrap_or(-1.0) >= fraction)
        };
        if !ok(lo)? {
            return Ok(None);
        }
        if ok(hi)? {
            return Ok(Some(hi));
        }
        let (mut a, mut b) = (lo, hi);
        while b - a > 0.01 {
            let m = 0.5 * (a + b);
            if ok(m)? {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(Some(a))
    }

    /// The spacing and how it was chosen.
    fn spacing(&self) -> Result<(f64, String), String> {
        let none_spacing = (2.0 * self.platform.anchor_radius() / 10.0).ceil() * 10.0;
        let unshared_axes = (self.spec.cols > 1 && self.link[0] == Link::None)
            || (self.spec.rows > 1 && self.link[1] == Link::None);
        let shared_axes = self.shared_axes();
        if let Some(s) = self.spec.spacing {
            let s = r6(s);
            let min = 2.0 * self.platform.anchor_radius();
            if unshared_axes && s < min {
                return Err(format!(
                    "--spacing {} m: neighbours that keep their own lines need at least twice \
                     the anchor radius, {} m, or their anchor lines would cross (share them \
                     with --shared or --shared-anchors, or widen the spacing)",
                    Eng(s),
                    Eng(min)
                ));
            }
            if !shared_axes.is_empty() {
                let lo = self.min_spacing();
                if s < lo {
                    return Err(format!(
                        "--spacing {} m: the platforms' fairleads are {} m from their centres, \
                         so neighbours need at least {} m",
                        Eng(s),
                        Eng(self.platform.fairlead_radius()),
                        Eng(lo)
                    ));
                }
                for axis in &shared_axes {
                    let sized = self.size_shared(*axis, s, self.spec.buoys)?;
                    let min_clear = MIN_CLEARANCE_FRACTION * sized.drop;
                    if sized.clearance < min_clear {
                        let worst = sized
                            .parts
                            .iter()
                            .min_by(|a, b| a.clearance.partial_cmp(&b.clearance).unwrap())
                            .unwrap();
                        let max = self
                            .max_spacing_for(MIN_CLEARANCE_FRACTION, lo, s, self.spec.buoys)?
                            .map(|m| {
                                format!(
                                    "the largest spacing that keeps it clear is {} m",
                                    (m * 10.0).floor() / 10.0
                                )
                            })
                            .unwrap_or_else(|| "no spacing keeps it clear".to_string());
                        return Err(format!(
                            "--spacing {} m: {} along {} (span {} m, L {:.3} m, H {} N) sags \
                             {} m to z = {} m, {} m {} the seabed at z = -{} m; it must stay \
                             at least {} m clear ({} % of the {} m drop from the fairleads); \
                             {}{}",
                            Eng(s),
                            if worst.kind == LineKind::BuoyHalf {
                                "a half of the shared line (from the buoy)"
                            } else {
                                "the shared line"
                            },
                            axis.name(),
                            Eng(worst.span),
                            worst.length,
                            Eng(worst.H),
                            Eng(worst.sag.unwrap()),
                            Eng(worst.lowest_z.unwrap()),
                            Eng(worst.clearance.unwrap().abs()),
                            if worst.clearance.unwrap() < 0.0 {
                                "below"
                            } else {
                                "above"
                            },
                            Eng(self.depth()),
                            Eng(min_clear),
                            MIN_CLEARANCE_FRACTION * 100.0,
                            Eng(sized.drop),
                            max,
                            if self.spec.buoys {
                                ""
                            } else {
                                " (or add midspan buoys with --buoys)"
                            }
                        ));
                    }
                }
            }
            return Ok((s, "given".to_string()));
        }
        if shared_axes.is_empty() {
            let rule = if unshared_axes {
                format!(
                    "default: twice the anchor radius ({} m), rounded up to 10 m",
                    Eng(self.platform.anchor_radius())
                )
            } else {
                format!(
                    "default: twice the anchor radius ({} m), rounded up to 10 m, so that \
                     the shared anchors sit about where the platform's own would",
                    Eng(self.platform.anchor_radius())
                )
            };
            return Ok((none_spacing, rule));
        }
        let lo = self.min_spacing();
        let best = self.max_spacing_for(DEFAULT_CLEARANCE_FRACTION, lo, none_spacing, false)?;
        let s = best
            .map(|m| (m / 10.0).floor() * 10.0)
            .filter(|&m| m >= lo)
            .ok_or_else(|| {
                format!(
                    "no spacing lets a shared line hang clear of the seabed: even at {} m the \
                     shared line sags below {} % of the drop from the fairleads (pass \
                     --spacing to try one)",
                    Eng(lo),
                    DEFAULT_CLEARANCE_FRACTION * 100.0
                )
            })?;
        let rule = if best == Some(none_spacing) {
            format!(
                "default: twice the anchor radius ({} m), rounded up to 10 m",
                Eng(self.platform.anchor_radius())
            )
        } else {
            format!(
                "default: the largest multiple of 10 m at which a shared line without a buoy \
                 keeps its lowest point at least {} % of the drop from the fairleads above \
                 the seabed",
                DEFAULT_CLEARANCE_FRACTION * 100.0
            )
        };
        if self.spec.buoys {
            // The buoys must size at the default too.
            for axis in &shared_axes {
                self.size_shared(*axis, s, true)?;
            }
        }
        Ok((s, rule))
    }

    /// Writes the farm at `spacing`.
    fn build(&self, spacing: f64, spacing_rule: String) -> Result<Farm, String> {
        let spec = self.spec;
        let pl = self.platform;
        let (rows, cols) = (spec.rows, spec.cols);
        let depth = self.depth();
        let mut nodes: Vec<OutNode> = Vec::new();
        let mut lines: Vec<OutLine> = Vec::new();
        let mut bodies: Vec<BodyInfo> = Vec::new();
        let mut sizing: Vec<Sizing> = Vec::new();
        // Which facing directions each body replaces.
        let neighbour = |r: usize, c: usize, d: usize| -> bool {
            match d {
                EAST => c + 1 < cols && self.link[0] != Link::None,
                WEST => c > 0 && self.link[0] != Link::None,
                NORTH => r + 1 < rows && self.link[1] != Link::None,
                _ => r > 0 && self.link[1] != Link::None,
            }
        };
        // The platform's lines copied, per line: how many times.
        let mut copied = vec![0usize; pl.deck.lines.len()];
        // Per body, the new index of each platform node (None: not copied).
        let mut node_maps: Vec<Vec<Option<usize>>> = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                let reference = self.reference(r, c, spacing);
                let replaced: Vec<usize> = (0..4)
                    .filter(|&d| neighbour(r, c, d))
                    .map(|d| self.facing[d].unwrap())
                    .collect();
                // A platform node is copied if a copied line uses it or it is a Vessel node.
                let mut used = vec![false; pl.deck.nodes.len()];
                for (i, line) in pl.deck.lines.iter().enumerate() {
                    if !replaced.contains(&i) {
                        used[line.anchor] = true;
                        used[line.fairlead] = true;
                    }
                }
                let mut map = vec![None; pl.deck.nodes.len()];
                let mut vessel_ids = Vec::new();
                for (k, node) in pl.deck.nodes.iter().enumerate() {
                    if !(used[k] || node.kind == NodeKind::Vessel) {
                        continue;
                    }
                    let p = pl.positions[k];
                    let shift = |v: Value, base: f64, off: f64| match v {
                        Value::Fixed(x) => Value::Fixed(r6(x + off)),
                        Value::Iterated { .. } => Value::Iterated {
                            guess: Some(r6(base + off)),
                        },
                    };
                    let z = match node.z {
                        Height::Depth => Value::Fixed(-depth),
                        Height::Value(v) => shift(v, p[2], 0.0),
                    };
                    map[k] = Some(nodes.len());
                    if node.kind == NodeKind::Vessel {
                        vessel_ids.push(nodes.len() + 1);
                    }
                    nodes.push(OutNode {
                        kind: node.kind,
                        xyz: [
                            shift(node.x, p[0], reference[0]),
                            shift(node.y, p[1], reference[1]),
                            z,
                        ],
                        mass: node.mass,
                        volume: node.displaced_volume,
                        force: [node.fx, node.fy, node.fz],
                    });
                }
                for (i, line) in pl.deck.lines.iter().enumerate() {
                    if replaced.contains(&i) {
                        continue;
                    }
                    copied[i] += 1;
                    lines.push(OutLine {
                        line_type: line.line_type,
                        length: line.unstretched_length,
                        anchor: map[line.anchor].unwrap(),
                        fairlead: map[line.fairlead].unwrap(),
                        flags: line.flags.clone(),
                    });
                }
                bodies.push(BodyInfo {
                    id: r * cols + c + 1,
                    row: r,
                    col: c,
                    reference,
                    nodes: vessel_ids,
                });
                node_maps.push(map);
            }
        }
        let anchor_lines: usize = copied.iter().sum();
        // The platform lines as they are copied (the sizing of the outside anchor lines).
        for (i, &count) in copied.iter().enumerate() {
            if count == 0 || pl.simple(i).is_none() {
                continue;
            }
            let (s, f) = pl.simple_at_rest(i)?;
            sizing.push(Sizing {
                kind: LineKind::Platform,
                axis: None,
                platform_line: pl.deck.lines[i].id,
                count,
                span: s.l,
                h: s.h,
                length: pl.props[i].L,
                H: f[0].hypot(f[1]),
                target_H: f[0].hypot(f[1]),
                fairlead_tension: s.solution.fairlead_tension(),
                lowest_z: None,
                sag: None,
                clearance: None,
                buoy: None,
            });
        }
        // Pairs of neighbours.
        let mut shared_lines = 0;
        let mut shared_anchors = 0;
        let mut shared_anchor_lines = 0;
        let mut buoys = 0;
        for (axis_index, axis) in [GridAxis::X, GridAxis::Y].into_iter().enumerate() {
            let link = self.link[axis_index];
            let pairs: Vec<(usize, usize)> = match (axis, link) {
                (_, Link::None) => Vec::new(),
                (GridAxis::X, _) => (0..rows)
                    .flat_map(|r| (0..cols - 1).map(move |c| (r * cols + c, r * cols + c + 1)))
                    .collect(),
                (GridAxis::Y, _) => (0..rows - 1)
                    .flat_map(|r| (0..cols).map(move |c| (r * cols + c, (r + 1) * cols + c)))
                    .collect(),
            };
            if pairs.is_empty() {
                continue;
            }
            let (da, db) = Self::directions(axis);
            let (ia, ib) = (self.facing[da].unwrap(), self.facing[db].unwrap());
            let (va, vb) = (pl.vessel_of(ia), pl.vessel_of(ib));
            match link {
                Link::SharedLine => {
                    let sized = self.size_shared(axis, spacing, spec.buoys)?;
                    let line_type = pl.deck.lines[ia].line_type;
                    let flags = pl.deck.lines[ia].flags.clone();
                    for &(a, b) in &pairs {
                        let na = node_maps[a][va].unwrap();
                        let nb = node_maps[b][vb].unwrap();
                        shared_lines += 1;
                        match &sized.buoy {
                            None => lines.push(OutLine {
                                line_type,
                                length: Value::Fixed(sized.parts[0].length),
                                anchor: na,
                                fairlead: nb,
                                flags: flags.clone(),
                            }),
                            Some((info, offset)) => {
                                let pa = nodes[na].position();
                                let at = [r6(pa[0] + offset[0]), r6(pa[1] + offset[1]), info.z];
                                let buoy = nodes.len();
                                nodes.push(OutNode {
                                    kind: NodeKind::Connect,
                                    xyz: at.map(|v| Value::Iterated { guess: Some(v) }),
                                    mass: info.mass,
                                    volume: info.volume,
                                    force: [Value::Fixed(0.0); 3],
                                });
                                buoys += 1;
                                for (k, fair) in [na, nb].into_iter().enumerate() {
                                    lines.push(OutLine {
                                        line_type,
                                        length: Value::Fixed(sized.parts[k].length),
                                        anchor: buoy,
                                        fairlead: fair,
                                        flags: flags.clone(),
                                    });
                                }
                            }
                        }
                    }
                    for mut part in sized.parts {
                        part.count = pairs.len();
                        sizing.push(part);
                    }
                }
                Link::SharedAnchor => {
                    let sized = self.size_shared_anchor(axis, spacing)?;
                    for &(a, b) in &pairs {
                        let anchor_at =
                            self.shared_anchor_position(axis, bodies[a].reference, spacing);
                        let anchor = nodes.len();
                        nodes.push(OutNode {
                            kind: NodeKind::Fix,
                            xyz: anchor_at.map(Value::Fixed),
                            mass: 0.0,
                            volume: 0.0,
                            force: [Value::Iterated { guess: None }; 3],
                        });
                        shared_anchors += 1;
                        for (k, (body, v, i)) in [(a, va, ia), (b, vb, ib)].into_iter().enumerate()
                        {
                            lines.push(OutLine {
                                line_type: pl.deck.lines[i].line_type,
                                length: Value::Fixed(sized[k].length),
                                anchor,
                                fairlead: node_maps[body][v].unwrap(),
                                flags: pl.deck.lines[i].flags.clone(),
                            });
                            shared_anchor_lines += 1;
                        }
                    }
                    for mut part in sized {
                        part.count = pairs.len();
                        sizing.push(part);
                    }
                }
                Link::None => {}
            }
        }
        if nodes.len() > deck::MAX_NODES || lines.len() > deck::MAX_LINES {
            return Err(format!(
                "a {rows} x {cols} farm of this platform has {} nodes and {} lines; a deck \
                 holds at most {} nodes and {} lines",
                nodes.len(),
                lines.len(),
                deck::MAX_NODES,
                deck::MAX_LINES
            ));
        }
        let rest_known = !pl.has_connect
            && pl
                .deck
                .lines
                .iter()
                .all(|l| !l.unstretched_length.is_iterated());
        let balance = if !rest_known {
            None
        } else {
            Some(self.balance(&nodes, &lines, &bodies)?)
        };
        let mut notes = pl.notes.clone();
        let deepest = nodes
            .iter()
            .filter(|n| n.kind == NodeKind::Fix)
            .map(|n| n.position()[2])
            .fold(0.0, f64::min);
        if (deepest + depth).abs() > 1e-9 * depth {
            notes.push(format!(
                "the deepest anchor is at z = {} m, not at the seabed (z = -{} m): solve the \
                 deck with --depth {}",
                Eng(deepest),
                Eng(depth),
                num(depth)
            ));
        }
        if spec.buoys {
            notes.push(format!(
                "each buoy's net lift is {} % of the submerged weight of a line as long as the \
                 span, its mass {} of the water it displaces",
                BUOY_LIFT_FRACTION * 100.0,
                BUOY_MASS_FRACTION
            ));
        }
        let count = |k: NodeKind| nodes.iter().filter(|n| n.kind == k).count();
        let summary = Summary {
            rows,
            cols,
            platform: pl.description.clone(),
            spacing,
            spacing_rule,
            depth,
            rho: pl.env.rho,
            g: pl.env.g,
            link_x: self.link[0],
            link_y: self.link[1],
            anchor_lines,
            shared_lines,
            shared_anchors,
            shared_anchor_lines,
            buoys,
            nodes: nodes.len(),
            vessel_nodes: count(NodeKind::Vessel),
            fix_nodes: count(NodeKind::Fix),
            connect_nodes: count(NodeKind::Connect),
            elements: lines.len(),
            bodies,
            sizing,
            balance,
            notes,
        };
        let deck = self.write(&summary, &nodes, &lines);
        Ok(Farm { deck, summary })
    }

    /// Each body's load at rest from its lines' element solves (positions as written).
    fn balance(
        &self,
        nodes: &[OutNode],
        lines: &[OutLine],
        bodies: &[BodyInfo],
    ) -> Result<Balance, String> {
        let pl = self.platform;
        let depth = self.depth();
        let mut forces = vec![[0.0; 3]; nodes.len()];
        for line in lines {
            let t = &pl.deck.line_types[line.line_type];
            let (a, f) = (
                nodes[line.anchor].position(),
                nodes[line.fairlead].position(),
            );
            let anchor_fixed = nodes[line.anchor].kind != NodeKind::Connect;
            let p = LineProperties {
                L: line.length.number().unwrap_or(0.0),
                EA: t.axial_stiffness(),
                W: t.weight_per_length(pl.env.rho, pl.env.g),
                CB: t.seabed_friction,
                anchor_on_seabed: anchor_fixed
                    && !line.flags.iter().any(|f| f == "omit_contact")
                    && (a[2] + depth).abs() <= 1e-9 * depth,
            };
            let s = at_rest(a, f, &p)?;
            let (ff, fa) = (s.fairlead_force(), s.anchor_force());
            for k in 0..3 {
                forces[line.fairlead][k] += ff[k];
                forces[line.anchor][k] += fa[k];
            }
        }
        let load = |ids: &[usize], reference: [f64; 3]| {
            let mut l = [0.0; 3];
            for &id in ids {
                let f = forces[id - 1];
                l[0] += f[0];
                l[1] += f[1];
                l[2] += f[2];
            }
            let mut mz = 0.0;
            for &id in ids {
                let f = forces[id - 1];
                let p = nodes[id - 1].position();
                mz += (p[0] - reference[0]) * f[1] - (p[1] - reference[1]) * f[0];
            }
            (l[0].hypot(l[1]), mz, l[2])
        };
        let mut b = Balance {
            max_horizontal: 0.0,
            max_yaw: 0.0,
            platform_horizontal: 0.0,
            platform_yaw: 0.0,
            min_vertical: f64::INFINITY,
            max_vertical: f64::NEG_INFINITY,
            platform_vertical: 0.0,
        };
        for body in bodies {
            let (h, mz, fz) = load(&body.nodes, body.reference);
            b.max_horizontal = b.max_horizontal.max(h);
            b.max_yaw = b.max_yaw.max(mz.abs());
            b.min_vertical = b.min_vertical.min(fz);
            b.max_vertical = b.max_vertical.max(fz);
        }
        // The lone platform.
        let mut f = [0.0; 3];
        let mut mz = 0.0;
        for (i, line) in pl.deck.lines.iter().enumerate() {
            let s = at_rest(
                pl.positions[line.anchor],
                pl.positions[line.fairlead],
                &pl.props[i],
            )?;
            for (node, force) in [
                (line.fairlead, s.fairlead_force()),
                (line.anchor, s.anchor_force()),
            ] {
                if pl.deck.nodes[node].kind == NodeKind::Vessel {
                    let p = pl.positions[node];
                    for k in 0..3 {
                        f[k] += force[k];
                    }
                    mz += p[0] * force[1] - p[1] * force[0];
                }
            }
        }
        b.platform_horizontal = f[0].hypot(f[1]);
        b.platform_yaw = mz.abs();
        b.platform_vertical = f[2];
        Ok(b)
    }

    /// The deck text.
    fn write(&self, summary: &Summary, nodes: &[OutNode], lines: &[OutLine]) -> String {
        let pl = self.platform;
        let mut t = String::new();
        let spec = self.spec;
        let _ = writeln!(
            t,
            "! Generated by msqs {} farm: {}",
            env!("CARGO_PKG_VERSION"),
            spec.command.as_deref().unwrap_or("msqs::farm::generate")
        );
        let mut joined = Vec::new();
        for (name, link) in [("x", summary.link_x), ("y", summary.link_y)] {
            match link {
                Link::SharedLine if spec.buoys => {
                    joined.push(format!("shared lines with midspan buoys along {name}"))
                }
                Link::SharedLine => joined.push(format!("shared lines along {name}")),
                Link::SharedAnchor => joined.push(format!("shared anchors along {name}")),
                Link::None => {}
            }
        }
        let _ = writeln!(t, "! platform: {}", pl.description);
        let _ = writeln!(
            t,
            "! {} x {} platforms, spacing {} m, water depth {} m{}{}",
            summary.rows,
            summary.cols,
            num(summary.spacing),
            num(summary.depth),
            if joined.is_empty() { "" } else { "; " },
            joined.join(", ")
        );
        let _ = writeln!(
            t,
            "! bodies 1..{} row-major from the lowest y, each reference point at its platform's \
             centre (z = {}); new lines sized at rest for rho = {} kg/m^3, g = {} m/s^2 to the \
             horizontal tension of the lines they replace",
            summary.bodies.len(),
            num(pl.reference_z),
            summary.rho,
            summary.g
        );
        // LINE DICTIONARY.
        let extras = pl.deck.line_types.iter().all(|lt| {
            lt.internal_damping.is_some()
                && lt.added_mass_coefficient.is_some()
                && lt.normal_drag.is_some()
                && lt.tangential_drag.is_some()
        });
        t.push_str(
            "---------------------- LINE DICTIONARY ---------------------------------------\n",
        );
        if extras {
            t.push_str("LineType  Diam  MassDenInAir  EA  CB  CIntDamp  Ca  Cdn  Cdt\n");
            t.push_str("(-)  (m)  (kg/m)  (N)  (-)  (Pa-s)  (-)  (-)  (-)\n");
        } else {
            t.push_str("LineType  Diam  MassDenInAir  EA  CB\n");
            t.push_str("(-)  (m)  (kg/m)  (N)  (-)\n");
        }
        for lt in &pl.deck.line_types {
            let _ = write!(
                t,
                "{}  {}  {}  {}  {}",
                lt.name,
                lt.diameter,
                map_mass(lt),
                lt.axial_stiffness(),
                lt.seabed_friction
            );
            if extras {
                let _ = write!(
                    t,
                    "  {}  {}  {}  {}",
                    lt.internal_damping.unwrap(),
                    lt.added_mass_coefficient.unwrap(),
                    lt.normal_drag.unwrap(),
                    lt.tangential_drag.unwrap()
                );
            }
            t.push('\n');
        }
        // NODE PROPERTIES.
        t.push_str(
            "---------------------- NODE PROPERTIES ---------------------------------------\n",
        );
        let row = |cells: [&str; 10]| {
            format!(
                "{:<6} {:<10} {:>14} {:>14} {:>12} {:>8} {:>8} {:>4} {:>4} {:>4}\n",
                cells[0],
                cells[1],
                cells[2],
                cells[3],
                cells[4],
                cells[5],
                cells[6],
                cells[7],
                cells[8],
                cells[9]
            )
        };
        t.push_str(&row([
            "ID",
            "Attachment",
            "X",
            "Y",
            "Z",
            "M",
            "B",
            "FX",
            "FY",
            "FZ",
        ]));
        t.push_str(&row([
            "(-)", "(-)", "(m)", "(m)", "(m)", "(kg)", "(m^3)", "(N)", "(N)", "(N)",
        ]));
        for (i, n) in nodes.iter().enumerate() {
            let kind = match n.kind {
                NodeKind::Fix => "Fix",
                NodeKind::Connect => "Connect",
                NodeKind::Vessel => "Vessel",
            };
            let cells = [
                (i + 1).to_string(),
                kind.to_string(),
                value_text(&n.xyz[0]),
                value_text(&n.xyz[1]),
                value_text(&n.xyz[2]),
                format!("{}", n.mass),
                format!("{}", n.volume),
                value_text(&n.force[0]),
                value_text(&n.force[1]),
                value_text(&n.force[2]),
            ];
            t.push_str(&row(cells.each_ref().map(String::as_str)));
        }
        // LINE PROPERTIES.
        t.push_str(
            "---------------------- LINE PROPERTIES ---------------------------------------\n",
        );
        let width = pl
            .deck
            .line_types
            .iter()
            .map(|lt| lt.name.len())
            .max()
            .unwrap_or(8)
            .max(8);
        let _ = writeln!(
            t,
            "{:<6} {:<width$} {:>18} {:>8} {:>8}  Flags",
            "ID", "LineType", "UnstrLen", "NodeAnch", "NodeFair"
        );
        let _ = writeln!(
            t,
            "{:<6} {:<width$} {:>18} {:>8} {:>8}  (-)",
            "(-)", "(-)", "(m)", "(-)", "(-)"
        );
        for (i, l) in lines.iter().enumerate() {
            let length = match l.length {
                Value::Fixed(x) => format!("{x}"),
                Value::Iterated { guess: Some(g) } => format!("#{g}"),
                Value::Iterated { guess: None } => "#".to_string(),
            };
            let _ = writeln!(
                t,
                "{:<6} {:<width$} {length:>18} {:>8} {:>8}  {}",
                i + 1,
                pl.deck.line_types[l.line_type].name,
                l.anchor + 1,
                l.fairlead + 1,
                l.flags.join(" ")
            );
        }
        // BODIES.
        t.push_str("---------------------- BODIES ---------------------------------------------\n");
        let _ = writeln!(t, "{:<6} {:>14} {:>14} {:>6}  Nodes", "Body", "X", "Y", "Z");
        let _ = writeln!(
            t,
            "{:<6} {:>14} {:>14} {:>6}  (-)",
            "(-)", "(m)", "(m)", "(m)"
        );
        for b in &summary.bodies {
            let ids: Vec<String> = b.nodes.iter().map(|n| n.to_string()).collect();
            let _ = writeln!(
                t,
                "{:<6} {:>14} {:>14} {:>6}  {}",
                b.id,
                num(b.reference[0]),
                num(b.reference[1]),
                num(b.reference[2]),
                ids.join(" ")
            );
        }
        // SOLVER OPTIONS.
        t.push_str(
            "---------------------- SOLVER OPTIONS ---------------------------------------\n",
        );
        t.push_str("Option\n(-)\n");
        for o in &pl.deck.options.raw {
            if o.name.eq_ignore_ascii_case("repeat")
                || o.name.eq_ignore_ascii_case("no_node_contact")
            {
                continue;
            }
            let _ = writeln!(t, "{} {}", o.name, o.arguments.join(" "));
        }
        t
    }
}

/// MAP++'s MassDenInAir of a line type of either format [kg/m].
fn map_mass(lt: &LineType) -> f64 {
    match lt.material {
        Material::MapPlusPlus {
            mass_per_length_in_air,
            ..
        } => mass_per_length_in_air,
        Material::Paper { .. } => lt.mass_per_length_in_air(),
    }
}

/// A node of the farm deck.
struct OutNode {
    kind: NodeKind,
    xyz: [Value; 3],
    mass: f64,
    volume: f64,
    force: [Value; 3],
}

impl OutNode {
    /// Its position as written (guesses for `#` coordinates) [m].
    fn position(&self) -> [f64; 3] {
        self.xyz.map(|v| v.number().unwrap_or(0.0))
    }
}

/// A line of the farm deck.
struct OutLine {
    line_type: usize,
    length: Value,
    anchor: usize,
    fairlead: usize,
    flags: Vec<String>,
}
