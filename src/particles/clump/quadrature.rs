//! The mass properties of a union of spheres: the members' closed forms, the grid of columns
//! that corrects them for the overlaps, and the principal frame of the result.

use std::f64::consts::PI;

use super::ClumpSphere;
use crate::math::{Mat3, Vec3, symmetric_eigen, vec3};

/// Grid cells per smallest member radius, across each of x and y.
pub(super) const CELLS_PER_RADIUS: f64 = 128.0;
/// Most grid columns of one quadrature (the cells grow beyond it, for a large clump of small
/// spheres; the error estimate grows with them).
const MAX_COLUMNS: f64 = (1u64 << 20) as f64;
/// Integrals over a body, per unit density: volume (m³), first moments (m⁴) and second
/// moments ∫ x_a x_b dV (m⁵).
#[derive(Debug, Clone, Copy)]
pub(super) struct Integrals {
    volume: f64,
    first: Vec3,
    second: Mat3,
}

impl Integrals {
    /// Volume, centre of mass and the inertia tensor about it (per unit density).
    pub(super) fn central(&self) -> (f64, Vec3, Mat3) {
        let c = self.first / self.volume;
        let cov = self.second - c * c.transpose() * self.volume;
        (self.volume, c, Mat3::identity() * cov.trace() - cov)
    }
}

/// The exact integrals of the spheres, each whole (overlaps counted as often as they occur).
pub(super) fn member_integrals(spheres: &[ClumpSphere]) -> Integrals {
    let mut out = Integrals { volume: 0.0, first: Vec3::zeros(), second: Mat3::zeros() };
    for s in spheres {
        let v = 4.0 / 3.0 * PI * s.radius.powi(3);
        out.volume += v;
        out.first += s.offset * v;
        out.second += (s.offset * s.offset.transpose() + Mat3::identity() * (s.radius * s.radius / 5.0)) * v;
    }
    out
}

/// Integrals of the union of `spheres` over a grid of `nx` × `ny` columns parallel to z
/// that covers the spheres' bounding box: the midpoint rule in x and y, exact in z (each
/// column cuts every sphere in an interval; the intervals are merged, and 1, z, z² are
/// integrated over the merged ones). With `correct`, a column contributes the union's
/// integrals minus its members' (zero where no two spheres meet) and the members' exact
/// integrals are added: exact for spheres that do not overlap.
pub(super) fn grid_integrals(spheres: &[ClumpSphere], nx: usize, ny: usize, correct: bool) -> Integrals {
    let lo = spheres.iter().fold(vec3(f64::INFINITY, f64::INFINITY, 0.0), |a, s| {
        vec3(a.x.min(s.offset.x - s.radius), a.y.min(s.offset.y - s.radius), 0.0)
    });
    let hi = spheres.iter().fold(vec3(f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0), |a, s| {
        vec3(a.x.max(s.offset.x + s.radius), a.y.max(s.offset.y + s.radius), 0.0)
    });
    let (hx, hy) = ((hi.x - lo.x) / nx as f64, (hi.y - lo.y) / ny as f64);
    // Sums over the columns: ∫1, ∫x, ∫y, ∫z, ∫x², ∫y², ∫z², ∫xy, ∫xz, ∫yz (per unit area).
    let mut t = [0.0f64; 10];
    // A row's spheres: (left, right, centre x, centre z, slice radius²), by left edge.
    let mut row: Vec<[f64; 5]> = Vec::with_capacity(spheres.len());
    let mut cuts: Vec<(f64, f64)> = Vec::with_capacity(spheres.len());
    for j in 0..ny {
        let y = lo.y + (j as f64 + 0.5) * hy;
        row.clear();
        for s in spheres {
            let dy = y - s.offset.y;
            let s2 = s.radius * s.radius - dy * dy;
            if s2 > 0.0 {
                let w = s2.sqrt();
                row.push([s.offset.x - w, s.offset.x + w, s.offset.x, s.offset.z, s2]);
            }
        }
        if row.len() < if correct { 2 } else { 1 } {
            continue;
        }
        row.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let mut first = 0;
        // Row sums: ∫1, ∫x, ∫x², ∫z, ∫xz, ∫z² along the row.
        let mut r = [0.0f64; 6];
        for i in 0..nx {
            let x = lo.x + (i as f64 + 0.5) * hx;
            while first < row.len() && row[first][1] <= x {
                first += 1;
            }
            cuts.clear();
            for e in &row[first..] {
                if e[0] >= x {
                    break;
                }
                let dx = x - e[2];
                let h2 = e[4] - dx * dx;
                if h2 > 0.0 {
                    let h = h2.sqrt();
                    cuts.push((e[3] - h, e[3] + h));
                }
            }
            if cuts.len() < if correct { 2 } else { 1 } {
                continue;
            }
            // ∫ 1, z, z² dz over [a, b].
            let moments = |a: f64, b: f64| {
                let d = b - a;
                [d, d * (a + b) / 2.0, d * (a * a + a * b + b * b) / 3.0]
            };
            let mut l = [0.0f64; 3];
            if correct {
                for &(a, b) in &cuts {
                    let m = moments(a, b);
                    (0..3).for_each(|k| l[k] -= m[k]);
                }
            }
            // Insertion sort by start (a handful of intervals), then merge.
            for k in 1..cuts.len() {
                let mut m = k;
                while m > 0 && cuts[m - 1].0 > cuts[m].0 {
                    cuts.swap(m - 1, m);
                    m -= 1;
                }
            }
            let mut cur = cuts[0];
            for &(a, b) in &cuts[1..] {
                if a <= cur.1 {
                    cur.1 = cur.1.max(b);
                } else {
                    let m = moments(cur.0, cur.1);
                    (0..3).for_each(|k| l[k] += m[k]);
                    cur = (a, b);
                }
            }
            let m = moments(cur.0, cur.1);
            (0..3).for_each(|k| l[k] += m[k]);
            r[0] += l[0];
            r[1] += x * l[0];
            r[2] += x * x * l[0];
            r[3] += l[1];
            r[4] += x * l[1];
            r[5] += l[2];
        }
        let add = [r[0], r[1], y * r[0], r[3], r[2], y * y * r[0], r[5], y * r[1], r[4], y * r[3]];
        (0..10).for_each(|k| t[k] += add[k]);
    }
    let a = hx * hy;
    let mut out = Integrals {
        volume: t[0] * a,
        first: vec3(t[1], t[2], t[3]) * a,
        second: Mat3::new(t[4], t[7], t[8], t[7], t[5], t[9], t[8], t[9], t[6]) * a,
    };
    if correct {
        let m = member_integrals(spheres);
        out.volume += m.volume;
        out.first += m.first;
        out.second += m.second;
    }
    out
}

