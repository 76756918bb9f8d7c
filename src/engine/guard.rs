//! The overlap guard: a contact deeper than a set fraction of the smaller radius stops the
//! run with an error that names both bodies. The kernels only flag such a contact (a cheap
//! comparison per contact); the culprit is searched here, on failure only, from the state
//! the forces saw.

use super::Shared;
use crate::geometry::{Geometry, WallId};
use crate::math::Vec3;

/// Worst overlap seen in one force evaluation: overlap / radius, particle index, other.
#[derive(Debug, Clone, Copy)]
pub(super) struct Worst {
    pub(super) i: usize,
    pub(super) other: Other,
    pub(super) overlap: f64,
    pub(super) radius: f64,
}

/// What particle `i` of a [`Worst`] overlaps.
#[derive(Debug, Clone, Copy)]
pub(super) enum Other {
    None,
    Particle(usize),
    Wall(WallId),
}

impl Worst {
    pub(super) const NONE: Worst = Worst { i: usize::MAX, other: Other::None, overlap: 0.0, radius: 1.0 };
    /// Pair (i, j) at separation `d` (minimum image), or `NONE` when apart.
    #[inline]
    pub(super) fn pair(i: usize, j: usize, ri: f64, rj: f64, d: Vec3) -> Worst {
        let overlap = ri + rj - d.norm();
        if overlap > 0.0 { Worst { i, other: Other::Particle(j), overlap, radius: ri.min(rj) } } else { Worst::NONE }
    }
    /// Deterministic maximum of overlap / radius (compared without dividing): the larger
    /// ratio wins, ties go to the lower index.
    #[inline(always)]
    pub(super) fn max(a: Worst, b: Worst) -> Worst {
        let (lhs, rhs) = (b.overlap * a.radius, a.overlap * b.radius);
        if lhs > rhs || (lhs == rhs && b.i < a.i) { b } else { a }
    }
}

/// The deepest contact of block `b` (its own pairs and its particles' walls); `x` holds the
/// block's positions.
pub(super) fn culprit<L, G: Geometry>(s: &Shared<'_, L, G>, b: usize, x: &[Vec3]) -> Worst {
    let (lo, hi) = (s.blocks[b].0 as usize, s.blocks[b].1 as usize);
    let (first, second, radii) = (s.first, s.second, s.radii);
    let mut worst = Worst::NONE;
    for k in s.pair_range(b) {
        let (i, j) = (first[k] as usize, second[k] as usize);
        if j < hi {
            let d = s.geometry.min_image(x[i - lo] - x[j - lo]);
            worst = Worst::max(worst, Worst::pair(i, j, radii[i], radii[j], d));
        }
    }
    for i in lo..hi {
        let r = radii[i];
        s.geometry.wall_contacts(&x[i - lo], r, &s.clock, |c| {
            worst = Worst::max(worst, Worst { i, other: Other::Wall(c.wall), overlap: c.overlap, radius: r });
        });
    }
    worst
}
