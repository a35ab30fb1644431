//! Rigid bodies as data: a pose, and the bodies (platforms) whose Vessel nodes move together.
//!
//! Convention: a pose (x, y, z, roll, pitch, yaw) moves a point p of the vessel, given in the
//! deck at zero pose relative to the reference point (the origin), to t + R p with
//! t = (x, y, z) [m] and R = Rz(yaw) Ry(pitch) Rx(roll) [rad]: roll about x first, then pitch
//! about y, then yaw about z, all about fixed global axes (equivalently z-y'-x'' intrinsic).

use nalgebra::Rotation3;

use crate::deck::BodyId;

/// A rigid-body pose about the reference point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Translation of the reference point [m].
    pub translation: [f64; 3],
    /// Roll, pitch, yaw [rad].
    pub rotation: [f64; 3],
}

impl Pose {
    /// R = Rz(yaw) Ry(pitch) Rx(roll).
    pub fn rotation(&self) -> Rotation3<f64> {
        let [roll, pitch, yaw] = self.rotation;
        Rotation3::from_euler_angles(roll, pitch, yaw)
    }

    /// R = Rz(yaw) Ry(pitch) Rx(roll), row-major.
    pub fn rotation_matrix(&self) -> [[f64; 3]; 3] {
        let r = self.rotation();
        [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)]))
    }

    /// Where the vessel point `p` (deck coordinates at zero pose) is at this pose [m]:
    /// t + R p (summed left to right, t first).
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation();
        [0, 1, 2]
            .map(|i| self.translation[i] + r[(i, 0)] * p[0] + r[(i, 1)] * p[1] + r[(i, 2)] * p[2])
    }
}

/// One rigid body: an id, a reference point and the Vessel nodes that move with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The deck's id (1 for the single body of a deck without BODIES).
    pub id: BodyId,
    /// The reference point at zero pose, global coordinates [m].
    pub reference: [f64; 3],
    /// Indices of its Vessel nodes in `System::nodes`.
    pub nodes: Vec<usize>,
}

impl Body {
    /// Where a point written at `p` in the deck [m] is with the body at `pose`:
    /// c + t + R (p - c).
    pub fn place(&self, pose: &Pose, p: [f64; 3]) -> [f64; 3] {
        let c = self.reference;
        let moved = pose.apply([p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
        [moved[0] + c[0], moved[1] + c[1], moved[2] + c[2]]
    }

    /// The displaced reference point c + t [m].
    pub fn reference_at(&self, pose: &Pose) -> [f64; 3] {
        let (c, t) = (self.reference, pose.translation);
        [c[0] + t[0], c[1] + t[1], c[2] + t[2]]
    }
}

/// The bodies of a system whose deck has no BODIES: all Vessel nodes as body 1 about the
/// origin (none if there are no Vessel nodes).
pub fn default_bodies(system_vessel_nodes: Vec<usize>) -> Vec<Body> {
    if system_vessel_nodes.is_empty() {
        return Vec::new();
    }
    vec![Body {
        id: BodyId::Number(1),
        reference: [0.0; 3],
        nodes: system_vessel_nodes,
    }]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_then_translate() {
        let pose = Pose {
            translation: [10.0, 0.0, -1.0],
            rotation: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
        };
        let q = pose.apply([1.0, 0.0, 0.0]);
        assert!((q[0] - 10.0).abs() < 1e-12 && (q[1] - 1.0).abs() < 1e-12);
        assert!((q[2] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn rotation_is_orthonormal() {
        let r = Pose {
            translation: [0.0; 3],
            rotation: [0.3, -0.7, 1.9],
        }
        .rotation_matrix();
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
                assert!((dot - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }
}
