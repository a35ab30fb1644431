//! `msqs solve DECK` and `msqs check DECK`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use msqs::body::{body_loads, place_bodies, references, CoupledStiffness};
use msqs::deck::{self, BodyId, NodeKind};
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::model::{EnvironmentSettings, System};
use msqs::profile::global_point;
use msqs::stiffness::NodeStiffness;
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
    pub depth: Option<f64>,
    /// Water density [kg/m^3] (default 1025).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub rho: Option<f64>,
    /// Gravity [m/s^2] (default 9.81; OpenFAST uses 9.80665).
    #[arg(long, value_name = "G", allow_hyphen_values = true)]
    pub g: Option<f64>,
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
    /// Move a body: `ID=x,y,z,roll,pitch,yaw` (repeatable, one per body; ID as in the deck's
    /// BODIES), or a bare `x,y,z,roll,pitch,yaw` for a deck with one body: x,y,z [m] and
    /// roll,pitch,yaw [deg], the body's displacement from the deck. A vessel point p (deck
    /// coordinates) goes to c + (x, y, z) + R (p - c), c the body's reference point (the origin
    /// without BODIES), R = Rz(yaw) Ry(pitch) Rx(roll): roll about x first, then pitch about
    /// y, then yaw about z, about fixed global axes.
    #[arg(
        long,
        value_name = "[ID=]x,y,z,roll,pitch,yaw",
        allow_hyphen_values = true
    )]
    pose: Vec<String>,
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
    /// Print the linearised stiffness at the solution: `body` (the default) the 6M x 6M coupled
    /// K_body of the M bodies (6x6 for one), `nodes` also the 3n x 3n K_nodes of the Vessel
    /// nodes. K = -dF/dq, F each body's mooring load, moments about its displaced reference
    /// point, rotations as small rotations about the global axes.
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
    let bodies: Vec<String> = system
        .bodies
        .iter()
        .map(|b| {
            let nodes: Vec<String> = b
                .nodes
                .iter()
                .map(|&k| system.nodes[k].id.to_string())
                .collect();
            format!("{} (nodes {})", b.id, nodes.join(" "))
        })
        .collect();
    outln!("bodies ({}): {}", bodies.len(), list(&bodies));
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

