//! The independent check of a solution: every element's spans recomputed from its returned
//! (H, V) by the catenary equations (or the closed forms of the vertical and slack regimes)
//! against the node positions, every node's force balance from the element end forces,
//! weights, given forces and seabed reactions, no node below the seabed, every number finite.

use crate::catenary::{self, LineProperties, Regime};
use crate::deck::NodeKind;
use crate::equilibrium::{ElementState, Solution};
use crate::model::{Axis, Element, Environment, System};

use super::{FORCE_TOLERANCE, SEABED_TOLERANCE, SPAN_TOLERANCE};

/// What the independent check found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Check {
    /// Largest span mismatch over the elements, relative to the unstretched length [-].
    pub span_residual: f64,
    /// Largest force mismatch (node balance, anchor forces), relative to the force scale [-].
    pub force_residual: f64,
    /// Everything that is wrong, in words (empty: verified).
    pub problems: Vec<String>,
}

impl Check {
    /// Whether the solution verifies.
    pub fn verified(&self) -> bool {
        self.problems.is_empty()
    }
}

/// `x <= tolerance`, false for NaN.
fn within(x: f64, tolerance: f64) -> bool {
    x <= tolerance
}

/// Whether every number is finite.
fn finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

/// The lines' forces summed per node [N], the force scale so far [N] and each element's
/// anchor force error [N], from the element checks.
struct LineForces {
    at_nodes: Vec<[f64; 3]>,
    scale: f64,
    anchor_errors: Vec<(usize, f64)>,
}

/// Checks `solution` against `system` without the solver: spans from (H, V) by the catenary
/// equations against the positions, node force balance, seabed, finiteness.
pub fn check(system: &System, solution: &Solution) -> Check {
    let mut c = Check::default();
    let n = system.nodes.len();
    if solution.positions.len() != n
        || solution.elements.len() != system.elements.len()
        || solution.node_forces.len() != n
        || solution.seabed_reactions.len() != n
    {
        c.problems
            .push("solution has the wrong number of nodes or elements".into());
        return c;
    }
    if !check_nodes(system, solution, &mut c) {
        return c;
    }
    let mut forces = LineForces {
        at_nodes: vec![[0.0f64; 3]; n],
        scale: f64::MIN_POSITIVE,
        anchor_errors: Vec::new(),
    };
    for (e, st) in system.elements.iter().zip(&solution.elements) {
        if !check_element(system, solution, e, st, &mut forces, &mut c) {
            return c;
        }
    }
    check_balance(system, solution, forces, &mut c);
    c
}

/// The node checks: finite, not below the seabed, a resting node at it and pushed up by it,
/// fixed coordinates unmoved. False if a number is not finite (the check stops there).
fn check_nodes(system: &System, solution: &Solution, c: &mut Check) -> bool {
    let env = system.environment;
    for (i, node) in system.nodes.iter().enumerate() {
        let p = solution.positions[i];
        if !finite(&p) || !finite(&solution.node_forces[i]) {
            c.problems
                .push(format!("node {}: non-finite position or force", node.id));
            return false;
        }
        if p[2] < -env.depth * (1.0 + SEABED_TOLERANCE) {
            c.problems.push(format!(
                "node {} is below the seabed: z = {} m",
                node.id, p[2]
            ));
        }
        if let Some(reaction) = solution.seabed_reactions[i] {
            // Resting on the seabed: at it, pushed up by it, never pulled down.
            if !node.seabed_contact {
                c.problems.push(format!(
                    "node {} has a seabed reaction but no seabed contact",
                    node.id
                ));
            }
            if !(reaction.is_finite() && reaction >= 0.0) {
                c.problems.push(format!(
                    "node {}: seabed reaction R = {reaction} < 0",
                    node.id
                ));
            }
            if !within((p[2] + env.depth).abs(), SEABED_TOLERANCE * env.depth) {
                c.problems.push(format!(
                    "node {} rests on the seabed but z = {} m, depth {} m",
                    node.id, p[2], env.depth
                ));
            }
        }
        for (k, &pk) in p.iter().enumerate() {
            if !node.iterated[k] && pk != node.position[k] && node.kind != NodeKind::Vessel {
                c.problems
                    .push(format!("node {}: a fixed coordinate moved", node.id));
            }
        }
    }
    true
}

