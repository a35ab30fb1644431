//! The platform every body of a farm copies: its deck read and resolved into positions and
//! line properties, moved so that its reference point is above the origin, and what a shared
//! line or anchor needs of it (the facing lines and their tension at rest).

use crate::catenary::LineProperties;
use crate::deck::{self, Deck, NodeKind, Value};
use crate::equilibrium::ElementState;
use crate::model::{Environment, EnvironmentSettings, System};
use crate::numfmt::Eng;

use super::error::FarmError;
use super::rest::at_rest;
use super::{Platform, DIRECTION_NAMES, MAX_MATCH_ANGLE_DEG, OC3_DEPTH, OC3_FOUR_LINE_SPAR};

/// The platform's mooring, read and resolved.
pub(super) struct PlatformModel {
    pub description: String,
    /// The z of the platform's reference point (its deck's body's; 0 without BODIES) [m].
    pub reference_z: f64,
    /// The deck with repeats expanded, moved in plan so that the reference point is at the
    /// origin.
    pub deck: Deck,
    pub env: Environment,
    /// Node positions (deck values; guesses for `#` coordinates) [m].
    pub positions: Vec<[f64; 3]>,
    /// Per line.
    pub props: Vec<LineProperties>,
    /// Whether any node is a Connect node (the rest state then needs a solve).
    pub has_connect: bool,
    pub notes: Vec<String>,
}

/// A platform deck read: its name in messages, the deck as written and with repeats
/// expanded, the system it makes, and the warnings.
struct Read {
    description: String,
    name: String,
    raw: Deck,
    deck: Deck,
    system: System,
    notes: Vec<String>,
}

/// Parses the platform's deck and builds its system at `depth` [m].
fn read(platform: &Platform, depth: Option<f64>) -> Result<Read, FarmError> {
    let (description, name, text, depth) = match platform {
        Platform::Oc3Spar => (
            "OC3-like spar with 4 lines at 0, 90, 180, 270 deg (0.09 m, 77.7066 kg/m, EA \
             384.243 MN; fairleads 5.2 m out at z = -70 m, anchors 853.87 m out, 902.2 m)"
                .to_string(),
            "the built-in spar",
            OC3_FOUR_LINE_SPAR,
            Some(depth.unwrap_or(OC3_DEPTH)),
        ),
        Platform::Deck { name, text } => (
            format!("the lines of {name}"),
            name.as_str(),
            text.as_str(),
            depth,
        ),
    };
    let fail =
        |e: &dyn std::fmt::Display| FarmError::Platform(format!("platform deck {name}: {e}"));
    let parsed = deck::parse(text).map_err(|e| fail(&e))?;
    let mut notes: Vec<String> = parsed
        .warnings
        .iter()
        .map(|w| format!("platform deck {name}: {w}"))
        .collect();
    let raw = parsed.deck;
    let deck = raw.expand_repeats();
    let mut warnings = Vec::new();
    let settings = EnvironmentSettings {
        depth,
        ..EnvironmentSettings::default()
    };
    let system = System::from_deck(&deck, &settings, &mut warnings).map_err(|e| fail(&e))?;
    notes.extend(
        warnings
            .iter()
            .map(|w| format!("platform deck {name}: {w}")),
    );
    Ok(Read {
        description,
        name: name.to_string(),
        raw,
        deck,
        system,
        notes,
    })
}

