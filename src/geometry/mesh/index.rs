//! The mesh's grid index and its sphere query: the triangles a sphere touches, each at its
//! closest feature (face, edge or vertex), with the contacts that repeat one another across
//! shared edges and vertices left out.

use super::TriangleMesh;
use crate::math::Vec3;

/// Most cells a mesh's grid may have (a bit per cell, and a 4-byte count per cell while
/// the grid is built).
const MAX_CELLS: usize = 1 << 23;

/// Most contacts one sphere may have with one mesh in one evaluation; beyond, the deepest
/// are kept (a sphere overlapping more than this many triangles at once needs triangles far
/// smaller than the overlap's footprint).
pub(super) const MAX_HITS: usize = 32;

/// Where on its triangle a contact lies: the face's interior (or its boundary, for a centre
/// whose projection falls there), an edge (vertex indices, lower first) or a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Feature {
    /// The face.
    Face,
    /// The edge between two vertices, the lower index first.
    Edge(u32, u32),
    /// A vertex.
    Vertex(u32),
}

/// One sphere–triangle contact, in the mesh's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Hit {
    /// The triangle.
    pub tri: u32,
    /// Its feature the contact lies on.
    pub feature: Feature,
    /// The triangle's point closest to the centre, m.
    pub point: Vec3,
    /// Unit normal from the triangle into the sphere.
    pub normal: Vec3,
    /// Distance from the centre to `point`, m (< the sphere's radius).
    pub dist: f64,
}

/// A triangle as the query needs it, the plane test's data first: a corner, the unit
/// normal, the two dual vectors whose dot products with x − a are the barycentric weights
/// of the corners b and c, the distances from the corners to their opposite edges, and the
/// vertex indices.
#[derive(Debug, Clone, PartialEq)]
#[repr(C)]
struct Tri {
    a: Vec3,
    n: Vec3,
    g0: Vec3,
    g1: Vec3,
    /// Distances from the corners a, b, c to their opposite edges, m: a barycentric weight
    /// λ < 0 puts the projection at least −λ times that outside the edge.
    alt: [f64; 3],
    v: [u32; 3],
}

/// The triangles and a uniform grid over their box grown by `pad`: each cell lists the
/// triangles that come within `pad` of it along every axis (compressed rows), so that a
/// sphere of radius up to `pad` needs the one cell its centre is in.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Index {
    tris: Vec<Tri>,
    vertices: Vec<Vec3>,
    origin: Vec3,
    inv_h: f64,
    pad: f64,
    dims: [usize; 3],
    /// A bit per cell, set where the cell lists a triangle (most cells of a drum are empty).
    occupied: Vec<u64>,
    /// The occupied cells before each word of `occupied`.
    rank: Vec<u32>,
    /// Where each occupied cell's triangles start in `items` (and one past the last).
    start: Vec<u32>,
    items: Vec<u32>,
    /// The smooth patch of each triangle: a sphere meets a patch once, at its deepest.
    patch: Vec<u16>,
}

/// The hits of one query, at most [`MAX_HITS`].
struct Hits {
    hits: [Hit; MAX_HITS],
    len: usize,
}

impl Hits {
    fn new() -> Self {
        let none = Hit { tri: 0, feature: Feature::Face, point: Vec3::zeros(), normal: Vec3::zeros(), dist: 0.0 };
        Hits { hits: [none; MAX_HITS], len: 0 }
    }

    fn as_slice(&self) -> &[Hit] {
        &self.hits[..self.len]
    }

    fn contains(&self, tri: u32) -> bool {
        self.as_slice().iter().any(|h| h.tri == tri)
    }

    /// Adds `h`; when full, it replaces the farthest hit if it is nearer (ties: the lower
    /// triangle stays).
    fn push(&mut self, h: Hit) {
        if self.len < MAX_HITS {
            self.hits[self.len] = h;
            self.len += 1;
            return;
        }
        let (k, far) = self.hits.iter().enumerate().fold((0, &self.hits[0]), |a, b| {
            if b.1.dist > a.1.dist || (b.1.dist == a.1.dist && b.1.tri > a.1.tri) { b } else { a }
        });
        if h.dist < far.dist || (h.dist == far.dist && h.tri < far.tri) {
            self.hits[k] = h;
        }
    }
}

