//! `msqs solve DECK` and `msqs check DECK`.
#![allow(non_snake_case)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use msqs::catenary::{profile_point, LineProperties};
use msqs::deck::{self, NodeKind};
use msqs::equilibrium::{ElementState, Equilibrium, Solution};
use msqs::model::{EnvironmentSettings, System};
use msqs::stiffness::{body_load, body_stiffness, NodeStiffness};
use msqs::vessel::Pose;
use serde::ser::SerializeSeq;
use serde::Serialize;
use serde_json::{json, Value};

/// Where the deck's water and gravity come from.
#[derive(Args, Clone)]
pub struct EnvironmentArgs {
    /// Water depth [m]; the seabed is z = -depth. Default: the depth of the deepest Fix node
    /// (required for MAP++ decks that write `depth`).
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    depth: Option<f64>,
    /// Water density [kg/m^3] (default 1025).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    rho: Option<f64>,
    /// Gravity [m/s^2] (default 9.81; OpenFAST uses 9.80665).
    #[arg(long, value_name = "G", allow_hyphen_values = true)]
    g: Option<f64>,
}

#[derive(Args)]
pub struct CheckArgs {
    /// The deck file.
    deck: PathBuf,
    #[command(flatten)]
    environment: EnvironmentArgs,
}

#[derive(Args)]
pub struct SolveArgs {
    /// The deck file.
    deck: PathBuf,
    #[command(flatten)]
    environment: EnvironmentArgs,
    /// Displace the Vessel nodes as one rigid body about the origin: x,y,z [m] and roll,pitch,yaw
    /// [deg]. A vessel point p (deck coordinates) goes to (x, y, z) + R p with
    /// R = Rz(yaw) Ry(pitch) Rx(roll): roll about x first, then pitch about y, then yaw about z,
    /// about fixed global axes.
    #[arg(long, value_name = "x,y,z,roll,pitch,yaw", allow_hyphen_values = true)]
    pose: Option<String>,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
    /// Draw the line profiles (side view x-z and plan view x-y) into FILE: .svg, or .png (the
    /// same figure rasterised by resvg at 2 pixels per SVG pixel: 2240 pixels wide, up to 1220
    /// high as the data need; its text in a font built into msqs).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Add N points (s, x, y, z, T) of each element's profile in global coordinates (N >= 2).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    profile: Option<usize>,
    /// Print the linearised stiffness at the solution: `body` (the default) the 6x6 K_body of
    /// the Vessel nodes moving as one rigid body, `nodes` also the 3n x 3n K_nodes. K = -dF/dq,
    /// F the mooring load on the vessel, moments about the displaced reference point (the
    /// --pose translation), rotations as small rotations about the global axes.
    #[arg(long, num_args = 0..=1, default_missing_value = "body", value_name = "body|nodes",
          value_parser = ["body", "nodes"])]
    stiffness: Option<String>,
    /// Outer tolerance: the largest node force residual relative to the force scale [-].
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<f64>,
    /// Outer Newton iteration limit.
    #[arg(long, allow_hyphen_values = true)]
    max_iterations: Option<usize>,
}

/// Reads and converts a deck, printing every warning to stderr.
fn load(path: &Path, env: &EnvironmentArgs) -> Result<System, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let parsed = deck::parse_bytes(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    for w in &parsed.warnings {
        eprintln!("msqs: {}: {w}", path.display());
    }
    let settings = EnvironmentSettings {
        depth: env.depth,
        rho: env.rho,
        g: env.g,
    };
    let mut warnings = Vec::new();
    let system = System::from_deck(&parsed.deck, &settings, &mut warnings)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    for w in &warnings {
        eprintln!("msqs: warning: {}: {w}", path.display());
    }
    Ok(system)
}

fn kind_name(kind: NodeKind) -> &'static str {
    match kind {
        NodeKind::Fix => "fix",
        NodeKind::Connect => "connect",
        NodeKind::Vessel => "vessel",
    }
}

