//! The stress generator: seeded random mooring scenes in families (slack, suspended, taut,
//! near-taut, vertical, near-vertical, buoyant, friction, 3-line spreads under vessel offsets,
//! spreads with clump weights or buoys, farms), each solved by
//! [`Equilibrium`](crate::equilibrium::Equilibrium) and then checked
//! independently of the solver: every element's spans recomputed from its returned (H, V) by
//! the catenary equations (or the closed forms of the vertical and slack regimes) against the
//! node positions, every node's force balance recomputed from the element end forces, node
//! weights and given forces, no node below the seabed, every number finite. Connect nodes have
//! node-seabed contact: for a node reported resting on the seabed the check asks z = -depth,
//! R >= 0 and its vertical balance with R (frictionless), and checks each line that starts at
//! it with its anchor on the seabed. A scene is rejected only with independent evidence that
//! the model has no equilibrium ([`no_equilibrium`]).
//!
//! A scene is fully determined by (seed, index): [`generate`] rebuilds it.
//!
//! The modules: `rng` draws the numbers, `scene` and `builder` make the scenes, `check` checks
//! a solution, `scan` looks for independent evidence that a model has no equilibrium, `run`
//! solves scenes and sums the results up per family.

mod builder;
mod check;
mod rng;
mod run;
mod scan;
mod scene;

pub use check::{check, Check};
pub use rng::Rng;
pub use run::{run_scene, summarise, FamilySummary, Outcome, SceneResult};
pub use scan::{no_equilibrium, vertical_support_scan, ScanError, Support};
pub use scene::{generate, Family, Scene, FARM_INDEX_BASE};

use scene::CYCLE;

/// Span residual (relative to the element's unstretched length) above which a scene fails [-].
pub const SPAN_TOLERANCE: f64 = 1e-9;
/// Force residual (relative to the scene's force scale) above which a scene fails [-].
pub const FORCE_TOLERANCE: f64 = 1e-9;
/// How far (relative to the depth) a node may be below the seabed, or a resting node off it,
/// before a scene fails [-].
pub const SEABED_TOLERANCE: f64 = 1e-9;

/// Generates, solves and checks scenes 0..count of the run with `seed`.
/// With them, `count.div_ceil(12)` farm scenes (one family's share), indices from
/// [`FARM_INDEX_BASE`].
pub fn run(seed: u64, count: usize) -> Vec<SceneResult> {
    scene_indices(count)
        .map(|i| run_scene(&generate(seed, i)))
        .collect()
}

/// The scene indices of a run of `count`: 0..count, then the farms.
pub fn scene_indices(count: usize) -> impl Iterator<Item = usize> {
    (0..count).chain(FARM_INDEX_BASE..FARM_INDEX_BASE + count.div_ceil(CYCLE))
}