impl Index {
    /// The index of `mesh` for spheres up to radius `pad` (m; 0 for a grid of cells about a
    /// triangle's size, any sphere then visiting the cells its box meets).
    pub(crate) fn new(mesh: &TriangleMesh, pad: f64, patch: Vec<u16>) -> Self {
        let vertices = mesh.vertices().to_vec();
        let tris: Vec<Tri> = mesh
            .triangles()
            .iter()
            .map(|&v| {
                let [a, b, c] = v.map(|i| vertices[i as usize]);
                let (e0, e1) = (b - a, c - a);
                let cross = e0.cross(&e1);
                let (n, twice_area) = (cross.normalize(), cross.norm());
                let (d00, d01, d11) = (e0.dot(&e0), e0.dot(&e1), e1.dot(&e1));
                let inv_den = 1.0 / (d00 * d11 - d01 * d01);
                let (g0, g1) = ((d11 * e0 - d01 * e1) * inv_den, (d00 * e1 - d01 * e0) * inv_den);
                let alt = [(c - b).norm(), (c - a).norm(), (b - a).norm()].map(|l| twice_area / l);
                Tri { a, n, g0, g1, alt, v }
            })
            .collect();
        let b = mesh.bounds();
        let pad = if pad.is_finite() && pad > 0.0 { pad } else { 0.0 };
        let (lo, hi) = (b.min.add_scalar(-pad), b.max.add_scalar(pad));
        let extent = hi - lo;
        // Cells of the pad, or (no pad) about the size of a typical triangle; at most
        // MAX_CELLS of them.
        let mut sizes: Vec<f64> = (0..tris.len())
            .map(|t| {
                let [p, q, r] = mesh.corners(t);
                (p.sup(&q).sup(&r) - p.inf(&q).inf(&r)).max()
            })
            .collect();
        sizes.sort_by(f64::total_cmp);
        let mut h = if pad > 0.0 { pad } else { sizes[sizes.len() / 2] }.max(extent.max() * 1e-6);
        let dims = loop {
            let d = [0, 1, 2].map(|k| (extent[k] / h).floor() as usize + 1);
            if d.iter().try_fold(1usize, |a, &x| a.checked_mul(x)).is_some_and(|c| c <= MAX_CELLS) {
                break d;
            }
            h *= 1.25;
        };
        let inv_h = 1.0 / h;
        let mut index = Index {
            tris,
            vertices,
            origin: lo,
            inv_h,
            pad,
            dims,
            occupied: Vec::new(),
            rank: Vec::new(),
            start: Vec::new(),
            items: Vec::new(),
            patch,
        };
        let cells = dims[0] * dims[1] * dims[2];
        // A triangle is listed in a cell when its box, grown by the pad, meets the cell, and
        // its plane meets the cell grown by the pad (the separating-axis test on the normal).
        let lists = |t: usize, c: [usize; 3]| {
            let tri = &index.tris[t];
            let centre = Vec3::from_fn(|k, _| lo[k] + (c[k] as f64 + 0.5) * h);
            let radius: f64 = (0..3).map(|k| (0.5 * h + pad) * tri.n[k].abs()).sum();
            tri.n.dot(&(centre - tri.a)).abs() <= radius * (1.0 + 1e-12)
        };
        let ranges: Vec<_> = (0..index.tris.len())
            .map(|t| {
                let [p, q, r] = mesh.corners(t);
                index.cell_range(&p.inf(&q).inf(&r).add_scalar(-pad), &p.sup(&q).sup(&r).add_scalar(pad))
            })
            .collect();
        let mut count = vec![0u32; cells + 1];
        for (t, rg) in ranges.iter().enumerate() {
            index.each_cell(rg, |c, at| {
                if lists(t, at) {
                    count[c + 1] += 1;
                }
            });
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[cells] as usize];
        for (t, rg) in ranges.iter().enumerate() {
            index.each_cell(rg, |c, at| {
                if lists(t, at) {
                    items[fill[c] as usize] = t as u32;
                    fill[c] += 1;
                }
            });
        }
        // Only the occupied cells keep a start: the grid costs about a bit per cell.
        let mut occupied = vec![0u64; cells.div_ceil(64)];
        let mut rank = vec![0u32; occupied.len()];
        let mut start = Vec::new();
        for c in 0..cells {
            if c % 64 == 0 {
                rank[c / 64] = start.len() as u32;
            }
            if count[c + 1] > count[c] {
                occupied[c / 64] |= 1 << (c % 64);
                start.push(count[c]);
            }
        }
        start.push(count[cells]);
        (index.occupied, index.rank, index.start, index.items) = (occupied, rank, start, items);
        index
    }

    /// The triangles cell `c` lists.
    #[inline(always)]
    fn items_of(&self, c: usize) -> &[u32] {
        let (word, bit) = (self.occupied[c / 64], c % 64);
        if word & (1 << bit) == 0 {
            return &[];
        }
        let k = (self.rank[c / 64] + (word & ((1u64 << bit) - 1)).count_ones()) as usize;
        &self.items[self.start[k] as usize..self.start[k + 1] as usize]
    }

