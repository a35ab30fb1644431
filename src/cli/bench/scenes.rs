//! The benchmark's scenes: the paper's Figs. 4, 5 and 8, OpenFAST's OC3 and OC4 decks (the
//! copies in tests/data/decks, compiled in), a 12-line spread with clump weights and buoys, and
//! chains of N segments whose exact answer is the single elastic catenary.
#![allow(non_snake_case)]

use msqs::deck;
use msqs::model::{EnvironmentSettings, System};

/// One system to time, with the nodes a warm step moves.
pub struct Scene {
    pub name: String,
    pub system: System,
    /// Nodes moved for the warm steps (the Vessel nodes, or the fairlead Fix node).
    pub movers: Vec<usize>,
    /// For a chain: the element index of its first and last segment and the unstretched
    /// length of the whole line [m], whose single-element solution is the exact answer.
    pub chain: Option<Chain>,
}

/// A chain of segments from an anchor to a fairlead, equal to one catenary of length `L`.
pub struct Chain {
    pub first: usize,
    pub last: usize,
    pub L: f64,
}

const FIG4: &str = include_str!("../../../tests/data/decks/fig4.map");
const FIG5: &str = include_str!("../../../tests/data/decks/fig5.map");
const FIG8: &str = include_str!("../../../tests/data/decks/fig8.map");
const OC3: &str = include_str!("../../../tests/data/decks/OC3Hywind_MAP.dat");
const OC4: &str = include_str!("../../../tests/data/decks/OC4Semi_MAP.dat");

fn system_from(name: &str, text: &str, env: EnvironmentSettings) -> Result<System, String> {
    let parsed = deck::parse(text).map_err(|e| format!("{name}: {e}"))?;
    System::from_deck(&parsed.deck, &env, &mut Vec::new()).map_err(|e| format!("{name}: {e}"))
}

/// OpenFAST's environment for its decks: depth from the glue code, rho 1025, g 9.80665.
fn openfast(depth: f64) -> EnvironmentSettings {
    EnvironmentSettings {
        depth: Some(depth),
        rho: Some(1025.0),
        g: Some(9.80665),
    }
}

/// A paper-format chain of `n` steel segments (Fig. 5's line type) of 500/n m each, from an
/// anchor Fix node at (325, 0, -350) to a fairlead Fix node at the origin, through n - 1
/// Connect nodes whose `#` guesses lie on the straight chord. The line is fully suspended, so
/// the chain is exactly one elastic catenary of 500 m (the Connect nodes carry nothing).
pub fn chain_deck(n: usize) -> String {
    let (anchor, fairlead) = ([325.0, 0.0, -350.0], [0.0, 0.0, 0.0]);
    let mut nodes = format!(
        "1 fix {} {} {} 0 0 # # #\n",
        anchor[0], anchor[1], anchor[2]
    );
    for k in 1..n {
        let t = k as f64 / n as f64;
        let p: Vec<f64> = (0..3)
            .map(|i| anchor[i] + t * (fairlead[i] - anchor[i]))
            .collect();
        nodes.push_str(&format!(
            "{} connect #{} #{} #{} 0 0 0 0 0\n",
            k + 1,
            p[0],
            p[1],
            p[2]
        ));
    }
    nodes.push_str(&format!(
        "{} fix {} {} {} 0 0 # # #\n",
        n + 1,
        fairlead[0],
        fairlead[1],
        fairlead[2]
    ));
    let mut lines = String::new();
    for k in 1..=n {
        lines.push_str(&format!(
            "{k} steel {} {k} {} plot\n",
            500.0 / n as f64,
            k + 1
        ));
    }
    paper_deck("steel 0.25 7000 200E9 1.0\n", &nodes, &lines)
}

fn paper_deck(dictionary: &str, nodes: &str, lines: &str) -> String {
    format!(
        "----- LINE DICTIONARY -----\n\
         LineType Diam RhoInAir E CB\n\
         (-) (m) (kg/m^3) (N/m^2) (-)\n\
         {dictionary}\
         ----- NODE PROPERTIES -----\n\
         Node Type X Y Z M B FX FY FZ\n\
         (-) (-) (m) (m) (m) (kg) (m^3) (N) (N) (N)\n\
         {nodes}\
         ----- LINE PROPERTIES -----\n\
         Element LineType UnstrLen NodeAnch NodeFair Flags\n\
         (-) (-) (m) (-) (-) (-)\n\
         {lines}"
    )
}

