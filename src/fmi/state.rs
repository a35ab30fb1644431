//! Serialized FMU states (fmi2SerializeFMUstate): a little-endian byte format that restores
//! bit for bit. Layout: magic "MSQS", a format version, the GUID of the FMU that wrote it, the
//! snapshot's fields in order (each body's solved reference point and pose among them), and a
//! CRC-32 (IEEE, crate crc32fast) of all the bytes before it. The checksum is verified before
//! anything else is read, so every single-bit error (and every error burst up to 32 bits) is
//! refused; the GUID then refuses a state of another FMU (another deck, build options or
//! variable table).

use super::model::Snapshot;
use super::phase::Phase;
use crate::catenary::Regime;
use crate::element::ElementSolution;
use crate::equilibrium::{ElementState, Solution, WarmStart, WarmState};
use crate::vessel::Pose;

const MAGIC: &[u8; 4] = b"MSQS";
/// 5: every body's solved reference point and pose (4 had one).
const VERSION: u32 = 5;
/// Bytes of the trailing checksum.
const CHECKSUM: usize = 4;

struct Writer(Vec<u8>);

impl Writer {
    fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u8(&mut self, x: u8) {
        self.0.push(x);
    }
    fn point(&mut self, p: &[f64; 3]) {
        p.iter().for_each(|&x| self.f64(x));
    }
    fn element(&mut self, e: &ElementState) {
        self.f64(e.l);
        self.f64(e.h);
        self.f64(e.direction[0]);
        self.f64(e.direction[1]);
        self.f64(e.L);
        let s = &e.solution;
        for x in [s.H, s.V, s.HA, s.VA, s.LB] {
            self.f64(x);
        }
        let code = Regime::ALL.iter().position(|r| *r == s.regime).unwrap_or(0);
        self.u8(code as u8);
        s.stiffness.iter().flatten().for_each(|&k| self.f64(k));
        self.u64(s.iterations as u64);
        self.f64(s.residual);
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or_else(|| format!("the state ends early at byte {}", self.at))?;
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    /// A length, bounded by what is left (so a corrupt state cannot ask for huge buffers).
    fn len(&mut self, bytes_each: usize) -> Result<usize, String> {
        let n = self.u64()? as usize;
        if n.saturating_mul(bytes_each) > self.bytes.len() - self.at {
            return Err(format!("the state claims {n} entries that it cannot hold"));
        }
        Ok(n)
    }
    fn point(&mut self) -> Result<[f64; 3], String> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    #[allow(non_snake_case)] // the paper's L, H, V, HA, VA, LB
    fn element(&mut self) -> Result<ElementState, String> {
        let (l, h, dx, dy, L) = (
            self.f64()?,
            self.f64()?,
            self.f64()?,
            self.f64()?,
            self.f64()?,
        );
        let (H, V, HA, VA, LB) = (
            self.f64()?,
            self.f64()?,
            self.f64()?,
            self.f64()?,
            self.f64()?,
        );
        let code = self.u8()? as usize;
        let regime = *Regime::ALL
            .get(code)
            .ok_or_else(|| format!("unknown regime code {code}"))?;
        let mut stiffness = [[0.0; 2]; 2];
        for row in stiffness.iter_mut() {
            for k in row.iter_mut() {
                *k = self.f64()?;
            }
        }
        let iterations = self.u64()? as usize;
        let residual = self.f64()?;
        Ok(ElementState {
            l,
            h,
            direction: [dx, dy],
            L,
            solution: ElementSolution {
                H,
                V,
                HA,
                VA,
                LB,
                regime,
                stiffness,
                iterations,
                residual,
            },
        })
    }
}

fn write_points(w: &mut Writer, points: &[[f64; 3]]) {
    w.u64(points.len() as u64);
    points.iter().for_each(|p| w.point(p));
}

fn write_elements(w: &mut Writer, elements: &[ElementState]) {
    w.u64(elements.len() as u64);
    elements.iter().for_each(|e| w.element(e));
}

/// The bytes of a snapshot.
pub fn serialize(s: &Snapshot) -> Vec<u8> {
    let mut w = Writer(Vec::new());
    w.0.extend_from_slice(MAGIC);
    w.0.extend_from_slice(&VERSION.to_le_bytes());
    w.u64(s.guid.len() as u64);
    w.0.extend_from_slice(s.guid.as_bytes());
    w.u8(s.phase.code());
    w.f64(s.time);
    w.u8(s.solved as u8);
    w.u64(s.solved_poses.len() as u64);
    for (reference, pose) in &s.solved_poses {
        w.point(reference);
        w.point(&pose.translation);
        w.point(&pose.rotation);
    }
    w.u64(s.values.len() as u64);
    s.values.iter().for_each(|&x| w.f64(x));
    let warm = &s.warm;
    write_points(&mut w, &warm.positions);
    w.u64(warm.lengths.len() as u64);
    warm.lengths.iter().for_each(|&x| w.f64(x));
    w.u64(warm.guesses.len() as u64);
    for g in &warm.guesses {
        match g {
            None => w.u8(0),
            Some(g) => {
                w.u8(1);
                for x in [g.l, g.h, g.H, g.V] {
                    w.f64(x);
                }
                g.K.iter().flatten().for_each(|&k| w.f64(k));
            }
        }
    }
    match &warm.converged {
        None => w.u8(0),
        Some((positions, elements)) => {
            w.u8(1);
            write_points(&mut w, positions);
            write_elements(&mut w, elements);
        }
    }
    match &s.solution {
        None => w.u8(0),
        Some(sol) => {
            w.u8(1);
            write_points(&mut w, &sol.positions);
            write_elements(&mut w, &sol.elements);
            write_points(&mut w, &sol.node_forces);
            w.u64(sol.iterations as u64);
            w.f64(sol.residual);
            w.f64(sol.force_scale);
            w.u64(sol.seabed_reactions.len() as u64);
            for r in &sol.seabed_reactions {
                match r {
                    None => w.u8(0),
                    Some(r) => {
                        w.u8(1);
                        w.f64(*r);
                    }
                }
            }
        }
    }
    let checksum = crc32fast::hash(&w.0);
    w.0.extend_from_slice(&checksum.to_le_bytes());
    w.0
}

fn read_points(r: &mut Reader) -> Result<Vec<[f64; 3]>, String> {
    let n = r.len(24)?;
    (0..n).map(|_| r.point()).collect()
}

fn read_elements(r: &mut Reader) -> Result<Vec<ElementState>, String> {
    let n = r.len(90)?;
    (0..n).map(|_| r.element()).collect()
}

/// The body of `serialize`'s bytes (without the checksum), checked: long enough, the magic,
/// the CRC-32; an error says what is wrong.
fn checked_body(bytes: &[u8]) -> Result<&[u8], String> {
    if bytes.len() < MAGIC.len() + CHECKSUM {
        return Err(format!(
            "the state is {} bytes long: too short to be an msqs FMU state",
            bytes.len()
        ));
    }
    let (body, tail) = bytes.split_at(bytes.len() - CHECKSUM);
    if &body[..4] != MAGIC {
        return Err("not an msqs FMU state (bad magic)".to_string());
    }
    let stored = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
    let computed = crc32fast::hash(body);
    if stored != computed {
        return Err(format!(
            "the state is corrupted: its CRC-32 is {computed:08x}, it says {stored:08x}"
        ));
    }
    Ok(body)
}

impl Reader<'_> {
    /// The format version and the GUID of the FMU that wrote the state, which must be `guid`.
    fn header(&mut self, guid: &str) -> Result<String, String> {
        let version = u32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes"));
        if version != VERSION {
            return Err(format!(
                "msqs FMU state version {version}, expected {VERSION}"
            ));
        }
        let n = self.len(1)?;
        let written_by = String::from_utf8_lossy(self.take(n)?).into_owned();
        if written_by != guid {
            return Err(format!(
                "the state belongs to another FMU: it was saved by GUID {written_by}, this FMU \
                 is {guid} (another deck, build options or msqs version)"
            ));
        }
        Ok(written_by)
    }

