//! The parsed deck: plain data in SI units, nothing solved or resolved yet.
//!
//! Indices (`Line::anchor`, `Line::line_type`, ...) are 0-based positions in the `Deck`'s
//! vectors; ids (`Node::id`, `Line::id`) are the 1-based numbers written in the deck.

use std::f64::consts::PI;

/// A deck entry that is either given or left to the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A number written as is, e.g. `400` [unit of its column].
    Fixed(f64),
    /// Written with a leading `#`: solved for. `#90` gives `guess: Some(90.0)`, a bare `#`
    /// gives `guess: None` [unit of its column].
    Iterated {
        /// Initial guess supplied after the `#`, if any [unit of its column].
        guess: Option<f64>,
    },
}

impl Value {
    /// True when the entry is solved for (`#`).
    pub fn is_iterated(&self) -> bool {
        matches!(self, Value::Iterated { .. })
    }

    /// The fixed number, or the guess of an iterated entry (`None` for a bare `#`).
    pub fn number(&self) -> Option<f64> {
        match *self {
            Value::Fixed(v) => Some(v),
            Value::Iterated { guess } => guess,
        }
    }
}

/// A node's Z entry: a [`Value`], or MAP++'s word `depth` (z = -water depth, resolved by the
/// caller, who knows the depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Height {
    /// A number or `#` entry [m], positive up.
    Value(Value),
    /// The word `depth`: the node lies on the seabed, z = -depth [m].
    Depth,
}

/// Which of the two deck dialects the text was written in (told apart by the LINE DICTIONARY
/// header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeckFormat {
    /// The 2013 paper's format: `LineType Diam RhoInAir E CB`.
    Paper,
    /// MAP++ (OpenFAST) format: `LineType Diam MassDenInAir EA CB [CIntDamp Ca Cdn Cdt]`.
    MapPlusPlus,
}

/// A line type's material, kept exactly as the deck states it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Material {
    /// Paper format: a material density and a Young's modulus.
    Paper {
        /// Density of the line material in air, `RhoInAir` [kg/m^3].
        density_in_air: f64,
        /// Young's modulus, `E` [N/m^2].
        youngs_modulus: f64,
    },
    /// MAP++ format: a mass per length and an axial stiffness.
    MapPlusPlus {
        /// Mass per unit length in air, `MassDenInAir` [kg/m].
        mass_per_length_in_air: f64,
        /// Axial stiffness, `EA` [N].
        axial_stiffness: f64,
    },
}

/// One row of the LINE DICTIONARY.
#[derive(Debug, Clone, PartialEq)]
pub struct LineType {
    /// Name used by LINE PROPERTIES to refer to this type (matched case-sensitively).
    pub name: String,
    /// Line diameter, `Diam` [m]; sets the displaced area A = pi·D²/4.
    pub diameter: f64,
    /// Material as given (density and E, or mass per length and EA).
    pub material: Material,
    /// Seabed friction coefficient, `CB` [-].
    pub seabed_friction: f64,
    /// MAP++ `CIntDamp`, internal damping [Pa·s]; unused by MAP++ and msqs.
    pub internal_damping: Option<f64>,
    /// MAP++ `Ca`, added-mass coefficient [-]; unused by MAP++ and msqs.
    pub added_mass_coefficient: Option<f64>,
    /// MAP++ `Cdn`, normal drag coefficient [-]; unused by MAP++ and msqs.
    pub normal_drag: Option<f64>,
    /// MAP++ `Cdt`, tangential drag coefficient [-]; unused by MAP++ and msqs.
    pub tangential_drag: Option<f64>,
    /// 1-based deck line this type was defined on.
    pub line: usize,
}

impl LineType {
    /// Cross-section area from the diameter, A = pi·D²/4 [m^2].
    pub fn area(&self) -> f64 {
        PI * self.diameter * self.diameter / 4.0
    }

    /// Mass per unit length in air [kg/m] (paper: RhoInAir·A).
    pub fn mass_per_length_in_air(&self) -> f64 {
        match self.material {
            Material::Paper { density_in_air, .. } => density_in_air * self.area(),
            Material::MapPlusPlus {
                mass_per_length_in_air,
                ..
            } => mass_per_length_in_air,
        }
    }