pub fn check(args: &CheckArgs) -> Result<ExitCode, String> {
    let system = load(&args.deck, &args.environment)?;
    let env = system.environment;
    outln!(
        "{}: {} nodes, {} elements; depth {} m, rho {} kg/m^3, g {} m/s^2",
        args.deck.display(),
        system.nodes.len(),
        system.elements.len(),
        env.depth,
        env.rho,
        env.g
    );
    let unknowns: Vec<String> = system
        .unknowns
        .iter()
        .map(|u| system.describe(*u))
        .collect();
    let equations: Vec<String> = system
        .equations
        .iter()
        .map(|q| format!("node {} F{}", system.nodes[q.node].id, q.axis.name()))
        .collect();
    outln!("unknowns ({}): {}", unknowns.len(), list(&unknowns));
    outln!("equations ({}): {}", equations.len(), list(&equations));
    let seabed: Vec<String> = system
        .elements
        .iter()
        .filter(|e| e.properties.anchor_on_seabed)
        .map(|e| e.id.to_string())
        .collect();
    outln!("elements that may rest on the seabed: {}", list(&seabed));
    if system.unknowns.is_empty() {
        outln!("no outer loop: every element is solved on its own");
    }
    outln!("ok: the counts match");
    Ok(ExitCode::SUCCESS)
}

fn list(items: &[String]) -> String {
    if items.is_empty() {
        "none".to_string()
    } else {
        items.join(", ")
    }
}

/// What `--plot FILE` writes, from FILE's extension (either case).
#[derive(Clone, Copy)]
enum PlotFormat {
    Svg,
    #[cfg(feature = "png")]
    Png,
}

impl PlotFormat {
    fn of(path: &Path) -> Result<PlotFormat, String> {
        let extension = path.extension().and_then(|e| e.to_str());
        match extension.map(str::to_ascii_lowercase).as_deref() {
            Some("svg") => Ok(PlotFormat::Svg),
            #[cfg(feature = "png")]
            Some("png") => Ok(PlotFormat::Png),
            #[cfg(not(feature = "png"))]
            Some("png") => Err(format!(
                "--plot {}: this msqs was built without PNG output (cargo feature `png`); \
                 use FILE.svg",
                path.display()
            )),
            _ => Err(format!(
                "--plot {}: {}; the supported formats are FILE.svg and FILE.png",
                path.display(),
                match extension {
                    Some(e) => format!("unsupported extension .{e}"),
                    None => "no extension".to_string(),
                }
            )),
        }
    }
}

/// Parses `x,y,z,roll,pitch,yaw` (angles in degrees).
fn parse_pose(text: &str) -> Result<Pose, String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--pose expects six numbers x,y,z,roll,pitch,yaw, got {text:?}"))?;
    if values.len() != 6 || values.iter().any(|v| !v.is_finite()) {
        return Err(format!(
            "--pose expects six finite numbers x,y,z,roll,pitch,yaw, got {text:?}"
        ));
    }
    Ok(Pose {
        translation: [values[0], values[1], values[2]],
        rotation: [values[3], values[4], values[5]].map(f64::to_radians),
    })
}

