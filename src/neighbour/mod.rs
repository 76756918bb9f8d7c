//! Neighbour search: a cell list with a Verlet skin, producing a half pair list in CSR form.
//!
//! Contract (as between a broad and a narrow phase): the list may hold pairs that do not
//! touch, but it never misses a pair that touches while no particle has moved more than
//! half the skin since the list was built. Pairs are stored once, with `i < j`, row `i`
//! sorted by `j`; a transposed index gives, for each particle, the pairs in which it is the
//! second member, so forces can be gathered per particle in a fixed order without atomics.
//!
//! Periodic drums wrap the grid along z and test candidates with the minimum image.
//! Contact history lives in an array aligned with the pair list; [`NeighbourList::rebuild`]
//! carries each surviving pair's history over to its new slot.

mod contacts;

use rayon::prelude::*;

pub(crate) use contacts::ContactState;

use crate::geometry::{Aabb, Geometry};
use crate::math::{Vec3, vec3};

/// Particles per work item of the parallel build; fixed, so results never depend on the
/// number of threads.
const BUILD_CHUNK: usize = 512;

/// The body id of a particle in no rigid clump (a lone sphere).
pub const NO_BODY: u32 = u32::MAX;

/// A half neighbour list in CSR form, with its transpose and the reference positions used
/// by the rebuild criterion.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    skin: f64,
    /// `row_start[i]..row_start[i + 1]` indexes the pairs whose first member is `i`.
    row_start: Vec<u32>,
    /// First member of each pair.
    first: Vec<u32>,
    /// Second member of each pair (`> first`).
    second: Vec<u32>,
    /// Unwrapped positions at the last build, m.
    reference: Vec<Vec3>,
    builds: u64,
    // Scratch for the cell list, kept to avoid allocation.
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    // The rows of the list before the last rebuild, storage for the next one.
    spare_row_start: Vec<u32>,
    spare_second: Vec<u32>,
    /// The particle count and largest radius the grid is sized for, when they are not this
    /// list's own (a process of the `mpi` domain holds a part of the particles but must
    /// sort them on the whole run's grid).
    grid_hint: Option<(usize, f64)>,
}

/// The grid of a cell list.
#[derive(Debug, Clone, Copy)]
struct Grid {
    origin: Vec3,
    inv_size: Vec3,
    dims: [usize; 3],
    periodic_z: bool,
}

impl Grid {
    fn new(bounds: Aabb, min_size: f64, periodic_z: bool, max_cells: usize) -> Grid {
        let extent = bounds.max - bounds.min;
        let mut size = min_size;
        loop {
            let mut dims = [0usize; 3];
            for a in 0..3 {
                dims[a] = ((extent[a] / size).floor() as usize).max(1);
            }
            // Saturating: a huge container's first tries would overflow (and could wrap to
            // a small total that passes).
            let total = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
            if total <= max_cells.max(27) || (dims[0] == 1 && dims[1] == 1 && dims[2] == 1) {
                let inv_size = vec3(
                    dims[0] as f64 / extent.x.max(f64::MIN_POSITIVE),
                    dims[1] as f64 / extent.y.max(f64::MIN_POSITIVE),
                    dims[2] as f64 / extent.z.max(f64::MIN_POSITIVE),
                );
                return Grid { origin: bounds.min, inv_size, dims, periodic_z };
            }
            size *= 1.25;
        }
    }

    #[inline]
    fn coords(&self, x: &Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = ((x[a] - self.origin[a]) * self.inv_size[a]).floor();
            let d = self.dims[a] as f64;
            c[a] = if a == 2 && self.periodic_z {
                f.rem_euclid(d) as usize % self.dims[2]
            } else {
                f.clamp(0.0, d - 1.0) as usize
            };
        }
        c
    }

    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Neighbouring cell coordinates along axis `a` (deduplicated, wrapped on periodic z).
    fn around(&self, a: usize, c: usize, out: &mut [usize; 3]) -> usize {
        let n = self.dims[a];
        let mut k = 0;
        let lo = c as i64 - 1;
        for v in lo..=lo + 2 {
            let w = if a == 2 && self.periodic_z {
                v.rem_euclid(n as i64) as usize
            } else if v < 0 || v >= n as i64 {
                continue;
            } else {
                v as usize
            };
            if !out[..k].contains(&w) {
                out[k] = w;
                k += 1;
            }
        }
        k
    }
}