/// Element `e`'s check: its spans from (H, V) against the positions, its anchor force, its
/// end forces added to `forces`. False if a number is not finite (the check stops there).
#[allow(non_snake_case)] // L, W, HA, VA, LB: the paper's symbols
fn check_element(
    system: &System,
    solution: &Solution,
    e: &Element,
    st: &ElementState,
    forces: &mut LineForces,
    c: &mut Check,
) -> bool {
    let env = system.environment;
    let s = &st.solution;
    if !finite(&[s.H, s.V, s.HA, s.VA, s.LB, st.L, st.l, st.h]) {
        c.problems
            .push(format!("element {}: non-finite result", e.id));
        return false;
    }
    if !e.length_iterated && st.L != e.properties.L {
        c.problems
            .push(format!("element {}: length changed to {}", e.id, st.L));
    }
    let (ra, rf) = (solution.positions[e.anchor], solution.positions[e.fairlead]);
    let (dx, dy, h) = (rf[0] - ra[0], rf[1] - ra[1], rf[2] - ra[2]);
    let l = dx.hypot(dy);
    let p = contact_properties(system, env, e, st, ra);
    let (L, W) = (p.L, p.W);
    let mut problem = |m: String| c.problems.push(format!("element {}: {m}", e.id));
    if s.H < 0.0 {
        problem(format!("negative H = {}", s.H));
    }
    let (lc, hc, HA, VA, LB) = expected(st, &p, l, h, &mut problem);
    let span = [
        (lc - l).abs(),
        (hc - h).abs(),
        (st.l - l).abs(),
        (st.h - h).abs(),
        (s.LB - LB).abs(),
    ]
    .into_iter()
    .fold(0.0f64, f64::max)
        / L;
    if !within(span, SPAN_TOLERANCE) {
        problem(format!(
            "span residual {span:e} of L ({:?}: l = {l}, h = {h} from the positions; \
             H = {}, V = {} give l = {lc}, h = {hc})",
            s.regime, s.H, s.V
        ));
    }
    c.span_residual = c.span_residual.max(span);
    let element_scale = s.H.hypot(s.V).max(s.HA.hypot(s.VA)).max(W.abs() * L);
    forces.scale = forces.scale.max(element_scale);
    forces
        .anchor_errors
        .push((e.id, (s.HA - HA).abs().max((s.VA - VA).abs())));
    // End forces from the geometric direction (not the solver's).
    let (ex, ey) = if l > 0.0 {
        (dx / l, dy / l)
    } else {
        (1.0, 0.0)
    };
    let ff = [-s.H * ex, -s.H * ey, -s.V];
    let fa = [s.HA * ex, s.HA * ey, s.VA];
    for k in 0..3 {
        forces.at_nodes[e.fairlead][k] += ff[k];
        forces.at_nodes[e.anchor][k] += fa[k];
    }
    true
}

/// The element's properties with seabed contact as the solution has it: from a fixed anchor
/// on the seabed (the system's flag), or from a Connect anchor node with seabed contact that
/// is at (or on) the seabed at `ra` [m], unless the line omits contact.
fn contact_properties(
    system: &System,
    env: Environment,
    e: &Element,
    st: &ElementState,
    ra: [f64; 3],
) -> LineProperties {
    let anchor = &system.nodes[e.anchor];
    let anchor_rests = anchor.seabed_contact && !e.omit_contact && ra[2] <= -env.depth;
    LineProperties {
        L: st.L,
        anchor_on_seabed: e.properties.anchor_on_seabed || anchor_rests,
        ..e.properties
    }
}

