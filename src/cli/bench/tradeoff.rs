//! Run time against error: each scene solved cold and warm at solver tolerances 1e-4 ...
//! 1e-12 (and at the defaults), the error measured against a reference solved at 1e-14 (and,
//! for the chains, against the exact single catenary).

use msqs::catenary::LineProperties;
use msqs::element::{self, ElementOptions};
use msqs::equilibrium::{Equilibrium, Solution};
use msqs::model::SolverSettings;

use super::scenes::Scene;
use super::timing::{time, Budget, Timing};

/// Move of a warm step [m], in +x, alternating out and back.
pub const WARM_MOVE: f64 = 0.1;

/// Tolerance of the reference solve (outer and element; the solvers stop at their rounding
/// floors if that is tighter than they can reach).
pub const REFERENCE_TOLERANCE: f64 = 1e-14;

/// A solver setting of the sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Outer: node force residual relative to the force scale [-].
    pub outer: f64,
    /// Element: Newton correction relative to the forces [-].
    pub element: f64,
}

impl Tolerance {
    /// Both tolerances `t`.
    pub fn both(t: f64) -> Tolerance {
        Tolerance {
            outer: t,
            element: t,
        }
    }

    /// msqs's defaults (outer 1e-10, element 1e-9).
    pub fn default_settings() -> Tolerance {
        Tolerance {
            outer: SolverSettings::default().tolerance,
            element: ElementOptions::default().tolerance,
        }
    }

    pub fn is_default(&self) -> bool {
        *self == Tolerance::default_settings()
    }

    pub fn label(&self) -> String {
        if self.is_default() {
            format!("default ({:.0e} / {:.0e})", self.outer, self.element)
        } else if self.outer == self.element {
            format!("{:.0e}", self.outer)
        } else {
            format!("{:.0e} / {:.0e}", self.outer, self.element)
        }
    }
}

/// The sweep: 1e-4 ... 1e-12 (both tolerances), then the defaults.
pub fn tolerances(quick: bool) -> Vec<Tolerance> {
    let exponents: &[i32] = if quick {
        &[-4, -8, -12]
    } else {
        &[-4, -5, -6, -7, -8, -9, -10, -11, -12]
    };
    let mut out: Vec<Tolerance> = exponents
        .iter()
        .map(|&e| Tolerance::both(10f64.powi(e)))
        .collect();
    out.push(Tolerance::default_settings());
    out
}

/// One scene at one tolerance.
#[derive(Debug, Clone)]
pub struct Point {
    pub tolerance: Tolerance,
    pub cold: Timing,
    pub warm: Timing,
    /// Error of the cold solve against the reference (see [`error`]) [-].
    pub cold_error: f64,
    /// Largest error of warm steps (out and back) against the references [-].
    pub warm_error: f64,
    /// Chains: largest error of the end forces against the single catenary [-].
    pub analytic_error: Option<f64>,
    pub cold_iterations: usize,
    /// Outer iterations of the warm steps out and back.
    pub warm_iterations: (usize, usize),
}

/// One scene's sweep.
pub struct SceneResult {
    pub name: String,
    pub nodes: usize,
    pub elements: usize,
    pub unknowns: usize,
    /// Chains: the reference's own error against the single catenary [-].
    pub reference_analytic_error: Option<f64>,
    pub points: Vec<Point>,
}

fn equilibrium(scene: &Scene, tol: Tolerance) -> Equilibrium {
    let mut system = scene.system.clone();
    system.settings.tolerance = tol.outer;
    let mut eq = Equilibrium::new(system);
    eq.set_element_options(ElementOptions {
        tolerance: tol.element,
        ..ElementOptions::default()
    });
    eq
}

/// The movers' base positions.
fn base_positions(scene: &Scene, eq: &Equilibrium) -> Vec<[f64; 3]> {
    scene.movers.iter().map(|&i| eq.positions()[i]).collect()
}