pub fn run(args: &SolveArgs) -> Result<ExitCode, String> {
    super::check_profile(args.profile)?;
    let plot = args
        .plot
        .as_deref()
        .map(|path| PlotFormat::of(path).map(|format| (path, format)))
        .transpose()?;
    let pose = args.pose.as_deref().map(parse_pose).transpose()?;
    let mut system = load(&args.deck, &args.environment)?;
    if let Some(t) = args.tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(format!("--tolerance must be in (0, 1), got {t}"));
        }
        system.settings.tolerance = t;
    }
    if let Some(n) = args.max_iterations {
        system.settings.max_iterations = n.max(1);
    }
    let vessels = system.vessel_nodes();
    let mut equilibrium = Equilibrium::new(system);
    if let Some(pose) = pose {
        for &i in &vessels {
            let p = pose.apply(equilibrium.system().nodes[i].position);
            equilibrium.set_position(i, p).map_err(|e| e.to_string())?;
        }
    }
    let solution = match equilibrium.solve() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("msqs: {}: {e}", args.deck.display());
            return Ok(ExitCode::from(1));
        }
    };
    let stiffness = match &args.stiffness {
        None => None,
        Some(which) => {
            let vessels = equilibrium.system().vessel_nodes();
            if vessels.is_empty() {
                return Err(format!(
                    "{}: --stiffness needs Vessel nodes; this deck has none",
                    args.deck.display()
                ));
            }
            let k = match equilibrium.vessel_stiffness(&solution) {
                Ok(k) => k,
                Err(e) => {
                    eprintln!("msqs: {}: stiffness: {e}", args.deck.display());
                    return Ok(ExitCode::from(1));
                }
            };
            let reference = pose.map(|p| p.translation).unwrap_or([0.0; 3]);
            let system = equilibrium.system();
            Some(Stiffness {
                body: body_stiffness(&k, &solution, system, reference),
                load: body_load(&solution, system, &vessels, reference),
                nodes: (which == "nodes").then_some(k),
            })
        }
    };
    let system = equilibrium.system();
    if let Some((path, format)) = plot {
        let svg = super::plot::svg(system, &solution, &args.deck.display().to_string());
        let bytes = match format {
            PlotFormat::Svg => svg.into_bytes(),
            #[cfg(feature = "png")]
            PlotFormat::Png => super::png::png(&svg).map_err(|e| format!("--plot: {e}"))?,
        };
        std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("msqs: wrote the profile plot to {}", path.display());
    }
    if args.json {
        let mut out = solution_json(system, &solution, args.profile);
        if let Some(k) = &stiffness {
            let mut block = json!({ "body": k.body });
            if let Some(nodes) = &k.nodes {
                block["nodes"] = json!(nodes.matrix);
                block["node_ids"] = json!(nodes
                    .nodes
                    .iter()
                    .map(|&i| system.nodes[i].id)
                    .collect::<Vec<_>>());
            }
            out.fields["stiffness"] = block;
            out.fields["body_load"] = json!(k.load);
        }
        super::output::json(&out);
    } else {
        print_tables(system, &solution, args.profile);
        if let Some(k) = &stiffness {
            print_stiffness(system, k);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The stiffness at a solution, for printing.
struct Stiffness {
    body: [[f64; 6]; 6],
    load: [f64; 6],
    nodes: Option<NodeStiffness>,
}

fn print_stiffness(system: &System, k: &Stiffness) {
    outln!();
    let names = ["x", "y", "z", "roll", "pitch", "yaw"];
    outln!(
        "body load on the vessel (moments about the reference point): Fx {:.1} N, Fy {:.1} N, \
         Fz {:.1} N, Mx {:.1} N m, My {:.1} N m, Mz {:.1} N m",
        k.load[0],
        k.load[1],
        k.load[2],
        k.load[3],
        k.load[4],
        k.load[5]
    );
    outln!(
        "K_body = -d(load)/d(x, y, z, small rotations about the global x, y, z axes at the \
         pose) [N/m, N/rad, N m/m, N m/rad]:"
    );
    out!("  {:>6}", "");
    for n in names {
        out!(" {n:>13}");
    }
    outln!();
    for (i, row) in k.body.iter().enumerate() {
        out!("  {:>6}", names[i]);
        for v in row {
            out!(" {v:>13.5e}");
        }
        outln!();
    }
    if let Some(nodes) = &k.nodes {
        outln!("K_nodes = -dF/dx of the Vessel nodes [N/m] (rows and columns: node axis):");
        let labels: Vec<String> = nodes
            .nodes
            .iter()
            .flat_map(|&i| ["x", "y", "z"].map(|a| format!("{}{a}", system.nodes[i].id)))
            .collect();
        out!("  {:>6}", "");
        for l in &labels {
            out!(" {l:>12}");
        }
        outln!();
        for (i, row) in nodes.matrix.iter().enumerate() {
            out!("  {:>6}", labels[i]);
            for v in row {
                out!(" {v:>12.4e}");
            }
            outln!();
        }
    }
}

/// `n` points of an element's profile in global coordinates (Eq. 15).
pub fn global_profile(
    system: &System,
    solution: &Solution,
    index: usize,
    n: usize,
) -> Vec<[f64; 5]> {
    (0..n)
        .map(|k| global_point(system, solution, index, n, k))
        .collect()
}

/// Point `k` of `n` (evenly spaced in s) of an element's profile in global coordinates:
/// s, x, y, z, T.
fn global_point(
    system: &System,
    solution: &Solution,
    index: usize,
    n: usize,
    k: usize,
) -> [f64; 5] {
    let e = &system.elements[index];
    let state: &ElementState = &solution.elements[index];
    let props = LineProperties {
        L: state.L,
        ..e.properties
    };
    let anchor = solution.positions[e.anchor];
    let s = state.L * k as f64 / (n - 1) as f64;
    let q = profile_point(
        state.solution.H,
        state.solution.V,
        state.solution.regime,
        &props,
        state.l,
        s,
    );
    [
        s,
        anchor[0] + q.x * state.direction[0],
        anchor[1] + q.x * state.direction[1],
        anchor[2] + q.z,
        q.T,
    ]
}

fn solution_json<'a>(
    system: &'a System,
    s: &'a Solution,
    profile: Option<usize>,
) -> SolutionJson<'a> {
    let env = system.environment;
    let nodes: Vec<Value> = system
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let p = s.positions[i];
            let f = s.node_forces[i];
            let reaction = s.seabed_reactions.get(i).copied().flatten();
            json!({"id": n.id, "kind": kind_name(n.kind), "x": p[0], "y": p[1], "z": p[2],
                   "Fx": f[0], "Fy": f[1], "Fz": f[2],
                   "on_seabed": reaction.is_some(), "R": reaction.unwrap_or(0.0)})
        })
        .collect();
    let elements: Vec<ElementJson> = system
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let st = &s.elements[i];
            let x = &st.solution;
            let v = json!({
                "id": e.id, "anchor": system.nodes[e.anchor].id,
                "fairlead": system.nodes[e.fairlead].id,
                "l": st.l, "h": st.h, "L": st.L, "H": x.H, "V": x.V, "HA": x.HA, "VA": x.VA,
                "LB": x.LB, "T_fair": x.fairlead_tension(), "T_anch": x.anchor_tension(),
                "regime": x.regime.id(),
            });
            ElementJson {
                fields: v,
                profile: profile.map(|n| ProfileJson {
                    system,
                    solution: s,
                    index: i,
                    n,
                }),
            }
        })
        .collect();
    SolutionJson {
        fields: json!({
            "environment": {"depth": env.depth, "rho": env.rho, "g": env.g},
            "nodes": nodes,
            "solver": {"iterations": s.iterations, "residual": s.residual},
        }),
        elements,
    }
}