    /// Submerged weight per unit length W [N/m], positive down, for water density
    /// `rho_water` [kg/m^3] and gravity `g` [m/s^2].
    ///
    /// Paper (Eq. 17): W = g·A·(RhoInAir − rho_water). MAP++: W = g·(MassDenInAir − rho_water·A).
    /// (MAP++ itself takes pi = 3.14159264 here; we use the exact pi, a 1e-8 relative change
    /// in the buoyancy term.)
    pub fn weight_per_length(&self, rho_water: f64, g: f64) -> f64 {
        let area = self.area();
        match self.material {
            Material::Paper { density_in_air, .. } => g * area * (density_in_air - rho_water),
            Material::MapPlusPlus {
                mass_per_length_in_air,
                ..
            } => g * (mass_per_length_in_air - rho_water * area),
        }
    }

    /// Axial stiffness EA [N] (paper: E·A; MAP++: as given).
    pub fn axial_stiffness(&self) -> f64 {
        match self.material {
            Material::Paper { youngs_modulus, .. } => youngs_modulus * self.area(),
            Material::MapPlusPlus {
                axial_stiffness, ..
            } => axial_stiffness,
        }
    }
}

/// A node's role (the TYPE / Attachment column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    /// `fix`: fixed in the global frame (usually an anchor).
    Fix,
    /// `connect`: free junction between elements; its position is usually solved for.
    Connect,
    /// `vessel`: attached to the vessel; its position is prescribed by the vessel's motion.
    Vessel,
}

/// One row of NODE PROPERTIES.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Node number as written (1, 2, 3, ... in order).
    pub id: usize,
    /// Fix, Connect or Vessel.
    pub kind: NodeKind,
    /// X position [m] (global; for Vessel nodes relative to the vessel reference point).
    pub x: Value,
    /// Y position [m] (global; for Vessel nodes relative to the vessel reference point).
    pub y: Value,
    /// Z position [m], positive up, or `depth`.
    pub z: Height,
    /// Point mass hung on the node, `M` [kg]; adds M·g downwards.
    pub mass: f64,
    /// Displaced volume at the node, `B` [m^3]; adds rho·g·B upwards.
    pub displaced_volume: f64,
    /// External X force on the node, `FX` [N]; `#` = reaction left to the solver.
    pub fx: Value,
    /// External Y force on the node, `FY` [N]; `#` = reaction left to the solver.
    pub fy: Value,
    /// External Z force on the node, `FZ` [N]; `#` = reaction left to the solver.
    pub fz: Value,
    /// 1-based deck line this node was defined on (for copies made by `repeat`, the line of
    /// the original).
    pub line: usize,
}

/// One row of LINE PROPERTIES: an element between two nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Element number as written (1, 2, 3, ... in order).
    pub id: usize,
    /// Index into `Deck::line_types`.
    pub line_type: usize,
    /// Unstretched length, `UnstrLen` [m]; `#` = solved for.
    pub unstretched_length: Value,
    /// Index into `Deck::nodes` of the anchor end (`NodeAnch`).
    pub anchor: usize,
    /// Index into `Deck::nodes` of the fairlead end (`NodeFair`).
    pub fairlead: usize,
    /// Run-time flags, lower-cased, in deck order (e.g. `plot`, `tension_fair`); unknown
    /// flags are kept too (and warned about). A flag's numeric argument (`seg_size 10`) is
    /// not kept.
    pub flags: Vec<String>,
    /// 1-based deck line this element was defined on (for copies, the original's line).
    pub line: usize,
}

impl Line {
    /// True when the element carries `flag` (compared case-insensitively).
    pub fn has_flag(&self, flag: &str) -> bool {
        self.flags.iter().any(|f| f.eq_ignore_ascii_case(flag))
    }
}

/// One line of SOLVER OPTIONS as written: the option word and its arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct RawOption {
    /// The option word as written, e.g. `-snes_atol` or `repeat`.
    pub name: String,
    /// The words after it, as written.
    pub arguments: Vec<String>,
    /// 1-based deck line.
    pub line: usize,
}

