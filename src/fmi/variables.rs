//! The FMU's variables, derived from the deck by one function that both `fmu-build` (to write
//! modelDescription.xml) and the FMU binary (at fmi2Instantiate) run, so the two cannot drift.
//!
//! Names (structured): parameters `env.depth`, `env.rho`, `env.g`, `line[k].L` (k = element id)
//! and, with pose inputs, each body's reference point; inputs `vessel[k].x/y/z` (k = node id) or
//! each body's pose; outputs `vessel[k].Fx/Fy/Fz` (the load on the vessel at that node),
//! `line[k].T_fair`, `.T_anch`, `.H`, `.V`, `.L_B`, `node[k].x/y/z` for Connect nodes,
//! `line[k].L_solved` for iterated lengths, `K[i,j]` (1-based; K_nodes, or with pose inputs the
//! coupled body stiffness: only the entries of its non-zero 6x6 blocks), each body's load with
//! pose inputs, `solver.iterations`, `solver.residual`.
//!
//! A body's prefix ([`body_prefix`]): `platform` when the deck has one body (today's names,
//! whatever its id), else `platform[ID]` for a numbered body and `platform.NAME` for a named
//! one; then `.x .. .yaw` (inputs), `.reference.x/y/z` (parameters), `.Fx .. .Mz` (outputs).
//! With M bodies in deck order, pose coordinate d of body b is the stacked coordinate 6 b + d
//! (the columns of the 6M x 6M coupled stiffness, its rows the loads): `K[6i+r+1,6j+c+1]` is
//! -d(load r of body i)/d(coordinate c of body j).

use crate::deck::{BodyId, NodeKind};
use crate::model::System;

/// The prefix of body `b`'s variables: `platform` if the system has one body, else
/// `platform[ID]` (a numbered body) or `platform.NAME` (a named one).
pub fn body_prefix(system: &System, b: usize) -> String {
    if system.bodies.len() == 1 {
        return "platform".to_string();
    }
    match &system.bodies[b].id {
        BodyId::Number(n) => format!("platform[{n}]"),
        BodyId::Name(name) => format!("platform.{name}"),
    }
}

/// How a body is named in descriptions: `the platform` (one body) or `body ID`.
fn body_label(system: &System, b: usize) -> String {
    if system.bodies.len() == 1 {
        "the platform".to_string()
    } else {
        format!("body {}", system.bodies[b].id)
    }
}

/// Which inputs the FMU takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputMode {
    /// x, y, z of every Vessel node.
    Nodes,
    /// One rigid-body pose (x, y, z, roll, pitch, yaw) about a reference point.
    Pose,
}

impl InputMode {
    pub fn name(self) -> &'static str {
        match self {
            InputMode::Nodes => "nodes",
            InputMode::Pose => "pose",
        }
    }

    pub fn parse(text: &str) -> Option<InputMode> {
        match text {
            "nodes" => Some(InputMode::Nodes),
            "pose" => Some(InputMode::Pose),
            _ => None,
        }
    }
}

/// The file in the FMU's resources/ that holds the [`BuildOptions`] (`BuildOptions::to_text`).
pub const BUILD_OPTIONS_FILE: &str = "build.txt";

/// What `fmu-build` was told, stored in the FMU's resources next to the deck.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildOptions {
    pub input_mode: InputMode,
    /// Water depth [m]; `None`: the deck's default (the deepest Fix node).
    pub depth: Option<f64>,
    /// Water density [kg/m^3]; `None`: 1025.
    pub rho: Option<f64>,
    /// Gravity [m/s^2]; `None`: 9.81.
    pub g: Option<f64>,
    /// File name of the deck inside resources/.
    pub deck_file: String,
    /// The digest of the FMU's library (binaries/linux64/msqs.so) that the packager wrote
    /// ([`library_digest`]), part of the GUID: FMUs of one deck made with libraries of different
    /// bytes have different GUIDs, so that a saved state of one is refused by the other. Empty
    /// for an instance made in-process without a packaged library (tests, benchmarks).
    pub library: String,
}

impl BuildOptions {
    /// The `resources/build.txt` text: one `key = value` per line.
    pub fn to_text(&self) -> String {
        let opt = |v: Option<f64>| v.map_or("default".to_string(), |v| format!("{v:?}"));
        let mut text = format!(
            "# msqs FMU build options\ninputs = {}\ndepth = {}\nrho = {}\ng = {}\ndeck = {}\n",
            self.input_mode.name(),
            opt(self.depth),
            opt(self.rho),
            opt(self.g),
            self.deck_file
        );
        if !self.library.is_empty() {
            text.push_str(&format!("library = {}\n", self.library));
        }
        text
    }