/// Each body's pose from the `--pose` arguments (zero for a body not named).
fn parse_poses(args: &[String], system: &System) -> Result<Vec<Pose>, String> {
    let bodies = &system.bodies;
    let mut poses = vec![Pose::default(); bodies.len()];
    let mut given: Vec<Option<&str>> = vec![None; bodies.len()];
    for arg in args {
        let (index, values) =
            match arg.split_once('=') {
                Some((id, values)) => {
                    let id = id.trim();
                    let found =
                        BodyId::parse(id).and_then(|id| bodies.iter().position(|b| b.id == id));
                    let Some(index) = found else {
                        let ids: Vec<String> = bodies.iter().map(|b| b.id.to_string()).collect();
                        return Err(format!(
                            "--pose {arg:?}: the deck has no body {id:?} (its bodies: {})",
                            if ids.is_empty() {
                                "none".to_string()
                            } else {
                                ids.join(", ")
                            }
                        ));
                    };
                    (index, values)
                }
                None if bodies.len() == 1 => (0, arg.as_str()),
                None if bodies.is_empty() => {
                    return Err(format!(
                        "--pose {arg:?}: the deck has no Vessel nodes to move"
                    ))
                }
                None => {
                    return Err(format!(
                    "--pose {arg:?}: the deck has {} bodies; say which one: --pose ID=x,y,z,roll,\
                     pitch,yaw (ids: {})",
                    bodies.len(),
                    bodies.iter().map(|b| b.id.to_string()).collect::<Vec<_>>().join(", ")
                ))
                }
            };
        if let Some(earlier) = given[index].replace(arg) {
            return Err(format!(
                "--pose: body {} is moved twice ({earlier:?} and {arg:?})",
                bodies[index].id
            ));
        }
        poses[index] = parse_pose(values)?;
    }
    Ok(poses)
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
    let mut system = load(&args.deck, &args.environment)?;
    let poses = parse_poses(&args.pose, &system)?;
    if let Some(t) = args.tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(format!("--tolerance must be in (0, 1), got {t}"));
        }
        system.settings.tolerance = t;
    }
    if let Some(n) = args.max_iterations {
        system.settings.max_iterations = n.max(1);
    }
    let references = references(&system, &poses);
    let mut equilibrium = Equilibrium::new(system);
    place_bodies(&mut equilibrium, &poses).map_err(|e| e.to_string())?;
    let solution = match equilibrium.solve() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("msqs: {}: {e}", args.deck.display());
            return Ok(ExitCode::from(1));
        }
    };
    let loads = body_loads(&solution, equilibrium.system(), &references);
    let stiffness = match stiffness(args, &mut equilibrium, &references)? {
        Ok(k) => k,
        Err(code) => return Ok(code),
    };
    let system = equilibrium.system();
    if let Some((path, format)) = plot {
        write_plot(path, format, system, &solution, &args.deck)?;
    }
    let results = Results {
        system,
        solution: &solution,
        references: &references,
        loads: &loads,
        stiffness: stiffness.as_ref(),
    };
    if args.json {
        results.print_json(args.profile);
    } else {
        print_tables(system, &solution, args.profile);
        print_loads(system, &references, &loads);
        if let Some(k) = &stiffness {
            print_stiffness(system, k);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The stiffness `--stiffness` asks for at the solution: the coupled body stiffness, and
/// K_nodes for `nodes`. The inner Err is the exit code after a failed linearisation (said on
/// stderr).
fn stiffness(
    args: &SolveArgs,
    equilibrium: &mut Equilibrium,
    references: &[[f64; 3]],
) -> Result<Result<Option<Stiffness>, ExitCode>, String> {
    let Some(which) = &args.stiffness else {
        return Ok(Ok(None));
    };
    if equilibrium.system().bodies.is_empty() {
        return Err(format!(
            "{}: --stiffness needs Vessel nodes; this deck has none",
            args.deck.display()
        ));
    }
    let failed = |e: msqs::equilibrium::SolveError| {
        eprintln!("msqs: {}: stiffness: {e}", args.deck.display());
        ExitCode::from(1)
    };
    let body = match equilibrium
        .linearise()
        .and_then(|l| l.coupled_stiffness(references))
    {
        Ok(k) => k,
        Err(e) => return Ok(Err(failed(e))),
    };
    let nodes = if which == "nodes" {
        match equilibrium.linearise().and_then(|l| l.node_stiffness()) {
            Ok(k) => Some(k),
            Err(e) => return Ok(Err(failed(e))),
        }
    } else {
        None
    };
    Ok(Ok(Some(Stiffness { body, nodes })))
}

/// `--plot FILE`: the profile plot as SVG or PNG.
fn write_plot(
    path: &Path,
    format: PlotFormat,
    system: &System,
    solution: &Solution,
    deck: &Path,
) -> Result<(), String> {
    let svg = super::plot::svg(system, solution, &deck.display().to_string());
    let bytes = match format {
        PlotFormat::Svg => svg.into_bytes(),
        #[cfg(feature = "png")]
        PlotFormat::Png => super::png::png(&svg).map_err(|e| format!("--plot: {e}"))?,
    };
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    eprintln!("msqs: wrote the profile plot to {}", path.display());
    Ok(())
}

/// What `msqs solve` prints.
struct Results<'a> {
    system: &'a System,
    solution: &'a Solution,
    references: &'a [[f64; 3]],
    loads: &'a [[f64; 6]],
    stiffness: Option<&'a Stiffness>,
}

impl Results<'_> {
    /// `--json`: the solution, each body's reference point and load, and the stiffness.
    fn print_json(&self, profile: Option<usize>) {
        let system = self.system;
        let mut out = solution_json(system, self.solution, profile);
        out.fields["bodies"] = json!(system
            .bodies
            .iter()
            .zip(self.references)
            .zip(self.loads)
            .map(|((b, r), load)| json!({"id": body_id_json(&b.id), "reference": r, "load": load}))
            .collect::<Vec<_>>());
        if let [load] = self.loads {
            out.fields["body_load"] = json!(load);
        }
        if let Some(k) = self.stiffness {
            let mut block = json!({
                "body": k.body.dense(),
                "body_ids": system.bodies.iter().map(|b| body_id_json(&b.id)).collect::<Vec<_>>(),
            });
            if let Some(nodes) = &k.nodes {
                block["nodes"] = json!(nodes.matrix);
                block["node_ids"] = json!(nodes
                    .nodes
                    .iter()
                    .map(|&i| system.nodes[i].id)
                    .collect::<Vec<_>>());
            }
            out.fields["stiffness"] = block;
        }
        super::output::json(&out);
    }
}

