//! fmi2GetDirectionalDerivative: d(unknowns)/d(knowns) . dv for every continuous output.
//!
//! With respect to the inputs the derivatives are analytic, by implicit differentiation of the
//! converged equations (`stiffness.rs`, `body.rs`): the vessel loads are -K_nodes dx, body i's
//! load -sum_j K_ij (dt_j, dphi_j) over the bodies j coupled to it (the coupled body stiffness's
//! non-zero blocks; dphi_j the small global rotation of body j's Euler-angle rates); the
//! solved Connect coordinates and lengths move by du = -R_u^-1 R_x dx for the seeded direction
//! dx alone (one banded solve, `Linearisation::rates_along`), and each element's results follow from its end-force sensitivities
//! (`ElementSolution::result_rates`). `K[i,j]` (a second derivative of the loads) and every
//! output with respect to a parameter (in initialization mode: the unstretched lengths,
//! depth, rho, g, the reference point) are internal central differences, Richardson-
//! extrapolated: (4 D(h) - D(2h))/3 from four re-solves at +-h, +-2h along the direction, at
//! outer and element tolerances of 1e-13, each known moved by at most h = 1e-5 of its scale
//! (m: the larger of the depth and the longest line; rad: 1; a parameter: its value). Input
//! steps are warm-started from the current solution; a parameter step builds the system anew
//! and solves from the deck's guesses, as the instance does. Truncation is O(h^4) and the
//! rounding noise ~1e-10 of the derivative's size; the tests compare with the master's own
//! central differences to 1e-5. A derivative whose re-solve fails (e.g. a depth that puts an
//! anchor below the seabed: the derivative is one-sided there) is an error that says so.

use super::model::{euler_rate_axis, Model, Need};
use super::phase::{Failure, Phase, Status};
use super::variables::{Binding, Causality, LineQuantity, VarType};
use crate::catenary::LineProperties;
use crate::stiffness::Rates;

/// The step of the central differences, relative to a known's scale.
const STEP: f64 = 1e-5;
/// Outer and element tolerance of the re-solves of the central differences (the element
/// stiffness comes from the last Newton iterate, so the default element tolerance 1e-9 would
/// leave ~1e-9 of noise in K, 5e-6 of it after differencing).
const TIGHT_TOLERANCE: f64 = 1e-13;

/// The vessel motion of an input direction.
struct Motion {
    /// d(x) of each vessel coordinate 3k + a (k in vessel-node order) [m].
    dx: Vec<f64>,
    /// Per body, the translation and small rotation about the global axes (pose inputs)
    /// [m, rad].
    q: Vec<[f64; 6]>,
}

