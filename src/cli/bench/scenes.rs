//! The benchmark's scenes: the paper's Figs. 4, 5 and 8, OpenFAST's OC3 and OC4 decks (the
//! copies in tests/data/decks, compiled in), a 12-line spread with clump weights and buoys, and
//! chains of N segments whose exact answer is the single elastic catenary.

use msqs::deck;
use msqs::model::{EnvironmentSettings, System};
use msqs::tools::scenes::{chain_deck, spread12_deck};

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
#[allow(non_snake_case)] // L: the paper's unstretched length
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