/// The reference point of the platform deck's one body [m]: a platform deck with BODIES
/// must have one.
fn body_origin(system: &System, name: &str) -> Result<[f64; 3], FarmError> {
    match system.bodies.as_slice() {
        [one] => Ok(one.reference),
        many => Err(FarmError::Platform(format!(
            "platform deck {name}: expected one platform, found {} bodies in its BODIES \
             section ({})",
            many.len(),
            many.iter()
                .map(|b| b.id.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// `deck`'s nodes moved by -`origin` in plan.
fn shifted(mut deck: Deck, origin: [f64; 3]) -> Deck {
    for node in &mut deck.nodes {
        let shift = |v: Value, by: f64| match v {
            Value::Fixed(x) => Value::Fixed(x - by),
            Value::Iterated { guess } => Value::Iterated {
                guess: guess.map(|g| g - by),
            },
        };
        node.x = shift(node.x, origin[0]);
        node.y = shift(node.y, origin[1]);
    }
    deck
}

impl PlatformModel {
    pub fn load(platform: &Platform, depth: Option<f64>) -> Result<PlatformModel, FarmError> {
        let Read {
            description,
            name,
            raw,
            deck,
            system,
            mut notes,
        } = read(platform, depth)?;
        if !system.nodes.iter().any(|n| n.kind == NodeKind::Vessel) {
            return Err(FarmError::Platform(format!(
                "platform deck {name}: expected at least one Vessel node (a fairlead), found none"
            )));
        }
        if raw
            .options
            .raw
            .iter()
            .any(|o| o.name.eq_ignore_ascii_case("no_node_contact"))
        {
            notes.push(
                "the platform deck's no_node_contact option is not copied (its node numbers \
                 change); every Connect node of the farm has seabed contact"
                    .to_string(),
            );
        }
        // A platform deck with BODIES: one body; the platform is moved in plan so that its
        // reference point is above the origin, and every farm body's reference point takes
        // its z.
        let origin = body_origin(&system, &name)?;
        if origin != [0.0; 3] {
            notes.push(format!(
                "the platform deck's body has its reference point at ({}, {}, {}) m: the \
                 platform is moved by ({}, {}) m in plan, and the bodies' reference points are \
                 at z = {} m",
                Eng(origin[0]),
                Eng(origin[1]),
                Eng(origin[2]),
                Eng(-origin[0]),
                Eng(-origin[1]),
                Eng(origin[2])
            ));
        }
        let positions = system
            .nodes
            .iter()
            .map(|n| {
                [
                    n.position[0] - origin[0],
                    n.position[1] - origin[1],
                    n.position[2],
                ]
            })
            .collect();
        Ok(PlatformModel {
            description,
            reference_z: origin[2],
            has_connect: system.nodes.iter().any(|n| n.kind == NodeKind::Connect),
            positions,
            props: system.elements.iter().map(|e| e.properties).collect(),
            env: system.environment,
            deck: shifted(deck, origin),
            notes,
        })
    }

    /// The Vessel end and the Fix end of line `i`, if it is a single element between them
    /// with a fixed length (a line that can be replaced and whose rest tension is known).
    pub fn simple(&self, i: usize) -> Option<(usize, usize)> {
        let line = &self.deck.lines[i];
        if line.unstretched_length.is_iterated() {
            return None;
        }
        let kind = |n: usize| self.deck.nodes[n].kind;
        match (kind(line.anchor), kind(line.fairlead)) {
            (NodeKind::Fix, NodeKind::Vessel) => Some((line.fairlead, line.anchor)),
            (NodeKind::Vessel, NodeKind::Fix) => Some((line.anchor, line.fairlead)),
            _ => None,
        }
    }

    /// The rest state of a simple line `i` and the force on its Vessel end [N].
    pub fn simple_at_rest(&self, i: usize) -> Result<(ElementState, [f64; 3]), FarmError> {
        let line = &self.deck.lines[i];
        let s = at_rest(
            self.positions[line.anchor],
            self.positions[line.fairlead],
            &self.props[i],
        )
        .map_err(|e| FarmError::Line(format!("platform line {}: {e}", line.id)))?;
        let vessel_is_fairlead = self.deck.nodes[line.fairlead].kind == NodeKind::Vessel;
        let force = if vessel_is_fairlead {
            s.fairlead_force()
        } else {
            s.anchor_force()
        };
        Ok((s, force))
    }

    /// The horizontal tension of simple line `i` on its Vessel end at rest [N].
    pub fn vessel_horizontal_tension(&self, i: usize) -> Result<f64, FarmError> {
        let (_, f) = self.simple_at_rest(i)?;
        Ok(f[0].hypot(f[1]))
    }

    /// The line whose fairlead is closest in azimuth to direction `d` (within
    /// [`MAX_MATCH_ANGLE_DEG`]), not already taken by another direction.
    pub fn facing_line(&self, d: usize, taken: &[Option<usize>; 4]) -> Result<usize, FarmError> {
        let want = (d as f64) * 90.0;
        let mut best: Option<(f64, usize)> = None;
        for i in 0..self.deck.lines.len() {
            let Some((vessel, _)) = self.simple(i) else {
                continue;
            };
            let p = self.positions[vessel];
            if p[0].hypot(p[1]) == 0.0 {
                continue;
            }
            let azimuth = p[1].atan2(p[0]).to_degrees();
            let off = ((azimuth - want).rem_euclid(360.0) + 180.0).rem_euclid(360.0) - 180.0;
            if best.is_none_or(|(b, _)| off.abs() < b) {
                best = Some((off.abs(), i));
            }
        }
        let name = DIRECTION_NAMES[d];
        match best {
            Some((off, i)) if off <= MAX_MATCH_ANGLE_DEG + 1e-6 => {
                if let Some(other) = taken.iter().position(|t| *t == Some(i)) {
                    return Err(FarmError::Platform(format!(
                        "platform line {} is the closest to both the {} and the {name} \
                         neighbour: a shared line or anchor needs its own line in each \
                         direction",
                        self.deck.lines[i].id, DIRECTION_NAMES[other]
                    )));
                }
                Ok(i)
            }
            Some((off, i)) => Err(FarmError::Platform(format!(
                "the platform has no line towards the {name} neighbour: the closest fairlead \
                 (line {}) is {:.1} deg from {name}, more than {MAX_MATCH_ANGLE_DEG} deg",
                self.deck.lines[i].id, off
            ))),
            None => Err(FarmError::Platform(format!(
                "the platform has no line to share towards the {name} neighbour: a shared \
                 line or anchor replaces a single Vessel-to-Fix line of fixed length whose \
                 fairlead is off the reference point, and it has none"
            ))),
        }
    }

    /// The largest plan distance of an anchor (Fix node) from the reference point [m].
    pub fn anchor_radius(&self) -> f64 {
        self.deck
            .nodes
            .iter()
            .zip(&self.positions)
            .filter(|(n, _)| n.kind == NodeKind::Fix)
            .map(|(_, p)| p[0].hypot(p[1]))
            .fold(0.0, f64::max)
    }

    /// The largest plan distance of a fairlead (Vessel node) from the reference point [m].
    pub fn fairlead_radius(&self) -> f64 {
        self.deck
            .nodes
            .iter()
            .zip(&self.positions)
            .filter(|(n, _)| n.kind == NodeKind::Vessel)
            .map(|(_, p)| p[0].hypot(p[1]))
            .fold(0.0, f64::max)
    }

    /// The Vessel node of simple line `i`.
    pub fn vessel_of(&self, i: usize) -> usize {
        self.simple(i)
            .map(|(v, _)| v)
            .expect("a facing line is simple")
    }
}