impl Model {
    /// fmi2GetDirectionalDerivative in `phase` (see the module docs): initialization mode,
    /// step complete or failed (at the current inputs), terminated (at the last solution).
    pub(super) fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
        phase: Phase,
    ) -> Result<Status, Failure> {
        const F: &str = "fmi2GetDirectionalDerivative";
        for &vr in unknowns {
            let v = self.variable(F, vr)?;
            if !v.is_continuous_output() {
                return Err(Failure::error(format!(
                    "{F}: unknown {} is not a continuous Real output (solver.* are discrete)",
                    v.name
                )));
            }
        }
        let (inputs, parameters) = self.knowns(knowns, dv_known, phase)?;
        let status = if phase == Phase::Terminated {
            Status::Ok
        } else {
            self.solve_for_read(F)?
        };
        if self.solution.is_none() {
            return Err(Failure::error(format!("{F}: there is no solution yet")));
        }
        let unknowns: Vec<usize> = unknowns.iter().map(|&vr| vr as usize - 1).collect();
        let is_stiffness =
            |i: &usize| matches!(self.variables[*i].binding, Binding::Stiffness { .. });
        let (stiffness, others): (Vec<usize>, Vec<usize>) =
            unknowns.iter().partition(|i| is_stiffness(i));
        let mut rates_out = vec![0.0; self.variables.len()];
        if !inputs.is_empty() && !others.is_empty() {
            self.analytic_rates(&inputs, &others, &mut rates_out)?;
        }
        if !parameters.is_empty() && !others.is_empty() {
            let d = self.central_difference(F, &parameters, &others)?;
            for (&u, x) in others.iter().zip(d) {
                rates_out[u] += x;
            }
        }
        let any_known = !(inputs.is_empty() && parameters.is_empty());
        if !stiffness.is_empty() && any_known {
            let all: Vec<(usize, f64)> = inputs.iter().chain(&parameters).copied().collect();
            let d = self.central_difference(F, &all, &stiffness)?;
            for (&u, x) in stiffness.iter().zip(d) {
                rates_out[u] += x;
            }
        }
        for (slot, &u) in dv_unknown.iter_mut().zip(&unknowns) {
            *slot = rates_out[u];
        }
        Ok(status)
    }

    /// The knowns as (variable index, dv): the inputs, and the Real parameters (in
    /// initialization mode only).
    #[allow(clippy::type_complexity)]
    fn knowns(
        &self,
        knowns: &[u32],
        dv_known: &[f64],
        phase: Phase,
    ) -> Result<(Vec<(usize, f64)>, Vec<(usize, f64)>), Failure> {
        const F: &str = "fmi2GetDirectionalDerivative";
        let mut inputs = Vec::new();
        let mut parameters = Vec::new();
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = self.variable(F, vr)?;
            let index = vr as usize - 1;
            match (v.causality, v.kind) {
                (Causality::Input, _) => inputs.push((index, dv)),
                (Causality::Parameter, VarType::Real) if phase == Phase::InitializationMode => {
                    parameters.push((index, dv))
                }
                (Causality::Parameter, VarType::Real) => {
                    return Err(Failure::error(format!(
                        "{F}: known {} is a parameter: derivatives with respect to parameters \
                         are available in initialization mode only",
                        v.name
                    )))
                }
                _ => {
                    return Err(Failure::error(format!(
                        "{F}: known {} is not a Real input or parameter",
                        v.name
                    )))
                }
            }
        }
        if dv_known.iter().any(|x| !x.is_finite()) {
            return Err(Failure::error(format!("{F}: dvKnown is not finite")));
        }
        Ok((inputs, parameters))
    }

    /// Adds to `rates_out` the analytic derivatives of the non-stiffness unknowns `others`
    /// along the input direction `inputs`, computing only what they need: the body loads the
    /// coupled body stiffness, the vessel loads K_nodes, the rest how the solution moves along
    /// this one direction.
    fn analytic_rates(
        &mut self,
        inputs: &[(usize, f64)],
        others: &[usize],
        rates_out: &mut [f64],
    ) -> Result<(), Failure> {
        const F: &str = "fmi2GetDirectionalDerivative";
        let wants = |f: fn(&Binding) -> bool| others.iter().any(|&u| f(&self.variables[u].binding));
        let bodies = wants(|b| matches!(b, Binding::BodyLoad { .. }));
        let nodes = wants(|b| matches!(b, Binding::VesselLoad { .. }));
        let along = wants(|b| !matches!(b, Binding::BodyLoad { .. } | Binding::VesselLoad { .. }));
        for (wanted, need) in [(bodies, Need::Bodies), (nodes, Need::Nodes)] {
            if wanted {
                self.linearize(F, need)?;
            }
        }
        let motion = self.motion(inputs);
        let rates = if along {
            Some(self.rates_along(F, &motion)?)
        } else {
            None
        };
        for &u in others {
            rates_out[u] += self.analytic_rate(u, &motion, rates.as_ref());
        }
        Ok(())
    }

    /// The vessel motion of the input direction `inputs` (variable index, dv).
    fn motion(&self, inputs: &[(usize, f64)]) -> Motion {
        let vessels = &self.index.vessel_nodes;
        let mut slot = vec![usize::MAX; self.index.owner.len()];
        for (k, &v) in vessels.iter().enumerate() {
            slot[v] = k;
        }
        let solution = self.solution.as_ref().expect("solved");
        let now = self.references_now();
        let bodies = &self.equilibrium.system().bodies;
        let mut m = Motion {
            dx: vec![0.0; 3 * vessels.len()],
            q: vec![[0.0; 6]; bodies.len()],
        };
        for &(index, dv) in inputs {
            match self.variables[index].binding {
                Binding::VesselPosition { node, axis } => {
                    m.dx[3 * slot[node] + axis] += dv;
                }
                Binding::Pose { dof } if dof % 6 < 3 => {
                    let (b, d) = (dof / 6, dof % 6);
                    m.q[b][d] += dv;
                    for &k in &bodies[b].nodes {
                        m.dx[3 * slot[k] + d] += dv;
                    }
                }
                Binding::Pose { dof } => {
                    // dx_k = (E dq) x r_k: the Euler rate's global rotation axis.
                    let (b, d) = (dof / 6, dof % 6);
                    let (_, pose) = self.solved_poses[b];
                    let w = euler_rate_axis(&pose, d - 3);
                    for (c, wc) in w.iter().enumerate() {
                        m.q[b][3 + c] += dv * wc;
                    }
                    let c = now[b];
                    for &k in &bodies[b].nodes {
                        let r = [0, 1, 2].map(|i| solution.positions[k][i] - c[i]);
                        let cross = [
                            w[1] * r[2] - w[2] * r[1],
                            w[2] * r[0] - w[0] * r[2],
                            w[0] * r[1] - w[1] * r[0],
                        ];
                        for (a, x) in cross.iter().enumerate() {
                            m.dx[3 * slot[k] + a] += dv * x;
                        }
                    }
                }
                _ => {}
            }
        }
        m
    }

    /// How the nodes and lengths move along the vessel motion `m` (one solve).
    fn rates_along(&mut self, function: &str, m: &Motion) -> Result<Rates, Failure> {
        let mut per_node = vec![[0.0; 3]; self.equilibrium.system().nodes.len()];
        for (k, &v) in self.index.vessel_nodes.iter().enumerate() {
            per_node[v] = [m.dx[3 * k], m.dx[3 * k + 1], m.dx[3 * k + 2]];
        }
        if self.solution.is_none() {
            return Err(Failure::error(format!(
                "{function}: there is no solution yet"
            )));
        }
        self.equilibrium
            .linearise()
            .and_then(|l| l.rates_along(&per_node))
            .map_err(|e| Failure::error(format!("{function}: {e}")))
    }

    /// d(output `unknown`) for the vessel motion `m`, analytic (`rates`: how the nodes and
    /// lengths move along it, for the element and node outputs).
    fn analytic_rate(&self, unknown: usize, m: &Motion, rates: Option<&Rates>) -> f64 {
        let linearized = || self.linearization.as_ref().expect("linearized");
        if let Binding::BodyLoad { dof } = self.variables[unknown].binding {
            // -sum_j K_ij q_j over the bodies j coupled to body i.
            let body = linearized()
                .body
                .as_ref()
                .expect("linearized for the body loads");
            let (i, r) = (dof / 6, dof % 6);
            let mut rate = 0.0;
            for (&j, block) in body.coupled[i].iter().zip(&body.blocks[i]) {
                for c in 0..6 {
                    rate -= block[(r, c)] * m.q[j][c];
                }
            }
            return rate;
        }
        let solution = self.solution.as_ref().expect("solved");
        let system = self.equilibrium.system();
        let along = || rates.expect("the rates along the motion");
        let node_rate = |node: usize| -> [f64; 3] { along().nodes[node] };
        let length_rate = |element: usize| -> f64 { along().lengths[element] };
        match self.variables[unknown].binding {
            Binding::VesselLoad { node, axis } => {
                let k_nodes = linearized()
                    .nodes
                    .as_ref()
                    .expect("linearized for the vessel loads");
                let k = k_nodes
                    .nodes
                    .iter()
                    .position(|&v| v == node)
                    .expect("a vessel node");
                -k_nodes.matrix[3 * k + axis]
                    .iter()
                    .zip(&m.dx)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
            }
            Binding::NodePosition { node, axis } => node_rate(node)[axis],
            Binding::SolvedLength { element } => length_rate(element),
            Binding::Line { element, quantity } => {
                let e = &system.elements[element];
                let state = &solution.elements[element];
                let (f, a) = (node_rate(e.fairlead), node_rate(e.anchor));
                let d = [f[0] - a[0], f[1] - a[1], f[2] - a[2]];
                let dl = state.direction[0] * d[0] + state.direction[1] * d[1];
                let props = LineProperties {
                    L: state.L,
                    ..e.properties
                };
                let r = state
                    .solution
                    .result_rates(&props, dl, d[2], length_rate(element));
                match quantity {
                    LineQuantity::FairleadTension => r.T_fair,
                    LineQuantity::AnchorTension => r.T_anch,
                    LineQuantity::H => r.H,
                    LineQuantity::V => r.V,
                    LineQuantity::LayLength => r.LB,
                }
            }
            _ => 0.0,
        }
    }

    /// The scale a known moves against in the central differences.
    fn known_scale(&self, index: usize) -> f64 {
        let v = &self.variables[index];
        match v.binding {
            Binding::Pose { dof } if dof % 6 >= 3 => 1.0,
            Binding::Depth | Binding::Rho | Binding::Gravity | Binding::Length { .. } => {
                self.values[index].abs()
            }
            _ => {
                let system = self.equilibrium.system();
                system
                    .elements
                    .iter()
                    .map(|e| e.properties.L)
                    .fold(system.environment.depth, f64::max)
            }
        }
    }

    /// Central differences of `unknowns` along `direction` (variable index, dv).
    fn central_difference(
        &self,
        function: &str,
        direction: &[(usize, f64)],
        unknowns: &[usize],
    ) -> Result<Vec<f64>, Failure> {
        let h = direction
            .iter()
            .filter(|(_, dv)| *dv != 0.0)
            .map(|&(i, dv)| STEP * self.known_scale(i) / dv.abs())
            .fold(f64::INFINITY, f64::min);
        if !h.is_finite() {
            return Ok(vec![0.0; unknowns.len()]); // a zero direction
        }
        // Richardson: (4 D(h) - D(2h))/3 cancels the h^2 term of the truncation error.
        let at = |dh: f64| self.perturbed(function, direction, dh, unknowns);
        let (p1, m1, p2, m2) = (at(h)?, at(-h)?, at(2.0 * h)?, at(-2.0 * h)?);
        Ok((0..unknowns.len())
            .map(|u| {
                let d1 = (p1[u] - m1[u]) / (2.0 * h);
                let d2 = (p2[u] - m2[u]) / (4.0 * h);
                (4.0 * d1 - d2) / 3.0
            })
            .collect())
    }

    /// The unknowns re-solved with the knowns moved by h dv, on a copy of this model
    /// warm-started from its current state, at tight tolerances, its caches and notes dropped.
    fn perturbed(
        &self,
        function: &str,
        direction: &[(usize, f64)],
        h: f64,
        unknowns: &[usize],
    ) -> Result<Vec<f64>, Failure> {
        let mut scratch = self.clone();
        scratch.set_tolerance(TIGHT_TOLERANCE);
        scratch.linearization = None;
        scratch.loads = None;
        scratch.notes.clear();
        let mut parameters = false;
        for &(index, dv) in direction {
            scratch.values[index] += h * dv;
            parameters |= scratch.variables[index].causality == Causality::Parameter;
        }
        scratch.solved = false;
        scratch.failed = None;
        scratch.rebuild = false;
        if parameters {
            // A new system (as the instance itself makes after a parameter change): solved
            // from the deck's guesses; a warm state would carry the old anchor positions.
            scratch.rebuild_system().map_err(|f| f.named(function))?;
        }
        let vrs: Vec<u32> = unknowns.iter().map(|&i| i as u32 + 1).collect();
        let mut out = vec![0.0; unknowns.len()];
        let status = scratch.read_values("fmi2GetReal", VarType::Real, &vrs, &mut out, true)?;
        if status != Status::Ok || scratch.failed.is_some() {
            return Err(Failure::error(format!(
                "{function}: the central difference's re-solve at h = {h:e} failed: {}",
                scratch.failed.unwrap_or_default()
            )));
        }
        Ok(out)
    }
}
