//! The builder's check of the initial state for overlapping particles, in O(N) memory: a
//! cell list held as one sorted array of (cell, particle), 16 bytes per particle.

use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::math::Vec3;
use crate::particles::Particles;

/// Refuses two particles that overlap by more than `max_fraction` × the smaller radius,
/// naming both (the first particle, by index, with such a partner; its first partner by
/// cell and index). Cells at least the largest diameter wide (periodic along z where the
/// geometry is), each particle's cell key and index sorted together: 16 bytes per particle
/// and O(N log N) time, where a hash map of cells took over 80 (it failed to allocate
/// 1.6 GB for 2e7 particles).
pub(crate) fn check_initial_overlaps<G: Geometry>(geometry: &G, p: &Particles, max_fraction: f64) -> Result<()> {
    let n = p.len();
    let r_max = p.radii.iter().copied().fold(0.0, f64::max);
    if n < 2 || !(r_max > 0.0 && r_max.is_finite()) {
        return Ok(());
    }
    let grid = Grid::new(geometry, &p.positions, 2.0 * r_max);
    let mut sorted: Vec<(u64, u32)> = p.positions.iter().enumerate().map(|(i, x)| (grid.key(x), i as u32)).collect();
    sorted.sort_unstable();
    let mut around: Vec<u64> = Vec::with_capacity(27);
    for i in 0..n {
        let c = grid.cell(&p.positions[i]);
        around.clear();
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                for dz in -1..=1i64 {
                    if let Some(k) = grid.neighbour_key(c, [dx, dy, dz])
                        && !around.contains(&k)
                    {
                        around.push(k);
                    }
                }
            }
        }
        for &k in &around {
            let start = sorted.partition_point(|&(key, _)| key < k);
            for &(key, j) in &sorted[start..] {
                if key != k {
                    break;
                }
                let j = j as usize;
                // Spheres of one clump overlap by design and never meet.
                if j <= i || (p.bodies[i] != crate::neighbour::NO_BODY && p.bodies[i] == p.bodies[j]) {
                    continue;
                }
                let d = geometry.min_image(p.positions[i] - p.positions[j]).norm();
                let overlap = p.radii[i] + p.radii[j] - d;
                let radius = p.radii[i].min(p.radii[j]);
                if overlap > max_fraction * radius {
                    let (a, b) = (p.ids[i].min(p.ids[j]), p.ids[i].max(p.ids[j]));
                    return Err(Error::InitialOverlap { id: a, other: b, overlap, radius, max_fraction });
                }
            }
        }
    }
    Ok(())
}

/// A grid of cells over the particles' bounding box, numbered x-fastest in one `u64`.
struct Grid {
    /// Lowest corner, m.
    lo: Vec3,
    /// Cell size along x, y and z, m.
    size: [f64; 3],
    /// Cells along each axis.
    dims: [u64; 3],
    /// Along z: periodic (cells wrap).
    periodic: bool,
}

impl Grid {
    /// Cells at least `cell` wide over `positions` (a whole number of them per period along
    /// a periodic z), widened until their count fits a `u64`.
    fn new<G: Geometry>(geometry: &G, positions: &[Vec3], cell: f64) -> Self {
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for x in positions {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let mut cell = cell;
        loop {
            let mut size = [cell; 3];
            let mut dims = [0u64; 3];
            for a in 0..3 {
                dims[a] = (((hi[a] - lo[a]) / cell).floor() + 1.0).max(1.0) as u64;
            }
            let period = geometry.period();
            if let Some(l) = period {
                let nz = ((l / cell).floor() as u64).max(1);
                dims[2] = nz;
                size[2] = l / nz as f64;
                lo.z = 0.0;
            }
            let fits = dims.iter().try_fold(1u64, |acc, &d| acc.checked_mul(d)).is_some();
            if fits {
                return Grid { lo, size, dims, periodic: period.is_some() };
            }
            cell *= 2.0;
        }
    }

    /// The cell of `x`, per axis.
    fn cell(&self, x: &Vec3) -> [i64; 3] {
        let mut c = [0i64; 3];
        for a in 0..3 {
            c[a] = ((x[a] - self.lo[a]) / self.size[a]).floor() as i64;
        }
        if self.periodic {
            c[2] = c[2].rem_euclid(self.dims[2] as i64);
        }
        c
    }

    /// The key of the cell `c + d`, `None` outside the grid (no particle is there).
    fn neighbour_key(&self, c: [i64; 3], d: [i64; 3]) -> Option<u64> {
        let mut k = [0u64; 3];
        for a in 0..3 {
            let mut v = c[a] + d[a];
            if a == 2 && self.periodic {
                v = v.rem_euclid(self.dims[2] as i64);
            }
            if v < 0 || v as u64 >= self.dims[a] {
                return None;
            }
            k[a] = v as u64;
        }
        Some(k[0] + self.dims[0] * (k[1] + self.dims[1] * k[2]))
    }

    /// The key of the cell of `x`.
    fn key(&self, x: &Vec3) -> u64 {
        let c = self.cell(x);
        let k = |a: usize| (c[a].max(0) as u64).min(self.dims[a] - 1);
        k(0) + self.dims[0] * (k(1) + self.dims[1] * k(2))
    }
}