    /// Reads `to_text`'s format back.
    pub fn from_text(text: &str) -> Result<BuildOptions, String> {
        let mut options = BuildOptions {
            input_mode: InputMode::Nodes,
            depth: None,
            rho: None,
            g: None,
            deck_file: String::new(),
            library: String::new(),
        };
        for (number, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let (key, value) = line
                .split_once('=')
                .ok_or_else(|| format!("build.txt line {}: expected key = value", number + 1))?;
            let (key, value) = (key.trim(), value.trim());
            let number_or_default = |v: &str| -> Result<Option<f64>, String> {
                if v == "default" {
                    Ok(None)
                } else {
                    v.parse::<f64>()
                        .map(Some)
                        .map_err(|_| format!("build.txt: {key} = {v} is not a number"))
                }
            };
            match key {
                "inputs" => {
                    options.input_mode = InputMode::parse(value)
                        .ok_or_else(|| format!("build.txt: unknown inputs mode {value}"))?
                }
                "depth" => options.depth = number_or_default(value)?,
                "rho" => options.rho = number_or_default(value)?,
                "g" => options.g = number_or_default(value)?,
                "deck" => options.deck_file = value.to_string(),
                "library" => options.library = value.to_string(),
                other => return Err(format!("build.txt: unknown key {other}")),
            }
        }
        if options.deck_file.is_empty() {
            return Err("build.txt names no deck".to_string());
        }
        Ok(options)
    }
}

/// The digest of an FMU library's bytes that [`BuildOptions::library`] records:
/// `fnv1a64-<16 hex digits>-<length in bytes>`. It identifies a build, it is no signature.
pub fn library_digest(bytes: &[u8]) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &byte in bytes {
        hash = (hash ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64-{hash:016x}-{}", bytes.len())
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

/// Per-element output quantities.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineQuantity {
    FairleadTension,
    AnchorTension,
    H,
    V,
    LayLength,
}

/// The FMI type of a variable. All values are held as f64 inside the instance (an Integer is
/// exact there, a Boolean is 0 or 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

/// What the master does when a pose cannot be solved (`solver.on_failure`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnFailure {
    /// 1: fmi2DoStep returns fmi2Discard and asks the master to stop (fmi2Terminated).
    Stop = 1,
    /// 2: fmi2DoStep returns fmi2Warning; the outputs hold the last good solution.
    Hold = 2,
}

impl OnFailure {
    pub fn from_code(code: f64) -> Option<OnFailure> {
        match code {
            1.0 => Some(OnFailure::Stop),
            2.0 => Some(OnFailure::Hold),
            _ => None,
        }
    }
}

/// What a variable stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    Depth,
    Rho,
    Gravity,
    /// Unstretched length of element `element` (index) [m]; the guess if iterated.
    Length {
        element: usize,
    },
    /// Reference point of a body at zero pose: axis `axis % 3` of body `axis / 3` (deck
    /// order) [m].
    Reference {
        axis: usize,
    },
    /// Position of Vessel node `node` (index), axis 0..3 [m].
    VesselPosition {
        node: usize,
        axis: usize,
    },
    /// Pose degree of freedom `dof % 6` (x, y, z [m], roll, pitch, yaw [rad]) of body
    /// `dof / 6` (deck order): the stacked pose coordinate.
    Pose {
        dof: usize,
    },
    /// Load on the vessel at Vessel node `node`, axis 0..3 [N].
    VesselLoad {
        node: usize,
        axis: usize,
    },
    /// Per-element result.
    Line {
        element: usize,
        quantity: LineQuantity,
    },
    /// Solved position of Connect node `node`, axis 0..3 [m].
    NodePosition {
        node: usize,
        axis: usize,
    },
    /// Solved unstretched length of an iterated element [m].
    SolvedLength {
        element: usize,
    },
    /// Stiffness entry (row, column), 0-based (with pose inputs: of the stacked 6M x 6M
    /// coupled body stiffness).
    Stiffness {
        row: usize,
        col: usize,
    },
    /// 6-DOF load component `dof % 6` (Fx .. Mz) [N, N m] of body `dof / 6`.
    BodyLoad {
        dof: usize,
    },
    /// `solver.on_failure` (Integer parameter, [`OnFailure`]).
    OnFailure,
    /// `solver.ok`: the outputs are the solution at the current inputs (Boolean output).
    Ok,
    Iterations,
    Residual,
}

/// One FMI variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub description: String,
    pub causality: Causality,
    pub kind: VarType,
    /// The unit's name in UnitDefinitions ("" for Integer and Boolean variables).
    pub unit: &'static str,
    /// Start value (parameters and inputs).
    pub start: Option<f64>,
    pub binding: Binding,
}