/// The JSON of a solution: written as it is made, so that the profile points (N per
/// element) cost no memory (a `serde_json::Value` of one point took about 2 kB).
#[derive(Serialize)]
struct SolutionJson<'a> {
    #[serde(flatten)]
    fields: Value,
    elements: Vec<ElementJson<'a>>,
}

#[derive(Serialize)]
struct ElementJson<'a> {
    #[serde(flatten)]
    fields: Value,
    #[serde(skip_serializing_if = "Option::is_none")]
    profile: Option<ProfileJson<'a>>,
}

/// An element's `profile`: its `n` points, each computed when it is written.
struct ProfileJson<'a> {
    system: &'a System,
    solution: &'a Solution,
    index: usize,
    n: usize,
}

impl Serialize for ProfileJson<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        #[allow(non_snake_case)]
        struct Point {
            s: f64,
            x: f64,
            y: f64,
            z: f64,
            T: f64,
        }
        let mut seq = serializer.serialize_seq(Some(self.n))?;
        for k in 0..self.n {
            let p = global_point(self.system, self.solution, self.index, self.n, k);
            seq.serialize_element(&Point {
                s: p[0],
                x: p[1],
                y: p[2],
                z: p[3],
                T: p[4],
            })?;
        }
        seq.end()
    }
}

