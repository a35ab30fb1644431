//! Where everything of a farm goes: how neighbours are joined along each grid axis, which
//! platform line each direction replaces, and the grid's coordinates as written.

use super::error::{FarmError, NoSharedLines};
use super::platform::PlatformModel;
use super::written::r6;
use super::{FarmSpec, GridAxis, Link, EAST, NORTH, SOUTH, WEST};

/// A farm's plan: the spec, the platform, and how neighbours are joined.
pub(super) struct Layout<'a> {
    pub spec: &'a FarmSpec,
    pub platform: &'a PlatformModel,
    /// How neighbours are joined along x and y.
    pub link: [Link; 2],
    /// The platform line each direction replaces.
    pub facing: [Option<usize>; 4],
}

/// How neighbours along x and along y are joined: shared lines along x win over shared
/// anchors, shared anchors along y over shared lines; an axis with one platform has none.
fn links(spec: &FarmSpec) -> [Link; 2] {
    let link_x = if spec.cols > 1 {
        if spec.shared {
            Link::SharedLine
        } else if spec.shared_anchors {
            Link::SharedAnchor
        } else {
            Link::None
        }
    } else {
        Link::None
    };
    let link_y = if spec.rows > 1 {
        if spec.shared_anchors {
            Link::SharedAnchor
        } else if spec.shared {
            Link::SharedLine
        } else {
            Link::None
        }
    } else {
        Link::None
    };
    [link_x, link_y]
}

impl<'a> Layout<'a> {
    /// The plan of `spec`'s farm of `platform`: an error if it asks for buoys without shared
    /// lines or if the platform has no line to replace in a direction that is joined.
    pub fn new(spec: &'a FarmSpec, platform: &'a PlatformModel) -> Result<Layout<'a>, FarmError> {
        let [link_x, link_y] = links(spec);
        if spec.buoys && link_x != Link::SharedLine && link_y != Link::SharedLine {
            return Err(FarmError::BuoysWithoutSharedLines(
                if spec.rows * spec.cols == 1 {
                    NoSharedLines::SinglePlatform
                } else {
                    NoSharedLines::AnchorsAlongY
                },
            ));
        }
        // The facing lines each direction replaces.
        let mut facing: [Option<usize>; 4] = [None; 4];
        for (axis_link, dirs) in [(link_x, [EAST, WEST]), (link_y, [NORTH, SOUTH])] {
            if axis_link != Link::None {
                for d in dirs {
                    facing[d] = Some(platform.facing_line(d, &facing)?);
                }
            }
        }
        Ok(Layout {
            spec,
            platform,
            link: [link_x, link_y],
            facing,
        })
    }

    /// The water depth [m].
    pub fn depth(&self) -> f64 {
        self.platform.env.depth
    }
    /// The body reference points' grid coordinates (centred on the origin).
    pub fn reference(&self, row: usize, col: usize, spacing: f64) -> [f64; 3] {
        let x = (col as f64 - (self.spec.cols as f64 - 1.0) / 2.0) * spacing;
        let y = (row as f64 - (self.spec.rows as f64 - 1.0) / 2.0) * spacing;
        [r6(x), r6(y), r6(self.platform.reference_z)]
    }

    /// A platform node's position on the body at `reference`, as written.
    pub fn placed(&self, node: usize, reference: [f64; 3]) -> [f64; 3] {
        let p = self.platform.positions[node];
        [r6(p[0] + reference[0]), r6(p[1] + reference[1]), r6(p[2])]
    }

    /// The two directions of an axis: (from the lower body, from the upper body).
    pub fn directions(axis: GridAxis) -> (usize, usize) {
        match axis {
            GridAxis::X => (EAST, WEST),
            GridAxis::Y => (NORTH, SOUTH),
        }
    }

    /// The offset between neighbours along `axis` [m].
    pub fn step(axis: GridAxis, spacing: f64) -> [f64; 3] {
        match axis {
            GridAxis::X => [spacing, 0.0, 0.0],
            GridAxis::Y => [0.0, spacing, 0.0],
        }
    }

    /// The facing lines' fairleads of two neighbours along `axis` at `spacing`, relative to
    /// the lower body's reference point at the grid position of body 1 (so that every pair is
    /// sized with the coordinates it is written with, to rounding).
    pub fn facing_fairleads(
        &self,
        axis: GridAxis,
        spacing: f64,
    ) -> (usize, usize, [f64; 3], [f64; 3]) {
        let (da, db) = Self::directions(axis);
        let (ia, ib) = (self.facing[da].unwrap(), self.facing[db].unwrap());
        let ref_a = self.reference(0, 0, spacing);
        let s = Self::step(axis, spacing);
        let ref_b = [r6(ref_a[0] + s[0]), r6(ref_a[1] + s[1]), ref_a[2]];
        let pa = self.placed(self.platform.vessel_of(ia), ref_a);
        let pb = self.placed(self.platform.vessel_of(ib), ref_b);
        (ia, ib, pa, pb)
    }

    /// Where the anchor shared by the body at `ref_a` and its neighbour along `axis` is.
    pub fn shared_anchor_position(
        &self,
        axis: GridAxis,
        ref_a: [f64; 3],
        spacing: f64,
    ) -> [f64; 3] {
        let s = Self::step(axis, spacing);
        [
            r6(ref_a[0] + 0.5 * s[0]),
            r6(ref_a[1] + 0.5 * s[1]),
            -self.depth(),
        ]
    }

    /// The axes with shared lines.
    pub fn shared_axes(&self) -> Vec<GridAxis> {
        [GridAxis::X, GridAxis::Y]
            .into_iter()
            .zip(self.link)
            .filter(|(_, l)| *l == Link::SharedLine)
            .map(|(a, _)| a)
            .collect()
    }

    /// The smallest spacing at which facing fairleads are apart [m].
    pub fn min_spacing(&self) -> f64 {
        2.0 * self.platform.fairlead_radius() + 1.0
    }
}