/// The grid's columns across x and y (even counts, so that a grid of half the resolution
/// covers the same box): cells of the smallest radius / [`CELLS_PER_RADIUS`] or smaller, at
/// most [`MAX_COLUMNS`] columns; and how much larger than that the cells had to grow to stay
/// within them (1 when they did not).
pub(super) fn grid_size(spheres: &[ClumpSphere]) -> (usize, usize, f64) {
    let extent = |f: fn(&Vec3) -> f64| {
        let lo = spheres.iter().map(|s| f(&s.offset) - s.radius).fold(f64::INFINITY, f64::min);
        let hi = spheres.iter().map(|s| f(&s.offset) + s.radius).fold(f64::NEG_INFINITY, f64::max);
        hi - lo
    };
    let (wx, wy) = (extent(|v| v.x), extent(|v| v.y));
    let r_min = spheres.iter().map(|s| s.radius).fold(f64::INFINITY, f64::min);
    let mut cell = r_min / CELLS_PER_RADIUS;
    let columns = (wx / cell) * (wy / cell);
    let mut coarser = 1.0;
    if columns > MAX_COLUMNS {
        coarser = (columns / MAX_COLUMNS).sqrt();
        cell *= coarser;
    }
    let even = |w: f64| (((w / cell).ceil() as usize).div_ceil(2) * 2).max(2);
    (even(wx), even(wy), coarser)
}

/// Principal moments, ascending, and the principal axes (the columns, a right-handed frame)
/// of an inertia tensor. Moments within `tol` (relative to the largest) of each other are
/// taken as equal, and the frame is then fixed by the input axes: for three equal moments
/// the input frame itself; for two, the unique axis, and the input axis least aligned with
/// it projected on the plane of the other two. Signs: each axis found from an eigenvector
/// has its largest component positive (the first of equal ones).
pub(super) fn principal_frame(inertia: &Mat3, tol: f64) -> (Vec3, Mat3) {
    let (values, vectors) = symmetric_eigen(inertia);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let moments = vec3(values[order[0]], values[order[1]], values[order[2]]);
    let signed = |k: usize| {
        let v: Vec3 = vectors.column(order[k]).into();
        let mut big = 0;
        for c in 1..3 {
            if v[c].abs() > v[big].abs() {
                big = c;
            }
        }
        if v[big] < 0.0 { -v } else { v }
    };
    // The input axis least aligned with `u`, made perpendicular to it.
    let across = |u: &Vec3| {
        let mut k = 0;
        for c in 1..3 {
            if u[c].abs() < u[k].abs() {
                k = c;
            }
        }
        let e = Vec3::ith(k, 1.0);
        (e - u * u.dot(&e)).normalize()
    };
    let scale = moments.z.abs();
    let (low, high) = (moments.y - moments.x <= tol * scale, moments.z - moments.y <= tol * scale);
    let (e1, e2) = match (low, high) {
        (true, true) => (Vec3::x(), Vec3::y()),
        (true, false) => {
            let e3 = signed(2);
            let e1 = across(&e3);
            (e1, e3.cross(&e1))
        }
        (false, true) => {
            let e1 = signed(0);
            (e1, across(&e1))
        }
        (false, false) => {
            let e1 = signed(0);
            let e2 = signed(1);
            (e1, (e2 - e1 * e1.dot(&e2)).normalize())
        }
    };
    (moments, Mat3::from_columns(&[e1, e2, e1.cross(&e2)]))
}