/// SOLVER OPTIONS, mapped where msqs has a meaning for them; the caller decides how to use
/// them. `None` means the deck did not say.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolverOptions {
    /// Outer-loop (node force balance) absolute tolerance [N]: MAP++ `outer_tol`, PETSc
    /// `-snes_atol`.
    pub outer_tolerance: Option<f64>,
    /// Outer-loop relative residual tolerance [-]: PETSc `-snes_rtol`.
    pub outer_relative_tolerance: Option<f64>,
    /// Outer-loop step tolerance [-]: PETSc `-snes_stol`.
    pub outer_step_tolerance: Option<f64>,
    /// Outer-loop iteration limit [-]: MAP++ `outer_max_its`, PETSc `-snes_max_it`.
    pub outer_max_iterations: Option<usize>,
    /// Inner-loop (one element) function tolerance: MAP++ `inner_ftol` [-].
    pub inner_function_tolerance: Option<f64>,
    /// Inner-loop gradient (orthogonality) tolerance: MAP++ `inner_gtol` [-].
    pub inner_gradient_tolerance: Option<f64>,
    /// Inner-loop step tolerance: MAP++ `inner_xtol` [-].
    pub inner_step_tolerance: Option<f64>,
    /// Inner-loop iteration limit: MAP++ `inner_max_its` [-].
    pub inner_max_iterations: Option<usize>,
    /// MAP++ `repeat` angles [deg], in deck order; see [`Deck::expand_repeats`].
    pub repeat_angles_deg: Vec<f64>,
    /// msqs's `no_node_contact [N ...]`: no node-seabed contact for the nodes numbered (for
    /// every node with no numbers); the deck line it came from. `None`: contact everywhere.
    pub no_node_contact: Option<(Vec<usize>, usize)>,
    /// Every option line as written, mapped or not, in deck order.
    pub raw: Vec<RawOption>,
}

/// A whole input deck.
#[derive(Debug, Clone, PartialEq)]
pub struct Deck {
    /// Which dialect the deck was written in.
    pub format: DeckFormat,
    /// LINE DICTIONARY rows.
    pub line_types: Vec<LineType>,
    /// NODE PROPERTIES rows; `nodes[i].id == i + 1`.
    pub nodes: Vec<Node>,
    /// LINE PROPERTIES rows; `lines[i].id == i + 1`.
    pub lines: Vec<Line>,
    /// SOLVER OPTIONS.
    pub options: SolverOptions,
    /// The BODIES section (msqs's extension), in deck order; empty when the deck has none
    /// (then all Vessel nodes are one body, id 1, reference point at the origin).
    pub bodies: Vec<BodyRow>,
}

/// A rigid body's id as the deck writes it: a number or a name.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BodyId {
    /// A positive integer, e.g. `3`.
    Number(u64),
    /// A name `[A-Za-z_][A-Za-z0-9_]*`, e.g. `north` (case-sensitive).
    Name(String),
}

impl std::fmt::Display for BodyId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BodyId::Number(n) => write!(f, "{n}"),
            BodyId::Name(s) => f.write_str(s),
        }
    }
}

impl BodyId {
    /// Reads an id as written: digits are a number, `[A-Za-z_][A-Za-z0-9_]*` a name.
    pub fn parse(text: &str) -> Option<BodyId> {
        if !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit()) {
            return text.parse().ok().filter(|&n| n > 0).map(BodyId::Number);
        }
        let mut bytes = text.bytes();
        let first = bytes.next()?;
        (first.is_ascii_alphabetic() || first == b'_')
            .then_some(())
            .filter(|_| bytes.all(|b| b.is_ascii_alphanumeric() || b == b'_'))
            .map(|_| BodyId::Name(text.to_string()))
    }
}

/// One row of BODIES: a rigid body, its reference point and its Vessel nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyRow {
    /// The body's id.
    pub id: BodyId,
    /// The reference point at zero pose, global coordinates [m]: the body rotates about it
    /// and its moments are taken about it (displaced with the body).
    pub reference: [f64; 3],
    /// Indices into `Deck::nodes` of its Vessel nodes, in the order written.
    pub nodes: Vec<usize>,
    /// 1-based deck line.
    pub line: usize,
}