    /// The pad the grid was built for, m.
    pub(crate) fn pad(&self) -> f64 {
        self.pad
    }

    /// The cells `[lo, hi]` per axis that the box `min..max` meets, clamped to the grid;
    /// `None` when the box misses the grid.
    fn cell_range(&self, min: &Vec3, max: &Vec3) -> Option<[(usize, usize); 3]> {
        let mut out = [(0, 0); 3];
        for k in 0..3 {
            let lo = ((min[k] - self.origin[k]) * self.inv_h).floor();
            let hi = ((max[k] - self.origin[k]) * self.inv_h).floor();
            let top = (self.dims[k] - 1) as f64;
            if !(hi >= 0.0 && lo <= top) {
                return None;
            }
            out[k] = (lo.max(0.0) as usize, hi.min(top) as usize);
        }
        Some(out)
    }

    /// Calls `f` with each cell of `range`: its index and its place (x, y, z).
    #[inline(always)]
    fn each_cell(&self, range: &Option<[(usize, usize); 3]>, mut f: impl FnMut(usize, [usize; 3])) {
        let Some([(x0, x1), (y0, y1), (z0, z1)]) = *range else { return };
        for z in z0..=z1 {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    f((z * self.dims[1] + y) * self.dims[0] + x, [x, y, z]);
                }
            }
        }
    }

    /// Every hit of the sphere, triangle by triangle without the grid, after the same rule:
    /// what [`Index::query`] must find.
    #[cfg(test)]
    pub(super) fn query_all(&self, x: &Vec3, r: f64) -> Vec<Hit> {
        let mut out = Hits::new();
        for t in 0..self.tris.len() as u32 {
            if let Some(h) = self.hit(t, x, r) {
                out.push(h);
            }
        }
        self.reduce(&mut out, r);
        out.as_slice().to_vec()
    }

    /// Calls `f` with each contact of a sphere of radius `r` centred at `x` (the mesh's
    /// frame), in triangle order, after the closest-feature rule ([`Index::reduce`]). A
    /// sphere in empty cells costs a few loads; the list of hits is set up at the first.
    #[inline]
    pub(crate) fn query(&self, x: &Vec3, r: f64, mut f: impl FnMut(&Hit)) {
        if r <= self.pad {
            // The one cell of the centre; most spheres touch one triangle, or none.
            let Some(c) = self.cell_of(x) else { return };
            let (mut first, mut more): (Option<Hit>, Option<Hits>) = (None, None);
            for &t in self.items_of(c) {
                if let Some(h) = self.hit(t, x, r) {
                    match (&mut more, first) {
                        (Some(m), _) => m.push(h),
                        (None, None) => first = Some(h),
                        (None, Some(h0)) => {
                            let mut m = Hits::new();
                            m.push(h0);
                            m.push(h);
                            more = Some(m);
                        }
                    }
                }
            }
            match more {
                Some(m) => self.finish(m, r, f),
                None => {
                    if let Some(h) = first {
                        f(&h);
                    }
                }
            }
            return;
        }
        // The cells within r − pad of the centre along each axis.
        let reach = r - self.pad;
        let range = self.cell_range(&x.add_scalar(-reach), &x.add_scalar(reach));
        let mut out: Option<Hits> = None;
        self.each_cell(&range, |c, _| {
            for &t in self.items_of(c) {
                if !out.as_ref().is_some_and(|o| o.contains(t))
                    && let Some(h) = self.hit(t, x, r)
                {
                    out.get_or_insert_with(Hits::new).push(h);
                }
            }
        });
        if let Some(out) = out {
            self.finish(out, r, f);
        }
    }

    /// The cell holding `x`, or `None` outside the grid.
    #[inline(always)]
    fn cell_of(&self, x: &Vec3) -> Option<usize> {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let i = ((x[k] - self.origin[k]) * self.inv_h).floor();
            if !(i >= 0.0 && i < self.dims[k] as f64) {
                return None;
            }
            c[k] = i as usize;
        }
        Some((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0])
    }

    /// Sorts the hits by triangle, applies the closest-feature rule and hands them to `f`.
    fn finish(&self, mut out: Hits, r: f64, mut f: impl FnMut(&Hit)) {
        if out.len > 1 {
            out.hits[..out.len].sort_by_key(|h| h.tri);
            self.reduce(&mut out, r);
        }
        for h in out.as_slice() {
            f(h);
        }
    }

    /// The contact of triangle `t` with the sphere, if they touch.
    #[inline(always)]
    fn hit(&self, t: u32, x: &Vec3, r: f64) -> Option<Hit> {
        let tri = &self.tris[t as usize];
        let ax = x - tri.a;
        let s = tri.n.dot(&ax);
        // (NaN fails every test below: no contact.)
        if s.abs() >= r || s.is_nan() {
            return None;
        }
        let (v, w) = (ax.dot(&tri.g0), ax.dot(&tri.g1));
        let u = 1.0 - v - w;
        if v >= 0.0 && w >= 0.0 && u >= 0.0 {
            let normal = if s >= 0.0 { tri.n } else { -tri.n };
            return Some(Hit { tri: t, feature: Feature::Face, point: x - s * tri.n, normal, dist: s.abs() });
        }
        // Outside the face, and at least `out` from it in its plane: too far for most
        // neighbours of the triangle touched.
        let out = (-u * tri.alt[0]).max(-v * tri.alt[1]).max(-w * tri.alt[2]);
        if s * s + out * out >= r * r * (1.0 + 1e-9) || out.is_nan() {
            return None;
        }
        // The nearest point of the three edges, each computed from its lower vertex (so that
        // two triangles sharing it find the same bits).
        let mut best: Option<(f64, Vec3, Feature)> = None;
        for k in 0..3 {
            let (i, j) = (tri.v[k], tri.v[(k + 1) % 3]);
            let (lo, hi) = if i < j { (i, j) } else { (j, i) };
            let (p0, p1) = (self.vertices[lo as usize], self.vertices[hi as usize]);
            let d = p1 - p0;
            let u = (x - p0).dot(&d) / d.dot(&d);
            let (q, f) = if u <= 0.0 {
                (p0, Feature::Vertex(lo))
            } else if u >= 1.0 {
                (p1, Feature::Vertex(hi))
            } else {
                (p0 + u * d, Feature::Edge(lo, hi))
            };
            let d2 = (x - q).norm_squared();
            if best.is_none_or(|b| d2 < b.0) {
                best = Some((d2, q, f));
            }
        }
        let (d2, point, feature) = best?;
        if d2 >= r * r || d2.is_nan() {
            return None;
        }
        let dist = d2.sqrt();
        let normal = if dist > 0.0 { (x - point) / dist } else { tri.n };
        Some(Hit { tri: t, feature, point, normal, dist })
    }

    /// The closest-feature rule, then one contact per smooth patch (the nearest; ties: the
    /// lower triangle): a sphere over the concave edge between two facets of a faceted
    /// cylinder touches both planes, but the surface the facets stand for once. A face contact is kept unless an earlier face contact of a
    /// triangle sharing its edge lies at the same point (the centre over the shared edge); an
    /// edge or vertex contact is kept unless a triangle holding one of its vertices has a
    /// nearer contact, or one as near that is a face or an earlier triangle's. So a sphere
    /// over a flat or convex region has one contact, and one in a concave corner one per face.
    fn reduce(&self, out: &mut Hits, r: f64) {
        let tol = 1e-9 * r;
        let hits = out.as_slice();
        let mut keep = [true; MAX_HITS];
        for (i, h) in hits.iter().enumerate() {
            let vi = self.tris[h.tri as usize].v;
            keep[i] = match h.feature {
                Feature::Face => !hits[..i].iter().any(|o| {
                    let vo = self.tris[o.tri as usize].v;
                    o.feature == Feature::Face && vi.iter().any(|a| vo.contains(a)) && (o.point - h.point).norm() <= tol
                }),
                f => {
                    let holds = |v: &[u32; 3]| match f {
                        Feature::Edge(a, b) => v.contains(&a) || v.contains(&b),
                        Feature::Vertex(a) => v.contains(&a),
                        Feature::Face => false,
                    };
                    !hits.iter().enumerate().any(|(j, o)| {
                        j != i
                            && holds(&self.tris[o.tri as usize].v)
                            && (o.dist < h.dist - tol
                                || ((o.dist - h.dist).abs() <= tol && (o.feature == Feature::Face || j < i)))
                    })
                }
            };
        }
        for i in 0..hits.len() {
            let (h, p) = (&hits[i], self.patch[hits[i].tri as usize]);
            if keep[i]
                && hits.iter().enumerate().any(|(j, o)| {
                    j != i
                        && keep[j]
                        && self.patch[o.tri as usize] == p
                        && (o.dist < h.dist || (o.dist == h.dist && j < i))
                })
            {
                keep[i] = false;
            }
        }
        let mut n = 0;
        for (i, &k) in keep.iter().enumerate().take(out.len) {
            if k {
                out.hits[n] = out.hits[i];
                n += 1;
            }
        }
        out.len = n;
    }
}