/// The stiffness at a solution, for printing.
struct Stiffness {
    body: CoupledStiffness,
    nodes: Option<NodeStiffness>,
}

/// JSON of a body id: a number as a number, a name as a string.
fn body_id_json(id: &BodyId) -> Value {
    match id {
        BodyId::Number(n) => json!(n),
        BodyId::Name(s) => json!(s),
    }
}

/// Each body's mooring load (text output).
fn print_loads(system: &System, references: &[[f64; 3]], loads: &[[f64; 6]]) {
    if system.bodies.is_empty() {
        return;
    }
    outln!();
    outln!("mooring load on each body, moments about its displaced reference point [N, N m]:");
    outln!(
        "  {:>6} {:>10} {:>10} {:>10} {:>13} {:>13} {:>13} {:>13} {:>13} {:>13}",
        "body",
        "ref x",
        "ref y",
        "ref z",
        "Fx",
        "Fy",
        "Fz",
        "Mx",
        "My",
        "Mz"
    );
    for ((b, r), l) in system.bodies.iter().zip(references).zip(loads) {
        outln!(
            "  {:>6} {:>10.3} {:>10.3} {:>10.3} {:>13.1} {:>13.1} {:>13.1} {:>13.1} {:>13.1} \
             {:>13.1}",
            b.id.to_string(),
            r[0],
            r[1],
            r[2],
            l[0],
            l[1],
            l[2],
            l[3],
            l[4],
            l[5]
        );
    }
}

fn print_stiffness(system: &System, k: &Stiffness) {
    let names = ["x", "y", "z", "roll", "pitch", "yaw"];
    outln!();
    outln!(
        "K_body = -d(load)/d(x, y, z, small rotations about the global x, y, z axes at the \
         pose) [N/m, N/rad, N m/m, N m/rad]{}:",
        if system.bodies.len() > 1 {
            ", the non-zero 6x6 blocks (rows: the load of the first body, columns: the pose \
             of the second)"
        } else {
            ""
        }
    );
    let bodies = &system.bodies;
    for (i, cols) in k.body.coupled.iter().enumerate() {
        for (&j, block) in cols.iter().zip(&k.body.blocks[i]) {
            if bodies.len() > 1 {
                outln!("  block body {} / body {}:", bodies[i].id, bodies[j].id);
            }
            out!("  {:>6}", "");
            for n in names {
                out!(" {n:>13}");
            }
            outln!();
            for (r, name) in names.iter().enumerate() {
                out!("  {name:>6}");
                for c in 0..6 {
                    out!(" {:>13.5e}", block[(r, c)]);
                }
                outln!();
            }
        }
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
    print_elements(system, s);
    outln!();
    print_nodes(system, s);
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
        print_profiles(system, s, n);
    }
}

/// The element table: spans, length, end forces, lay length, tensions, regime.
fn print_elements(system: &System, s: &Solution) {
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
}

/// The node table (positions and external forces) and the nodes resting on the seabed.
#[allow(non_snake_case)] // R: the seabed reaction
fn print_nodes(system: &System, s: &Solution) {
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
}

/// `n` points of every element's profile in global coordinates.
fn print_profiles(system: &System, s: &Solution, n: usize) {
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
