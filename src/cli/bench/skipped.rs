//! What is skipped, measured: one co-simulation step of the FMU instance (the safe Rust state
//! machine behind the C exports, in process: fmi2SetReal of every Vessel node position,
//! fmi2DoStep, fmi2GetReal of the loads), with and without reading the stiffness, with
//! unchanged inputs, and with the predictor switched off.

use std::path::{Path, PathBuf};

use msqs::fmi::instance::{build_system, Instance, Status};
use msqs::fmi::variables::{self, Binding, BuildOptions, InputMode};

use super::timing::{time, Budget, Timing};
use super::tradeoff::WARM_MOVE;

/// One deck to step.
pub struct StepScene {
    pub name: &'static str,
    pub deck_file: &'static str,
    pub deck_text: &'static str,
    pub depth: Option<f64>,
    pub rho: Option<f64>,
    pub g: Option<f64>,
}

/// The two scenes of this measurement: OC3 (no outer unknowns) and Fig. 8 (9 of them).
pub fn step_scenes() -> Vec<StepScene> {
    vec![
        StepScene {
            name: "OC3 Hywind",
            deck_file: "OC3Hywind_MAP.dat",
            deck_text: include_str!("../../../tests/data/decks/OC3Hywind_MAP.dat"),
            depth: Some(320.0),
            rho: Some(1025.0),
            g: Some(9.80665),
        },
        StepScene {
            name: "Fig. 8",
            deck_file: "fig8.map",
            deck_text: include_str!("../../../tests/data/decks/fig8.map"),
            depth: None,
            rho: None,
            g: None,
        },
    ]
}

/// The kinds of step measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// Inputs moved, loads read.
    Loads,
    /// Inputs moved, loads and every stiffness entry read.
    LoadsAndStiffness,
    /// The same inputs set again, loads read (no re-solve).
    Unchanged,
    /// Inputs moved, loads read, the predictor off.
    NoPredictor,
}

impl StepKind {
    pub const ALL: [StepKind; 4] = [
        StepKind::Loads,
        StepKind::LoadsAndStiffness,
        StepKind::Unchanged,
        StepKind::NoPredictor,
    ];

    pub fn describe(self) -> &'static str {
        match self {
            StepKind::Loads => "moved, loads read (the normal step)",
            StepKind::LoadsAndStiffness => "moved, loads and every K entry read",
            StepKind::Unchanged => "inputs unchanged, loads read",
            StepKind::NoPredictor => "moved, loads read, predictor off",
        }
    }
}

/// The step costs of one scene.
pub struct StepResult {
    pub name: &'static str,
    pub unknowns: usize,
    pub stiffness_entries: usize,
    pub timings: Vec<(StepKind, Timing)>,
}

/// A directory with the FMU's resources (build.txt and the deck), removed on drop.
pub struct Resources(PathBuf);

impl Resources {
    /// Writes `deck_text` as `deck_file` and build.txt for `options`.
    pub fn new(
        deck_file: &str,
        deck_text: &str,
        options: &BuildOptions,
    ) -> Result<Resources, String> {
        let dir =
            std::env::temp_dir().join(format!("msqs-bench-{}-{}", std::process::id(), deck_file));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let write = |name: &str, text: &str| {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
        };
        write(variables::BUILD_OPTIONS_FILE, &options.to_text())?;
        write(deck_file, deck_text)?;
        Ok(Resources(dir))
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Resources {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

pub fn check(what: &str, r: Result<Status, msqs::fmi::instance::Failure>) -> Result<(), String> {
    match r {
        Ok(Status::Ok) | Ok(Status::Warning) => Ok(()),
        Ok(status) => Err(format!("{what}: {status:?}")),
        Err(f) => Err(format!("{what}: {:?}: {}", f.status, f.message)),
    }
}

/// Measures every [`StepKind`] for `scene`.
pub fn measure(scene: &StepScene, budget: Budget) -> Result<StepResult, String> {
    let options = BuildOptions {
        input_mode: InputMode::Nodes,
        depth: scene.depth,
        rho: scene.rho,
        g: scene.g,
        deck_file: scene.deck_file.to_string(),
        library: String::new(),
    };
    let parsed = msqs::deck::parse(scene.deck_text).map_err(|e| format!("{}: {e}", scene.name))?;
    let system = build_system(&parsed.deck, &options)?;
    let table = variables::variables(&system, &options);
    let guid = variables::guid(scene.deck_text, &options, &table);
    let resources = Resources::new(scene.deck_file, scene.deck_text, &options)?;
    let of = |f: &dyn Fn(&Binding) -> bool| -> Vec<(u32, Binding, Option<f64>)> {
        table
            .iter()
            .filter(|v| f(&v.binding))
            .map(|v| (v.value_reference, v.binding, v.start))
            .collect()
    };
    let inputs = of(&|b| matches!(b, Binding::VesselPosition { .. }));
    let loads: Vec<u32> = of(&|b| matches!(b, Binding::VesselLoad { .. }))
        .iter()
        .map(|v| v.0)
        .collect();
    let stiffness: Vec<u32> = of(&|b| matches!(b, Binding::Stiffness { .. }))
        .iter()
        .map(|v| v.0)
        .collect();
    let input_vrs: Vec<u32> = inputs.iter().map(|v| v.0).collect();
    let base: Vec<f64> = inputs.iter().map(|v| v.2.unwrap_or(0.0)).collect();
    let moved: Vec<f64> = inputs
        .iter()
        .map(|(_, b, start)| {
            let x = start.unwrap_or(0.0);
            match b {
                Binding::VesselPosition { axis: 0, .. } => x + WARM_MOVE,
                _ => x,
            }
        })
        .collect();
    let mut timings = Vec::new();
    for kind in StepKind::ALL {
        let logger = Box::new(|_: Status, _: &str, _: &str| {});
        let mut instance = Instance::instantiate("bench", &guid, resources.path(), logger, false)?;
        check("setup", instance.setup_experiment(0.0))?;
        check("init", instance.enter_initialization_mode())?;
        check("init", instance.exit_initialization_mode())?;
        instance.set_predictor(kind != StepKind::NoPredictor);
        let mut out_loads = vec![0.0; loads.len()];
        let mut out_k = vec![0.0; stiffness.len()];
        let (mut t, dt, mut out) = (0.0, 0.01, true);
        let timing = time(budget, || {
            let values = if kind == StepKind::Unchanged || !out {
                &base
            } else {
                &moved
            };
            out = !out;
            check("fmi2SetReal", instance.set_real(&input_vrs, values))?;
            check("fmi2DoStep", instance.do_step(t, dt))?;
            t += dt;
            check("fmi2GetReal", instance.get_real(&loads, &mut out_loads))?;
            if kind == StepKind::LoadsAndStiffness {
                check("fmi2GetReal", instance.get_real(&stiffness, &mut out_k))?;
            }
            std::hint::black_box((&out_loads, &out_k));
            Ok(())
        })?;
        timings.push((kind, timing));
    }
    Ok(StepResult {
        name: scene.name,
        unknowns: system.unknowns.len(),
        stiffness_entries: stiffness.len(),
        timings,
    })
}
