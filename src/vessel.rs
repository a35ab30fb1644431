//! Rigid-body vessel pose -> vessel node positions.
//!
//! Convention: a pose (x, y, z, roll, pitch, yaw) moves a point p of the vessel, given in the
//! deck at zero pose relative to the reference point (the origin), to t + R p with
//! t = (x, y, z) [m] and R = Rz(yaw) Ry(pitch) Rx(roll) [rad]: roll about x first, then pitch
//! about y, then yaw about z, all about fixed global axes (equivalently z-y'-x'' intrinsic).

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
    pub fn rotation_matrix(&self) -> [[f64; 3]; 3] {
        let [roll, pitch, yaw] = self.rotation;
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    }

    /// Where the vessel point `p` (deck coordinates at zero pose) is at this pose [m].
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation_matrix();
        [0, 1, 2].map(|i| self.translation[i] + r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2])
    }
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