impl Variable {
    /// A Real output that changes continuously with the inputs (everything but `solver.*`):
    /// what fmi2GetDirectionalDerivative differentiates.
    pub fn is_continuous_output(&self) -> bool {
        self.causality == Causality::Output
            && self.kind == VarType::Real
            && !matches!(self.binding, Binding::Residual)
    }

    /// The display unit the modelDescription proposes for the variable, if any.
    pub fn display_unit(&self) -> Option<&'static str> {
        if self.kind != VarType::Real {
            return None;
        }
        UNITS
            .iter()
            .find(|u| u.name == self.unit)
            .and_then(|u| u.display.first())
            .map(|d| d.0)
    }
}

/// A unit: its name, SI base exponents (kg, m, s, rad), and display units (name, factor:
/// value in the display unit = factor * value in the unit; the first is the one proposed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDefinition {
    pub name: &'static str,
    pub exponents: [i32; 4],
    pub display: &'static [(&'static str, f64)],
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The units of the variables.
pub const UNITS: [UnitDefinition; 9] = [
    UnitDefinition {
        name: "m",
        exponents: [0, 1, 0, 0],
        display: &[],
    },
    UnitDefinition {
        name: "kg/m3",
        exponents: [1, -3, 0, 0],
        display: &[],
    },
    UnitDefinition {
        name: "m/s2",
        exponents: [0, 1, -2, 0],
        display: &[],
    },
    UnitDefinition {
        name: "rad",
        exponents: [0, 0, 0, 1],
        display: &[("deg", DEG)],
    },
    UnitDefinition {
        name: "N",
        exponents: [1, 1, -2, 0],
        display: &[("kN", 1e-3), ("MN", 1e-6)],
    },
    UnitDefinition {
        name: "N.m",
        exponents: [1, 2, -2, 0],
        display: &[("kN.m", 1e-3), ("MN.m", 1e-6)],
    },
    UnitDefinition {
        name: "N/m",
        exponents: [1, 0, -2, 0],
        display: &[("kN/m", 1e-3)],
    },
    UnitDefinition {
        name: "N/rad",
        exponents: [1, 1, -2, -1],
        display: &[("kN/rad", 1e-3), ("kN/deg", 1e-3 / DEG)],
    },
    UnitDefinition {
        name: "N.m/rad",
        exponents: [1, 2, -2, -1],
        display: &[("MN.m/rad", 1e-6), ("kN.m/deg", 1e-3 / DEG)],
    },
];

const AXES: [&str; 3] = ["x", "y", "z"];
const POSE: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
const LOADS: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
/// The columns of the body stiffness: translations and small rotations about the global axes.
const SMALL: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The unit of K_body entry (row, col): translations [m] and rotations [rad] by forces [N] and
/// moments [N m].
fn body_stiffness_unit(row: usize, col: usize) -> &'static str {
    match (row < 3, col < 3) {
        (true, true) => "N/m",
        (true, false) => "N/rad",
        (false, true) => "N", // N m per m
        (false, false) => "N.m/rad",
    }
}