impl NeighbourList {
    /// An empty list with skin `skin` (m).
    pub fn new(skin: f64) -> Self {
        NeighbourList { skin, ..Default::default() }
    }

    /// The Verlet skin, m.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Number of pairs in the list.
    pub fn len(&self) -> usize {
        self.second.len()
    }

    /// True when the list holds no pairs.
    pub fn is_empty(&self) -> bool {
        self.second.is_empty()
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// The pairs `(i, j)`, `i < j`, in storage order.
    pub fn pairs(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.first.iter().copied().zip(self.second.iter().copied())
    }

    /// The first particle of every pair, in storage order (ascending: the list is in rows,
    /// compressed-sparse-row form).
    pub fn first(&self) -> &[u32] {
        &self.first
    }
    /// The second particle of every pair, in storage order (ascending within a row).
    pub fn second(&self) -> &[u32] {
        &self.second
    }
    /// Index of the first pair of row `i` (the number of pairs in rows `..i`; the total for
    /// `i = n`): row `i` holds the pairs `row_start(i)..row_start(i + 1)`, those whose first
    /// particle is `i`. Panics if `i` exceeds the particle count of the last build, or
    /// before the first build.
    #[inline(always)]
    pub fn row_start(&self, i: usize) -> usize {
        self.row_start[i] as usize
    }
    /// Unwrapped positions at the last build (m), or `None` before the first build.
    pub fn reference(&self) -> Option<&[Vec3]> {
        if self.builds == 0 { None } else { Some(&self.reference) }
    }

    /// Whether a particle has moved more than half the skin since the last build.
    pub fn needs_rebuild(&self, max_displacement2: f64) -> bool {
        max_displacement2 > 0.25 * self.skin * self.skin
    }

    /// Whether a particle has moved more than half of skin − `reach` since the last build:
    /// the test for a contact law that acts across gaps up to `reach` (m, below the skin),
    /// so that a pair not listed stays farther apart than the reach until the next build.
    pub fn needs_rebuild_within(&self, max_displacement2: f64, reach: f64) -> bool {
        let margin = self.skin - reach;
        max_displacement2 > 0.25 * margin * margin
    }

    /// Sorts particles into cells (counting sort) and returns the grid.
    fn sort_into_cells<G: Geometry>(&mut self, geometry: &G, positions: &[Vec3], radii: &[f64]) -> Grid {
        let n = positions.len();
        let r_max = radii.iter().copied().fold(0.0, f64::max);
        let (n_grid, r_max) = self.grid_hint.unwrap_or((n, r_max));
        let cutoff = 2.0 * r_max + self.skin;
        let bounds = geometry.bounds().unwrap_or_else(|| {
            let mut b = Aabb { min: Vec3::repeat(f64::INFINITY), max: Vec3::repeat(f64::NEG_INFINITY) };
            for x in positions {
                b.min = b.min.inf(x);
                b.max = b.max.sup(x);
            }
            if n == 0 {
                b = Aabb { min: Vec3::zeros(), max: Vec3::zeros() };
            }
            b
        });
        let grid = Grid::new(bounds, cutoff, geometry.period().is_some(), 4 * n_grid + 64);
        let ncell = grid.dims.iter().product::<usize>();
        self.cell_of.clear();
        self.cell_of.par_extend(positions.par_iter().with_min_len(1024).map(|x| grid.index(grid.coords(x)) as u32));
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.clear();
        self.sorted.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        grid
    }

    /// The particles' order by cell (z slab, then y, then x; ties in index order): entry `k`
    /// is the current index of the particle that should move to index `k`. Reordering the
    /// particles by it puts neighbours close in memory.
    pub(crate) fn cell_order<G: Geometry>(&mut self, geometry: &G, positions: &[Vec3], radii: &[f64]) -> Vec<u32> {
        self.sort_into_cells(geometry, positions, radii);
        self.sorted.clone()
    }

    /// Rebuilds the list for `positions` (wrapped), `unwrapped` (for the rebuild criterion)
    /// and `radii`, carrying each surviving pair's entry of `history` to its new slot (new
    /// pairs start from `H::default()`).
    pub fn rebuild<G: Geometry, H: Copy + Default + Send + Sync>(
        &mut self,
        geometry: &G,
        positions: &[Vec3],
        unwrapped: &[Vec3],
        radii: &[f64],
        history: &mut Vec<H>,
    ) {
        // Without a reordering no pair changes its first particle: nothing is reversed.
        self.rebuild_reordered(geometry, positions, unwrapped, radii, &[], history, &mut Vec::new(), None, |h| h)
    }

    /// As [`Self::rebuild`], after the particles were reordered: `previous[i]` is the index
    /// that particle `i` had when the list was last built. A pair whose particles came out
    /// in the other order (its first particle was its second) gets its history through
    /// `reversed` (the same contact seen from the other side: a spring changes sign). `spare` is storage for the history
    /// kept from one rebuild to the next (the new history is built in it, and it receives the
    /// old one's), like the list's own spare rows: a rebuild then allocates nothing once the
    /// list has reached its size, which keeps the allocator's heap from fragmenting.
    /// `bodies` (empty, or one per particle): the rigid clump of each particle, [`NO_BODY`]
    /// for none; two spheres of one clump are never listed.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn rebuild_reordered<G: Geometry, H: Copy + Default + Send + Sync>(
        &mut self,
        geometry: &G,
        positions: &[Vec3],
        unwrapped: &[Vec3],
        radii: &[f64],
        bodies: &[u32],
        history: &mut Vec<H>,
        spare: &mut Vec<H>,
        previous: Option<&[u32]>,
        reversed: impl Fn(H) -> H + Sync,
    ) {
        let n = positions.len();
        let grid = self.sort_into_cells(geometry, positions, radii);

        // Rows in parallel over fixed chunks of particles.
        let skin = self.skin;
        let (cell_of, cell_start, sorted) = (&self.cell_of, &self.cell_start, &self.sorted);
        // Particles already in cell order (the spatially sorted case): cell k holds the
        // indices cell_start[k]..cell_start[k + 1], so a row needs only the cells at or
        // after its own (a half stencil) and comes out sorted, with no test of j > i.
        // The x neighbours (consecutive, never wrapped) must stay in ascending order.
        let ordered = cell_of.windows(2).all(|w| w[0] <= w[1]);
        let max_occupancy = cell_start.windows(2).map(|w| (w[1] - w[0]) as usize).max().unwrap_or(0);
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BUILD_CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let lo = chunk * BUILD_CHUNK;
                let hi = (lo + BUILD_CHUNK).min(n);
                let mut counts = Vec::with_capacity(hi - lo);
                let mut partners = Vec::with_capacity(4 * (hi - lo));
                let mut cand: Vec<u32> = vec![0; 27 * max_occupancy];
                for i in lo..hi {
                    let xi = positions[i];
                    let ri = radii[i];
                    let c = cell_of[i] as usize;
                    let cc = [c % grid.dims[0], (c / grid.dims[0]) % grid.dims[1], c / (grid.dims[0] * grid.dims[1])];
                    let (mut ax, mut ay, mut az) = ([0; 3], [0; 3], [0; 3]);
                    let nx = grid.around(0, cc[0], &mut ax);
                    let ny = grid.around(1, cc[1], &mut ay);
                    let nz = grid.around(2, cc[2], &mut az);
                    // Ascending cell index (z wraps on periodic drums).
                    az[..nz].sort_unstable();
                    let mut len = 0;
                    if ordered {
                        // The x neighbours of a (y, z) row of cells are consecutive cells, and
                        // so one run of particles; rows before the particle's own are skipped.
                        let own_row = cc[2] * grid.dims[1] + cc[1];
                        for &z in &az[..nz] {
                            for &y in &ay[..ny] {
                                let row = z * grid.dims[1] + y;
                                if row < own_row {
                                    continue;
                                }
                                let start = cell_start[grid.index([ax[0], y, z])] as usize;
                                let end = cell_start[grid.index([ax[nx - 1], y, z]) + 1] as usize;
                                let from = if row == own_row { i + 1 } else { start };
                                for j in from..end {
                                    let d = geometry.min_image(xi - positions[j]);
                                    let reach = ri + radii[j] + skin;
                                    // Write always, keep when within reach (no branch).
                                    cand[len] = j as u32;
                                    len += usize::from(d.norm_squared() < reach * reach);
                                }
                            }
                        }
                    } else {
                        for &z in &az[..nz] {
                            for &y in &ay[..ny] {
                                for &x in &ax[..nx] {
                                    let cell = grid.index([x, y, z]);
                                    let (start, end) = (cell_start[cell] as usize, cell_start[cell + 1] as usize);
                                    for &j in &sorted[start..end] {
                                        if (j as usize) <= i {
                                            continue;
                                        }
                                        let d = geometry.min_image(xi - positions[j as usize]);
                                        let reach = ri + radii[j as usize] + skin;
                                        cand[len] = j;
                                        len += usize::from(d.norm_squared() < reach * reach);
                                    }
                                }
                            }
                        }
                    }
                    // Spheres of one rigid clump never meet: their pairs are dropped (the row
                    // stays ascending).
                    if let Some(&b) = bodies.get(i)
                        && b != NO_BODY
                    {
                        let mut kept = 0;
                        for k in 0..len {
                            let j = cand[k];
                            cand[kept] = j;
                            kept += usize::from(bodies[j as usize] != b);
                        }
                        len = kept;
                    }
                    let row = &mut cand[..len];
                    if !ordered {
                        row.sort_unstable();
                    }
                    debug_assert!(row.windows(2).all(|w| w[0] < w[1]), "row {i} not ascending");
                    counts.push(len as u32);
                    partners.extend_from_slice(row);
                }
                (counts, partners)
            })
            .collect();

        // Assemble the CSR arrays in parallel over the chunks (each writes its own slices at
        // offsets fixed by the chunk sizes), carrying each surviving pair's history over.
        let old_row_start = std::mem::replace(&mut self.row_start, std::mem::take(&mut self.spare_row_start));
        let old_second = std::mem::replace(&mut self.second, std::mem::take(&mut self.spare_second));
        let old_history = std::mem::replace(history, std::mem::take(spare));
        let old_n = old_row_start.len().saturating_sub(1);
        let mut offsets = Vec::with_capacity(chunks.len() + 1);
        offsets.push(0usize);
        for c in &chunks {
            offsets.push(offsets[offsets.len() - 1] + c.1.len());
        }
        let total = offsets[chunks.len()];
        self.row_start.clear();
        self.row_start.resize(n + 1, 0);
        self.first.clear();
        self.first.resize(total, 0);
        self.second.clear();
        self.second.resize(total, 0);
        history.clear();
        history.resize(total, H::default());
        // History of the pair (i, j) (new indices) from the previous list.
        let lookup = |i: usize, j: u32, merge_at: &mut usize, row_end: usize| -> H {
            match previous {
                None => {
                    // Same order as before: old and new rows are both sorted, merge them.
                    while *merge_at < row_end && old_second[*merge_at] < j {
                        *merge_at += 1;
                    }
                    if *merge_at < row_end && old_second[*merge_at] == j {
                        old_history[*merge_at]
                    } else {
                        H::default()
                    }
                }
                Some(prev) => {
                    let (pi, pj) = (prev[i], prev[j as usize]);
                    let (a, b) = (pi.min(pj), pi.max(pj));
                    if (a as usize) >= old_n {
                        return H::default();
                    }
                    let lo = old_row_start[a as usize] as usize;
                    let hi = old_row_start[a as usize + 1] as usize;
                    match old_second[lo..hi].binary_search(&b) {
                        // The old pair was (j, i): its history is j's.
                        Ok(o) if pi > pj => reversed(old_history[lo + o]),
                        Ok(o) => old_history[lo + o],
                        Err(_) => H::default(),
                    }
                }
            }
        };
        let mut work = Vec::with_capacity(chunks.len());
        {
            let mut rs_rest: &mut [u32] = &mut self.row_start[1..];
            let mut f_rest: &mut [u32] = &mut self.first;
            let mut s_rest: &mut [u32] = &mut self.second;
            let mut h_rest: &mut [H] = history;
            for (c, (counts, partners)) in chunks.iter().enumerate() {
                let (rs, t) = std::mem::take(&mut rs_rest).split_at_mut(counts.len());
                rs_rest = t;
                let (f, t) = std::mem::take(&mut f_rest).split_at_mut(partners.len());
                f_rest = t;
                let (sec, t) = std::mem::take(&mut s_rest).split_at_mut(partners.len());
                s_rest = t;
                let (h, t) = std::mem::take(&mut h_rest).split_at_mut(partners.len());
                h_rest = t;
                work.push((c, counts, partners, rs, f, sec, h));
            }
        }
        work.into_par_iter().for_each(|(c, counts, partners, rs, f, sec, h)| {
            let mut at = 0usize;
            for (r, &cnt) in counts.iter().enumerate() {
                let i = c * BUILD_CHUNK + r;
                let (mut merge_at, row_end) =
                    if i < old_n { (old_row_start[i] as usize, old_row_start[i + 1] as usize) } else { (0, 0) };
                for q in at..at + cnt as usize {
                    let j = partners[q];
                    h[q] = lookup(i, j, &mut merge_at, row_end);
                    f[q] = i as u32;
                    sec[q] = j;
                }
                at += cnt as usize;
                rs[r] = (offsets[c] + at) as u32;
            }
        });

        self.reference.clear();
        self.reference.extend_from_slice(unwrapped);
        // Checked by the engine before it builds (an error at the limit); a list built
        // directly cannot reach 2^64 builds, and would stay there rather than wrap.
        self.builds = self.builds.saturating_add(1);
        // The old rows and history become the spares of the next rebuild.
        (self.spare_row_start, self.spare_second, *spare) = (old_row_start, old_second, old_history);
    }

    /// Sizes the cell grid for `n` particles of largest radius `r_max` instead of the
    /// particles given to each build (see [`Self::cell_layers`]).
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn set_grid_hint(&mut self, n: usize, r_max: f64) {
        self.grid_hint = Some((n, r_max));
    }

    /// The cell grid's layers along z as the builds use them: `(layers, cells per layer)`,
    /// for `n` particles of largest radius `r_max` (or the grid hint) in `geometry` (which
    /// must have bounds). Layer `k` holds the cells `k · per_layer .. (k + 1) · per_layer`,
    /// so particles sorted by cell are sorted by layer.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn cell_layers<G: Geometry>(&self, geometry: &G, n: usize, r_max: f64) -> Option<(usize, usize)> {
        let (n, r_max) = self.grid_hint.unwrap_or((n, r_max));
        let bounds = geometry.bounds()?;
        let grid = Grid::new(bounds, 2.0 * r_max + self.skin, geometry.period().is_some(), 4 * n + 64);
        Some((grid.dims[2], grid.dims[0] * grid.dims[1]))
    }

    /// The cell index of each position on the grid of the last [`Self::cell_order`] or build.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn cells(&self) -> &[u32] {
        &self.cell_of
    }

    /// A list from its parts (pairs in CSR form, `i < j`, rows sorted; reference positions),
    /// as [`Self::load`] would read them.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn from_parts(
        skin: f64,
        builds: u64,
        row_start: Vec<u32>,
        first: Vec<u32>,
        second: Vec<u32>,
        reference: Vec<Vec3>,
    ) -> Self {
        NeighbourList { skin, row_start, first, second, reference, builds, ..Default::default() }
    }

    /// The grid hint, if any (see [`Self::set_grid_hint`]).
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn grid_hint(&self) -> Option<(usize, f64)> {
        self.grid_hint
    }

    /// Writes the list (skin, pairs, reference positions, build count) to a checkpoint.
    pub(crate) fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.f64(self.skin);
        w.u64(self.builds);
        w.u32s(&self.row_start);
        w.u32s(&self.first);
        w.u32s(&self.second);
        w.vecs(&self.reference);
    }

    /// Reads a list written by [`Self::save`] for `n` particles.
    pub(crate) fn load(&mut self, r: &mut crate::checkpoint::Reader<'_>, n: usize) -> crate::error::Result<()> {
        let skin = r.f64()?;
        if skin != self.skin {
            return Err(crate::error::Error::checkpoint(format!("skin {skin} m, the simulation has {} m", self.skin)));
        }
        let builds = r.u64()?;
        if builds >= crate::limits::MAX_BUILDS {
            return Err(crate::error::Error::CheckpointValue {
                id: None,
                field: "neighbour-list build count",
                value: builds as f64,
                range: "[0, 2^53) (limits::MAX_BUILDS, the step count's limit; a run builds once in tens of steps)"
                    .into(),
            });
        }
        let row_start = if builds == 0 { r.u32s(None, "row starts")? } else { r.u32s(Some(n + 1), "row starts")? };
        let first = r.u32s(None, "pairs")?;
        let second = r.u32s(Some(first.len()), "pairs")?;
        let reference = if builds == 0 { r.vecs(None, "reference")? } else { r.vecs(Some(n), "reference")? };
        // CSR as the builds make it: rows from slot 0 to the last pair, each slot in the row
        // of its first particle, each row's partners strictly increasing (the carry-over of
        // springs merges sorted rows). A list that broke any of these lost contacts silently
        // or panicked in the force pass.
        let ok = first.iter().zip(&second).all(|(&i, &j)| i < j && (j as usize) < n)
            && row_start.first().is_none_or(|&s| s == 0)
            && row_start.windows(2).all(|w| w[0] <= w[1])
            && row_start.last().map_or(first.is_empty(), |&e| e as usize == first.len())
            && row_start.windows(2).enumerate().all(|(i, w)| {
                let row = w[0] as usize..w[1] as usize;
                first[row.clone()].iter().all(|&f| f as usize == i) && second[row].windows(2).all(|p| p[0] < p[1])
            });
        if !ok {
            return Err(crate::error::Error::checkpoint("inconsistent pair list"));
        }
        *self = NeighbourList { skin, row_start, first, second, reference, builds, ..Default::default() };
        Ok(())
    }

    /// Approximate heap memory held by the list, bytes.
    pub fn memory_bytes(&self) -> usize {
        4 * (self.row_start.capacity()
            + self.first.capacity()
            + self.second.capacity()
            + self.cell_of.capacity()
            + self.cell_start.capacity()
            + self.sorted.capacity()
            + self.spare_row_start.capacity()
            + self.spare_second.capacity())
            + 24 * self.reference.capacity()
    }
}

/// Reference O(N²) search: every pair `(i, j)`, `i < j`, whose (minimum-image) gap is below
/// `skin`. For tests of the cell list.
pub fn brute_force_pairs<G: Geometry>(geometry: &G, positions: &[Vec3], radii: &[f64], skin: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let d = geometry.min_image(positions[i] - positions[j]);
            let reach = radii[i] + radii[j] + skin;
            if d.norm_squared() < reach * reach {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests;