    /// The phase: any but Error (no state is saved there).
    fn phase(&mut self) -> Result<Phase, String> {
        let code = self.u8()?;
        let phase = Phase::from_code(code).ok_or_else(|| format!("unknown phase code {code}"))?;
        if phase == Phase::Error {
            return Err("it was saved in the error phase, where no state is saved".to_string());
        }
        Ok(phase)
    }

    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }

    /// Each body's reference point and pose.
    fn poses(&mut self) -> Result<Vec<([f64; 3], Pose)>, String> {
        let n = self.len(72)?;
        let mut solved_poses = Vec::with_capacity(n);
        for _ in 0..n {
            let reference = self.point()?;
            let pose = Pose {
                translation: self.point()?,
                rotation: self.point()?,
            };
            solved_poses.push((reference, pose));
        }
        Ok(solved_poses)
    }

    /// The elements' warm starts.
    #[allow(non_snake_case)] // the paper's H, V and the element's stiffness K
    fn guesses(&mut self) -> Result<Vec<Option<WarmStart>>, String> {
        let n = self.len(1)?;
        let mut guesses = Vec::with_capacity(n);
        for _ in 0..n {
            guesses.push(match self.u8()? {
                0 => None,
                _ => {
                    let (l, h, H, V) = (self.f64()?, self.f64()?, self.f64()?, self.f64()?);
                    let K = [[self.f64()?, self.f64()?], [self.f64()?, self.f64()?]];
                    Some(WarmStart { l, h, H, V, K })
                }
            });
        }
        Ok(guesses)
    }

    fn solution(&mut self) -> Result<Option<Solution>, String> {
        if self.u8()? == 0 {
            return Ok(None);
        }
        Ok(Some(Solution {
            positions: read_points(self)?,
            elements: read_elements(self)?,
            node_forces: read_points(self)?,
            iterations: self.u64()? as usize,
            residual: self.f64()?,
            force_scale: self.f64()?,
            seabed_reactions: {
                let n = self.len(1)?;
                let mut reactions = Vec::with_capacity(n);
                for _ in 0..n {
                    reactions.push(match self.u8()? {
                        0 => None,
                        _ => Some(self.f64()?),
                    });
                }
                reactions
            },
        }))
    }
}

/// A snapshot from `serialize`'s bytes, written by the FMU whose GUID is `guid`; an error
/// says what is wrong with them (corrupted, another FMU's, another format version).
pub fn deserialize(bytes: &[u8], guid: &str) -> Result<Snapshot, String> {
    let body = checked_body(bytes)?;
    let mut r = Reader { bytes: body, at: 4 };
    let written_by = r.header(guid)?;
    let phase = r.phase()?;
    let time = r.f64()?;
    let solved = r.u8()? != 0;
    let solved_poses = r.poses()?;
    let values = r.f64s()?;
    let positions = read_points(&mut r)?;
    let lengths = r.f64s()?;
    let guesses = r.guesses()?;
    let converged = match r.u8()? {
        0 => None,
        _ => Some((read_points(&mut r)?, read_elements(&mut r)?)),
    };
    let solution = r.solution()?;
    if r.at != body.len() {
        return Err(format!(
            "{} bytes left over after the state",
            body.len() - r.at
        ));
    }
    Ok(Snapshot {
        guid: written_by,
        phase,
        time,
        values,
        warm: WarmState {
            positions,
            lengths,
            guesses,
            converged,
        },
        solution,
        solved,
        solved_poses,
    })
}