/// The variable table of `system` built with `options`. Value references are 1, 2, ... in
/// table order.
pub fn variables(system: &System, options: &BuildOptions) -> Vec<Variable> {
    let mut table = Vec::new();
    let mut push = |name: String,
                    description: String,
                    causality: Causality,
                    unit: &'static str,
                    start: Option<f64>,
                    binding: Binding| {
        let value_reference = table.len() as u32 + 1;
        let kind = match binding {
            Binding::OnFailure | Binding::Iterations => VarType::Integer,
            Binding::Ok => VarType::Boolean,
            _ => VarType::Real,
        };
        table.push(Variable {
            name,
            value_reference,
            description,
            causality,
            kind,
            unit,
            start,
            binding,
        });
    };
    let env = system.environment;
    use Causality::*;
    push(
        "env.depth".into(),
        "Water depth; the seabed is z = -depth".into(),
        Parameter,
        "m",
        Some(env.depth),
        Binding::Depth,
    );
    push(
        "env.rho".into(),
        "Water density".into(),
        Parameter,
        "kg/m3",
        Some(env.rho),
        Binding::Rho,
    );
    push(
        "env.g".into(),
        "Gravity".into(),
        Parameter,
        "m/s2",
        Some(env.g),
        Binding::Gravity,
    );
    for (i, e) in system.elements.iter().enumerate() {
        push(
            format!("line[{}].L", e.id),
            if e.length_iterated {
                format!(
                    "Unstretched length of element {} (initial guess: it is solved for)",
                    e.id
                )
            } else {
                format!("Unstretched length of element {}", e.id)
            },
            Parameter,
            "m",
            Some(e.properties.L),
            Binding::Length { element: i },
        );
    }
    let vessels = system.vessel_nodes();
    match options.input_mode {
        InputMode::Nodes => {
            for &v in &vessels {
                let id = system.nodes[v].id;
                for (axis, a) in AXES.iter().enumerate() {
                    push(
                        format!("vessel[{id}].{a}"),
                        format!("Position of vessel node {id}, {a} (global)"),
                        Input,
                        "m",
                        Some(system.nodes[v].position[axis]),
                        Binding::VesselPosition { node: v, axis },
                    );
                }
            }
        }
        InputMode::Pose => {
            let one = system.bodies.len() == 1;
            for (b, body) in system.bodies.iter().enumerate() {
                let (prefix, label) = (body_prefix(system, b), body_label(system, b));
                for (axis, a) in AXES.iter().enumerate() {
                    push(
                        format!("{prefix}.reference.{a}"),
                        if one {
                            format!(
                                "Reference point of the pose inputs at zero pose, {a}; moments \
                                 and rotations are about it"
                            )
                        } else {
                            format!(
                                "Reference point of {label}'s pose inputs at zero pose, {a}; its \
                                 moments and rotations are about it"
                            )
                        },
                        Parameter,
                        "m",
                        Some(body.reference[axis]),
                        Binding::Reference { axis: 3 * b + axis },
                    );
                }
            }
            for b in 0..system.bodies.len() {
                let (prefix, label) = (body_prefix(system, b), body_label(system, b));
                for (dof, d) in POSE.iter().enumerate() {
                    push(
                        format!("{prefix}.{d}"),
                        if one && dof < 3 {
                            format!("Platform displacement {d} of the reference point")
                        } else if one {
                            format!(
                                "Platform rotation {d} (R = Rz(yaw) Ry(pitch) Rx(roll), about the \
                                 reference point)"
                            )
                        } else if dof < 3 {
                            format!("Displacement {d} of {label}'s reference point")
                        } else {
                            format!(
                                "Rotation {d} of {label} (R = Rz(yaw) Ry(pitch) Rx(roll), about \
                                 its reference point)"
                            )
                        },
                        Input,
                        if dof < 3 { "m" } else { "rad" },
                        Some(0.0),
                        Binding::Pose { dof: 6 * b + dof },
                    );
                }
            }
        }
    }
    for &v in &vessels {
        let id = system.nodes[v].id;
        for (axis, a) in ["Fx", "Fy", "Fz"].iter().enumerate() {
            push(
                format!("vessel[{id}].{a}"),
                format!("Mooring load on the vessel at node {id}, {a} (the line forces there)"),
                Output,
                "N",
                None,
                Binding::VesselLoad { node: v, axis },
            );
        }
    }
    for (i, e) in system.elements.iter().enumerate() {
        for (quantity, name, description, unit) in [
            (
                LineQuantity::FairleadTension,
                "T_fair",
                "fairlead tension",
                "N",
            ),
            (LineQuantity::AnchorTension, "T_anch", "anchor tension", "N"),
            (LineQuantity::H, "H", "horizontal fairlead force", "N"),
            (LineQuantity::V, "V", "vertical fairlead force (down)", "N"),
            (
                LineQuantity::LayLength,
                "L_B",
                "unstretched length on the seabed",
                "m",
            ),
        ] {
            push(
                format!("line[{}].{name}", e.id),
                format!("Element {}: {description}", e.id),
                Output,
                unit,
                None,
                Binding::Line {
                    element: i,
                    quantity,
                },
            );
        }
    }
    for (n, node) in system.nodes.iter().enumerate() {
        if node.kind == NodeKind::Connect {
            for (axis, a) in AXES.iter().enumerate() {
                push(
                    format!("node[{}].{a}", node.id),
                    format!("Solved position of connect node {}, {a}", node.id),
                    Output,
                    "m",
                    None,
                    Binding::NodePosition { node: n, axis },
                );
            }
        }
    }
    for (i, e) in system.elements.iter().enumerate() {
        if e.length_iterated {
            push(
                format!("line[{}].L_solved", e.id),
                format!("Solved unstretched length of element {}", e.id),
                Output,
                "m",
                None,
                Binding::SolvedLength { element: i },
            );
        }
    }
    match options.input_mode {
        InputMode::Nodes => {
            let size = 3 * vessels.len();
            for row in 0..size {
                for col in 0..size {
                    push(
                        format!("K[{},{}]", row + 1, col + 1),
                        format!(
                            "Stiffness K_nodes[{},{}] = -dF/dx of the vessel node loads",
                            row + 1,
                            col + 1
                        ),
                        Output,
                        "N/m",
                        None,
                        Binding::Stiffness { row, col },
                    );
                }
            }
        }
        InputMode::Pose => {
            // The entries of the non-zero 6x6 blocks only, row by row of the 6M x 6M matrix.
            let coupled = crate::body::coupling(system);
            let one = system.bodies.len() == 1;
            for (i, columns) in coupled.iter().enumerate() {
                for (r, load) in LOADS.iter().enumerate() {
                    let row = 6 * i + r;
                    for &j in columns {
                        for (c, small) in SMALL.iter().enumerate() {
                            let col = 6 * j + c;
                            let description = if one {
                                format!(
                                    "Body stiffness K_body[{},{}] = -d(load)/d(x, y, z, small \
                                     rotations about the global axes at the current pose; not \
                                     the Euler-angle inputs), moments about the displaced \
                                     reference point",
                                    row + 1,
                                    col + 1
                                )
                            } else {
                                format!(
                                    "Coupled body stiffness: -d({} of body {})/d({} of body {}) \
                                     (small rotations about the global axes; moments about the \
                                     displaced reference point)",
                                    load, system.bodies[i].id, small, system.bodies[j].id
                                )
                            };
                            push(
                                format!("K[{},{}]", row + 1, col + 1),
                                description,
                                Output,
                                body_stiffness_unit(r, c),
                                None,
                                Binding::Stiffness { row, col },
                            );
                        }
                    }
                }
            }
            for b in 0..system.bodies.len() {
                let (prefix, label) = (body_prefix(system, b), body_label(system, b));
                for (dof, d) in LOADS.iter().enumerate() {
                    push(
                        format!("{prefix}.{d}"),
                        if one {
                            format!(
                                "Mooring load on the platform, {d}, moments about the displaced \
                                 reference point"
                            )
                        } else {
                            format!(
                                "Mooring load on {label}, {d}, moments about its displaced \
                                 reference point"
                            )
                        },
                        Output,
                        if dof < 3 { "N" } else { "N.m" },
                        None,
                        Binding::BodyLoad { dof: 6 * b + dof },
                    );
                }
            }
        }
    }
    // The solver's variables: an Integer parameter, then the discrete outputs.
    push(
        "solver.on_failure".into(),
        "What a pose that cannot be solved does: 1 = stop (fmi2DoStep returns fmi2Discard and \
         asks the master to stop), 2 = hold (fmi2DoStep returns fmi2Warning, the outputs keep \
         the last good solution and solver.ok is false)"
            .into(),
        Parameter,
        "",
        Some(OnFailure::Stop as i32 as f64),
        Binding::OnFailure,
    );
    push(
        "solver.ok".into(),
        "The outputs are the solution at the current inputs (false: they are the last good \
         solution's, because the current inputs could not be solved)"
            .into(),
        Output,
        "",
        None,
        Binding::Ok,
    );
    push(
        "solver.iterations".into(),
        "Outer Newton iterations of the last good solve".into(),
        Output,
        "",
        None,
        Binding::Iterations,
    );
    push(
        "solver.residual".into(),
        "Largest node force residual of the last good solve, relative to the force scale".into(),
        Output,
        "",
        None,
        Binding::Residual,
    );
    table
}

/// A GUID that hashes the msqs version, the deck text, the build options (with the library's
/// digest) and the variable table (FNV-1a, 128 bits), so an FMU whose modelDescription does
/// not match its resources is caught at fmi2Instantiate, and the states of two builds (another
/// deck, options, version or library) do not restore into each other.
pub fn guid(deck_text: &str, options: &BuildOptions, table: &[Variable]) -> String {
    let mut text = String::with_capacity(deck_text.len() + 64 * table.len());
    text.push_str(concat!("msqs ", env!("CARGO_PKG_VERSION"), "\u{0}"));
    text.push_str(deck_text);
    text.push('\u{0}');
    text.push_str(&options.to_text());
    for v in table {
        text.push_str(&format!(
            "\u{0}{}|{}|{:?}|{:?}|{}|{:?}",
            v.name, v.value_reference, v.causality, v.kind, v.unit, v.start
        ));
    }
    let mut a: u64 = 0xcbf2_9ce4_8422_2325;
    let mut b: u64 = 0x6c62_272e_07bb_0142;
    for byte in text.bytes() {
        a = (a ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3);
        b = (b ^ byte as u64)
            .wrapping_mul(0x0000_0100_0000_01b3)
            .rotate_left(7);
    }
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