fn print_tables(system: &System, s: &Solution, profile: Option<usize>) {
    let env = system.environment;
    outln!(
        "environment: depth {} m, rho {} kg/m^3, g {} m/s^2",
        env.depth,
        env.rho,
        env.g
    );
    outln!();
    outln!(
        "{:>4} {:>5} {:>5} {:>10} {:>10} {:>10} {:>13} {:>13} {:>13} {:>13} {:>9} {:>13} {:>13}  regime",
        "elem", "anch", "fair", "l [m]", "h [m]", "L [m]", "H [N]", "V [N]", "HA [N]", "VA [N]",
        "L_B [m]", "T_fair [N]", "T_anch [N]"
    );
    for (i, e) in system.elements.iter().enumerate() {
        let st = &s.elements[i];
        let x = &st.solution;
        outln!(
            "{:>4} {:>5} {:>5} {:>10.3} {:>10.3} {:>10.3} {:>13.1} {:>13.1} {:>13.1} {:>13.1} {:>9.3} {:>13.1} {:>13.1}  {}",
            e.id,
            system.nodes[e.anchor].id,
            system.nodes[e.fairlead].id,
            st.l,
            st.h,
            st.L,
            x.H,
            x.V,
            x.HA,
            x.VA,
            x.LB,
            x.fairlead_tension(),
            x.anchor_tension(),
            x.regime
        );
    }
    outln!();
    outln!(
        "{:>4} {:>8} {:>12} {:>12} {:>12} {:>14} {:>14} {:>14}",
        "node",
        "kind",
        "x [m]",
        "y [m]",
        "z [m]",
        "Fx [N]",
        "Fy [N]",
        "Fz [N]"
    );
    for (i, n) in system.nodes.iter().enumerate() {
        let p = s.positions[i];
        let f = s.node_forces[i];
        outln!(
            "{:>4} {:>8} {:>12.4} {:>12.4} {:>12.4} {:>14.1} {:>14.1} {:>14.1}",
            n.id,
            kind_name(n.kind),
            p[0],
            p[1],
            p[2],
            f[0],
            f[1],
            f[2]
        );
    }
    outln!("(node F: the external force on the node, paper Eq. 16 sign: a reaction at Fix and");
    outln!(" Vessel nodes; the load the lines put on a vessel node is -F)");
    for (i, n) in system.nodes.iter().enumerate() {
        if let Some(R) = s.seabed_reactions.get(i).copied().flatten() {
            outln!(
                "node {} rests on the seabed (z = {} m): seabed reaction R = {:.1} N upwards \
                 (frictionless contact)",
                n.id,
                -system.environment.depth,
                R
            );
        }
    }
    outln!();
    if s.iterations == 0 {
        outln!("solver: no outer loop needed (no Connect nodes, no iterated lengths)");
    } else {
        outln!(
            "solver: {} outer Newton iterations, largest node residual {:.2e} of the force scale {:.4e} N",
            s.iterations, s.residual, s.force_scale
        );
    }
    if let Some(n) = profile {
        for (i, e) in system.elements.iter().enumerate() {
            outln!();
            outln!("element {} profile:", e.id);
            outln!(
                "  {:>10} {:>12} {:>12} {:>12} {:>14}",
                "s [m]",
                "x [m]",
                "y [m]",
                "z [m]",
                "T [N]"
            );
            for k in 0..n {
                let p = global_point(system, s, i, n, k);
                outln!(
                    "  {:>10.3} {:>12.4} {:>12.4} {:>12.4} {:>14.1}",
                    p[0],
                    p[1],
                    p[2],
                    p[3],
                    p[4]
                );
            }
        }
    }
}