fn place(scene: &Scene, eq: &mut Equilibrium, base: &[[f64; 3]], dx: f64) -> Result<(), String> {
    for (&i, b) in scene.movers.iter().zip(base) {
        eq.set_position(i, [b[0] + dx, b[1], b[2]])
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The error of `s` against `reference`: the largest difference of any element end force,
/// relative to the reference's largest tension, or of any node position or unstretched
/// length, relative to `length_scale` [-].
pub fn error(s: &Solution, reference: &Solution, length_scale: f64) -> f64 {
    let scale_force = reference
        .elements
        .iter()
        .map(|e| {
            e.solution
                .fairlead_tension()
                .max(e.solution.anchor_tension())
        })
        .fold(f64::MIN_POSITIVE, f64::max);
    let scale_length = length_scale.max(f64::MIN_POSITIVE);
    let mut worst: f64 = 0.0;
    for (a, b) in s.elements.iter().zip(&reference.elements) {
        for (x, y) in [
            (a.fairlead_force(), b.fairlead_force()),
            (a.anchor_force(), b.anchor_force()),
        ] {
            for k in 0..3 {
                worst = worst.max((x[k] - y[k]).abs() / scale_force);
            }
        }
        worst = worst.max((a.L - b.L).abs() / scale_length);
    }
    for (p, q) in s.positions.iter().zip(&reference.positions) {
        for k in 0..3 {
            worst = worst.max((p[k] - q[k]).abs() / scale_length);
        }
    }
    if worst.is_nan() {
        f64::INFINITY
    } else {
        worst
    }
}

/// A chain's end forces against the single elastic catenary between its end nodes, relative
/// to the single line's fairlead tension [-].
fn analytic_error(scene: &Scene, s: &Solution) -> Result<Option<f64>, String> {
    let Some(chain) = &scene.chain else {
        return Ok(None);
    };
    let system = &scene.system;
    let (first, last) = (&system.elements[chain.first], &system.elements[chain.last]);
    let (ra, rf) = (s.positions[first.anchor], s.positions[last.fairlead]);
    let l = (rf[0] - ra[0]).hypot(rf[1] - ra[1]);
    let h = rf[2] - ra[2];
    let props = LineProperties {
        L: chain.L,
        ..first.properties
    };
    let exact = element::solve(
        l,
        h,
        &props,
        None,
        &ElementOptions {
            tolerance: REFERENCE_TOLERANCE,
            ..ElementOptions::default()
        },
    )
    .map_err(|e| format!("{}: the single catenary: {e}", scene.name))?;
    let (top, bottom) = (
        &s.elements[chain.last].solution,
        &s.elements[chain.first].solution,
    );
    let scale = exact.fairlead_tension();
    let worst = [
        top.H - exact.H,
        top.V - exact.V,
        bottom.HA - exact.HA,
        bottom.VA - exact.VA,
    ]
    .iter()
    .fold(0.0f64, |m, d| m.max(d.abs() / scale));
    Ok(Some(worst))
}

/// The length positions are measured against: the water depth or the longest element,
/// whichever is larger [m].
pub fn length_scale(scene: &Scene) -> f64 {
    scene
        .system
        .elements
        .iter()
        .map(|e| e.properties.L)
        .fold(scene.system.environment.depth, f64::max)
}

/// The reference solutions at the base and the moved positions.
fn references(scene: &Scene) -> Result<(Solution, Solution), String> {
    let mut eq = equilibrium(scene, Tolerance::both(REFERENCE_TOLERANCE));
    let what = |e: msqs::equilibrium::SolveError| format!("{}: reference solve: {e}", scene.name);
    let base_solution = eq.solve().map_err(what)?;
    let base = base_positions(scene, &eq);
    // The moved reference is solved cold too, so that it does not inherit the base's path.
    let mut moved = equilibrium(scene, Tolerance::both(REFERENCE_TOLERANCE));
    place(scene, &mut moved, &base, WARM_MOVE)?;
    let moved_solution = moved.solve().map_err(what)?;
    Ok((base_solution, moved_solution))
}

/// Sweeps one scene over `tolerances`.
pub fn sweep(
    scene: &Scene,
    tolerances: &[Tolerance],
    budget: Budget,
) -> Result<SceneResult, String> {
    let (reference_base, reference_moved) = references(scene)?;
    let reference_analytic_error = analytic_error(scene, &reference_base)?;
    let mut points = Vec::new();
    for &tol in tolerances {
        let fail = |what: &str, e: String| {
            format!("{} at tolerance {}: {what}: {e}", scene.name, tol.label())
        };
        // Cold: from the deck's guesses, on one Equilibrium whose initial state is restored
        // before every solve (Equilibrium::new, ordering and allocation, is not timed).
        let mut eq = equilibrium(scene, tol);
        let initial = eq.warm_state();
        let cold_solution = eq.solve().map_err(|e| fail("cold solve", e.to_string()))?;
        let scale = length_scale(scene);
        let cold_error = error(&cold_solution, &reference_base, scale);
        let cold = time(budget, || {
            eq.restore(initial.clone());
            eq.solve()
                .map(|_| ())
                .map_err(|e| fail("cold solve", e.to_string()))
        })?;
        // Warm: steps of WARM_MOVE out and back from the converged base state.
        let mut eq = equilibrium(scene, tol);
        eq.solve().map_err(|e| fail("cold solve", e.to_string()))?;
        let base = base_positions(scene, &eq);
        let mut out = true;
        let step = |eq: &mut Equilibrium, out: &mut bool| -> Result<Solution, String> {
            place(scene, eq, &base, if *out { WARM_MOVE } else { 0.0 })?;
            *out = !*out;
            eq.solve().map_err(|e| fail("warm step", e.to_string()))
        };
        let warm = time(budget, || step(&mut eq, &mut out).map(|_| ()))?;
        // Two more steps, out and back, for the errors and iterations.
        if !out {
            step(&mut eq, &mut out)?;
        }
        let s_out = step(&mut eq, &mut out)?;
        let s_back = step(&mut eq, &mut out)?;
        let warm_error =
            error(&s_out, &reference_moved, scale).max(error(&s_back, &reference_base, scale));
        let analytic = match (
            analytic_error(scene, &cold_solution)?,
            analytic_error(scene, &s_out)?,
        ) {
            (Some(a), Some(b)) => Some(a.max(b)),
            _ => None,
        };
        points.push(Point {
            tolerance: tol,
            cold,
            warm,
            cold_error,
            warm_error,
            analytic_error: analytic,
            cold_iterations: cold_solution.iterations,
            warm_iterations: (s_out.iterations, s_back.iterations),
        });
    }
    Ok(SceneResult {
        name: scene.name.clone(),
        nodes: scene.system.nodes.len(),
        elements: scene.system.elements.len(),
        unknowns: scene.system.unknowns.len(),
        reference_analytic_error,
        points,
    })
}