/// The spans (l, h) [m], anchor forces (HA, VA) [N] and seabed length LB [m] that the
/// element's returned (H, V) give by its regime's equations, with `l`, `h` [m] from the
/// positions; what does not fit the regime goes to `problem`.
#[allow(non_snake_case)] // L, W, EA, HA, VA, LB, Lh: the paper's symbols
fn expected(
    st: &ElementState,
    p: &LineProperties,
    l: f64,
    h: f64,
    problem: &mut impl FnMut(String),
) -> (f64, f64, f64, f64, f64) {
    let s = &st.solution;
    let (L, W, EA) = (p.L, p.W, p.EA);
    // Hanging length of a line whose rest is on the seabed.
    let on_seabed_V = |V: f64| V / W;
    match s.regime {
        Regime::FullySuspended
        | Regime::SeabedContact
        | Regime::SeabedFrictionAnchorTensioned
        | Regime::SeabedFrictionAnchorSlack => {
            if s.H <= 0.0 {
                problem(format!("{:?} with H = {}", s.regime, s.H));
                (l, h, s.HA, s.VA, s.LB)
            } else {
                let sp = catenary::spans(s.H, s.V, p);
                if p.contact_possible() && s.V < W * L {
                    if s.V < 0.0 {
                        problem(format!("V = {} < 0 on the seabed", s.V));
                    }
                    let LB = L - s.V / W;
                    let HA = if p.CB > 0.0 {
                        (s.H - p.CB * W * LB).max(0.0)
                    } else {
                        s.H
                    };
                    (sp.l, sp.h, HA, 0.0, LB)
                } else {
                    (sp.l, sp.h, s.H, s.V - W * L, 0.0)
                }
            }
        }
        Regime::SlackLimit | Regime::VerticalOnSeabed => {
            let Lh = on_seabed_V(s.V);
            if s.H != 0.0 || !p.contact_possible() || !(0.0..=L).contains(&Lh) {
                problem(format!("{:?} with H = {}, V = {}", s.regime, s.H, s.V));
            }
            // Slack: the fairlead must be within reach of the hanging part's foot.
            if l > (L - Lh) + SPAN_TOLERANCE * L {
                problem(format!("slack with l = {l} > L - L_h = {}", L - Lh));
            }
            let lc = if s.regime == Regime::VerticalOnSeabed {
                0.0
            } else {
                l
            };
            (lc, Lh + W * Lh * Lh / (2.0 * EA), 0.0, 0.0, L - Lh)
        }
        Regime::VerticalTaut | Regime::VerticalFolded => {
            // Tension T(s) = VA + W s along a vertical line: dz/ds = sign(T) + T/EA.
            let VA = s.V - W * L;
            let sum = s.V.abs() + VA.abs();
            let fold = if sum > 0.0 { (s.V + VA) / sum } else { 0.0 };
            if s.H != 0.0 {
                problem(format!("vertical with H = {}", s.H));
            }
            if p.contact_possible() && VA < -FORCE_TOLERANCE * s.V.abs() {
                problem(format!(
                    "vertical line pulls its seabed anchor down: VA = {VA}"
                ));
            }
            (0.0, L * fold + L * (s.V + VA) / (2.0 * EA), 0.0, VA, 0.0)
        }
        Regime::WeightlessSlack => {
            if W != 0.0 || l.hypot(h) > L * (1.0 + SPAN_TOLERANCE) {
                problem("weightless slack but W != 0 or chord > L".into());
            }
            (l, h, 0.0, 0.0, 0.0)
        }
    }
}

/// Every node's force balance (the lines' forces, weight and buoyancy, given or reported
/// external force, seabed reaction) and every anchor force, against the force scale.
fn check_balance(system: &System, solution: &Solution, mut forces: LineForces, c: &mut Check) {
    let env = system.environment;
    let mut balance = Vec::new();
    for (i, node) in system.nodes.iter().enumerate() {
        let weight = -node.mass * env.g + env.rho * env.g * node.displaced_volume;
        forces.scale = forces.scale.max(weight.abs());
        for k in 0..3 {
            let external = match node.force[k] {
                Some(f) => {
                    forces.scale = forces.scale.max(f.abs());
                    if solution.node_forces[i][k] != f {
                        c.problems.push(format!(
                            "node {}: reported F{} = {} but {f} was given",
                            node.id,
                            Axis::ALL[k].name(),
                            solution.node_forces[i][k]
                        ));
                    }
                    f
                }
                None => solution.node_forces[i][k],
            };
            // Frictionless contact: the seabed pushes a resting node up, and only up.
            let w = if k == 2 {
                weight + solution.seabed_reactions[i].unwrap_or(0.0)
            } else {
                0.0
            };
            balance.push((node.id, k, forces.at_nodes[i][k] + external + w));
        }
    }
    let scale = forces.scale;
    for (id, err) in forces.anchor_errors {
        let r = err / scale;
        c.force_residual = c.force_residual.max(r);
        if !within(r, FORCE_TOLERANCE) {
            c.problems.push(format!(
                "element {id}: anchor force off by {r:e} of the force scale"
            ));
        }
    }
    for (id, k, err) in balance {
        let r = err.abs() / scale;
        c.force_residual = c.force_residual.max(r);
        if !within(r, FORCE_TOLERANCE) {
            c.problems.push(format!(
                "node {id}: F{} force balance off by {r:e} of the force scale {scale:e} N",
                Axis::ALL[k].name()
            ));
        }
    }
}