/// A 12-line spread in 200 m of water (paper format): lines every 30 degrees from anchors at a
/// 600 m radius to vessel fairleads at a 20 m radius, 10 m below the surface. Each line is
/// chain (anchor to a 3 t clump weight, 300 m), wire (clump to a 15 m^3 buoy, 200 m) and
/// polyester (buoy to fairlead, 150 m): 24 Connect nodes, 72 outer unknowns.
pub fn spread12_deck() -> String {
    let (depth, anchor_r, fair_r, draft) = (200.0, 600.0, 20.0, 10.0);
    let mut nodes = String::new();
    let mut lines = String::new();
    for k in 0..12 {
        let a = (k as f64 * 30.0).to_radians();
        let (c, s) = (a.cos(), a.sin());
        let id = 4 * k + 1;
        let at = |r: f64| (r * c, r * s);
        let (ax, ay) = at(anchor_r);
        let (cx, cy) = at(330.0);
        let (bx, by) = at(170.0);
        let (fx, fy) = at(fair_r);
        nodes.push_str(&format!("{id} fix {ax} {ay} -{depth} 0 0 # # #\n"));
        nodes.push_str(&format!(
            "{} connect #{cx} #{cy} #-150 3000 0 0 0 0\n",
            id + 1
        ));
        nodes.push_str(&format!("{} connect #{bx} #{by} #-60 0 15 0 0 0\n", id + 2));
        nodes.push_str(&format!("{} vessel {fx} {fy} -{draft} 0 0 # # #\n", id + 3));
        let e = 3 * k + 1;
        lines.push_str(&format!("{e} chain 300 {id} {} plot\n", id + 1));
        lines.push_str(&format!("{} wire 200 {} {} plot\n", e + 1, id + 1, id + 2));
        lines.push_str(&format!("{} poly 150 {} {} plot\n", e + 2, id + 2, id + 3));
    }
    paper_deck(
        "chain 0.12 7800 80E9 1.0\nwire 0.08 7800 60E9 0.5\npoly 0.15 1350 5E9 0.5\n",
        &nodes,
        &lines,
    )
}

fn scene(name: &str, system: System, chain: Option<Chain>) -> Scene {
    let mut movers = system.vessel_nodes();
    if movers.is_empty() {
        // The fairlead Fix node: the node the last element ends at.
        if let Some(last) = system.elements.last() {
            movers.push(last.fairlead);
        }
    }
    Scene {
        name: name.to_string(),
        system,
        movers,
        chain,
    }
}

/// Every scene; `quick` keeps the small ones (Figs. 4 and 8, OC3, chain N = 10).
pub fn scenes(quick: bool) -> Result<Vec<Scene>, String> {
    let paper = EnvironmentSettings::default();
    let mut out = vec![
        scene(
            "OC3 Hywind",
            system_from("OC3", OC3, openfast(320.0))?,
            None,
        ),
        scene("Fig. 4", system_from("fig4", FIG4, paper)?, None),
        scene("Fig. 8", system_from("fig8", FIG8, paper)?, None),
    ];
    if !quick {
        out.insert(
            1,
            scene("OC4 semi", system_from("OC4", OC4, openfast(200.0))?, None),
        );
        out.insert(3, scene("Fig. 5", system_from("fig5", FIG5, paper)?, None));
        out.push(scene(
            "12-line spread, clumps + buoys",
            system_from("spread12", &spread12_deck(), paper)?,
            None,
        ));
    }
    let chains: &[usize] = if quick { &[10] } else { &[10, 100, 1000] };
    for &n in chains {
        let system = system_from(&format!("chain {n}"), &chain_deck(n), paper)?;
        let chain = Chain {
            first: 0,
            last: n - 1,
            L: 500.0,
        };
        out.push(scene(&format!("chain N = {n}"), system, Some(chain)));
    }
    Ok(out)
}
