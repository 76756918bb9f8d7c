//! The batched kernels of the force pass: the pair kernel over [`LANES`] contacts at a
//! time (structure of arrays, evaluated side by side in vector registers), the frictional
//! wall kernel likewise, the single-contact kernels they repeat, and the touching test of a
//! run of listed pairs.
//!
//! Each batched kernel runs the same arithmetic lane by lane as its single-contact twin, so
//! the results are bitwise equal (tested below). The run-time dispatch to AVX2 and AVX-512
//! copies lives in [`super::raw::simd`]; everything here is safe code.

use crate::contact::kernel::{law_force, touching, within_reach};
use crate::contact::{ContactLaw, Kinematics, LawVisitor};
use crate::geometry::Geometry;
use crate::math::Vec3;

/// Contacts the engine's contact loop evaluates together ([`contact_batch`]).
pub const LANES: usize = 8;

/// One value per lane of a contact batch.
pub type Lanes = [f64; LANES];

/// A batch of [`LANES`] pair contacts, one array per component (structure of arrays), as
/// [`contact_batch`] reads them. Lanes past the used ones keep whatever they held and are
/// never passed to the law.
#[derive(Debug, Clone, Copy)]
pub struct ContactBatch {
    /// Separation x_i − x_j (minimum image), m.
    pub d: [Lanes; 3],
    /// v_i − v_j, m/s.
    pub dv: [Lanes; 3],
    /// ω_i, rad/s.
    pub wi: [Lanes; 3],
    /// ω_j, rad/s.
    pub wj: [Lanes; 3],
    /// r_i, r_j, m.
    pub r: [Lanes; 2],
    /// m_i, m_j, kg.
    pub m: [Lanes; 2],
    /// Particle ids of i and j, gathered only for a law with [`ContactLaw::NEEDS_IDS`].
    pub id: [[u32; LANES]; 2],
    /// Species of i and j, gathered only for a law with [`ContactLaw::NEEDS_SPECIES`].
    pub species: [[u16; LANES]; 2],
}

impl Default for ContactBatch {
    /// Two unit spheres, apart (finite results in unused lanes).
    fn default() -> Self {
        let zero = [0.0; LANES];
        let one = [1.0; LANES];
        ContactBatch {
            d: [[3.0; LANES], zero, zero],
            dv: [zero; 3],
            wi: [zero; 3],
            wj: [zero; 3],
            r: [one; 2],
            m: [one; 2],
            id: [[Kinematics::NO_ID; LANES]; 2],
            species: [[0; LANES]; 2],
        }
    }
}

/// Results of [`contact_batch`], one array per component.
#[derive(Debug, Clone, Copy, Default)]
pub struct BatchForces {
    /// Force on i, N.
    pub force: [Lanes; 3],
    /// Torque on i, N m.
    pub torque_i: [Lanes; 3],
    /// Torque on j, N m.
    pub torque_j: [Lanes; 3],
    /// Overlap δ_n, m.
    pub overlap: Lanes,
}

/// The single-contact kernel (`contact_kernel`) for the contacts in lanes `0..used` (all
/// known to overlap), lane by lane with the same arithmetic (so bitwise the same results). A
/// full batch
/// (`used == LANES`) is written so that the compiler evaluates the lanes side by side in
/// vector registers; a partial one runs lane by lane. The law sees only the used lanes.
///
/// A build for a CPU without AVX2 (the default x86-64 target, as crates that depend on
/// drumdem build it) runs an AVX2 copy of the batch when the CPU has AVX2, chosen at run
/// time; the results are bitwise the same (no fused multiply-add either way).
#[inline(always)]
pub fn contact_batch<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    out: &mut BatchForces,
    used: usize,
) {
    if used < LANES {
        for (l, h) in history.iter_mut().enumerate().take(used) {
            contact_lane(law, c, l, h, dt, out);
        }
        return;
    }
    law.visit_fixed(FullContactBatch { c, history, dt, out })
}

/// A full [`contact_batch`], run by [`ContactLaw::visit_fixed`] so that the lanes see the
/// law's run-time choices as constants (and vectorise).
struct FullContactBatch<'a, H> {
    c: &'a ContactBatch,
    history: &'a mut [H; LANES],
    dt: f64,
    out: &'a mut BatchForces,
}

impl<H> LawVisitor<H> for FullContactBatch<'_, H> {
    type Output = ();

    #[inline(always)]
    fn visit<L: ContactLaw<History = H>>(self, law: &L) {
        let FullContactBatch { c, history, dt, out } = self;
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        if super::raw::simd::contact_batch_avx2(law, c, history, dt, out) {
            return;
        }
        contact_batch_lanes(law, c, history, dt, out)
    }
}

/// The scalar twin of [`super::raw::simd`]'s AVX2 copy (the same code, compiled for the
/// build's target).
#[inline(always)]
pub(super) fn contact_batch_lanes<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    out: &mut BatchForces,
) {
    for (l, h) in history.iter_mut().enumerate() {
        contact_lane(law, c, l, h, dt, out);
    }
}

/// One lane of [`contact_batch`]: [`contact_kernel`]'s arithmetic, repeated (calling it
/// measured 0.7–2.5 % slower on the native build: 0.984, 0.993, 0.985, 0.975 of the twins'
/// throughput in alternating runs, 19 pairs, commit 8945408); a test holds the two equal bit
/// for bit.
#[inline(always)]
fn contact_lane<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    l: usize,
    history: &mut L::History,
    dt: f64,
    out: &mut BatchForces,
) {
    let d = Vec3::new(c.d[0][l], c.d[1][l], c.d[2][l]);
    let (ri, rj) = (c.r[0][l], c.r[1][l]);
    let (mi, mj) = (c.m[0][l], c.m[1][l]);
    let dist = d.norm_squared().sqrt();
    let overlap = (ri + rj) - dist;
    let n = if dist > 0.0 { d * (1.0 / dist) } else { Vec3::x() };
    let ai = ri - 0.5 * overlap;
    let aj = rj - 0.5 * overlap;
    let wi = Vec3::new(c.wi[0][l], c.wi[1][l], c.wi[2][l]);
    let wj = Vec3::new(c.wj[0][l], c.wj[1][l], c.wj[2][l]);
    let dv = Vec3::new(c.dv[0][l], c.dv[1][l], c.dv[2][l]);
    let v = dv - (wi * ai + wj * aj).cross(&n);
    let k = Kinematics {
        normal: n,
        overlap,
        velocity: v,
        effective_mass: mi * mj / (mi + mj),
        radii: [ri, rj],
        masses: [mi, mj],
        angular_velocities: [wi, wj],
        ids: if L::NEEDS_IDS { [c.id[0][l], c.id[1][l]] } else { [Kinematics::NO_ID; 2] },
        species: if L::NEEDS_SPECIES { [c.species[0][l], c.species[1][l]] } else { [0; 2] },
        wall: None,
    };
    let (f, tr) = law_force(law, &k, history, dt);
    let nxf = n.cross(&f);
    let (mut ti, mut tj) = (nxf * -ai, nxf * -aj);
    if L::HAS_TORQUE {
        ti += tr;
        tj -= tr;
    }
    for a in 0..3 {
        out.force[a][l] = f[a];
        out.torque_i[a][l] = ti[a];
        out.torque_j[a][l] = tj[a];
    }
    out.overlap[l] = overlap;
}

/// A batch of [`LANES`] frictional wall contacts (one per particle), one array per
/// component, as [`wall_batch`] reads them. Lanes past the used ones keep whatever they held
/// and are never passed to the law.
#[derive(Debug, Clone, Copy)]
pub struct WallBatch {
    /// Unit normal from the wall into the particle.
    pub normal: [Lanes; 3],
    /// Overlap δ > 0, m.
    pub overlap: Lanes,
    /// Velocity of the wall material at the contact point, m/s.
    pub wall_velocity: [Lanes; 3],
    /// Particle velocity, m/s.
    pub v: [Lanes; 3],
    /// Particle angular velocity, rad/s.
    pub w: [Lanes; 3],
    /// Particle radius, m.
    pub r: Lanes,
    /// Particle mass, kg.
    pub m: Lanes,
    /// Particle id, gathered only for a law with [`ContactLaw::NEEDS_IDS`].
    pub id: [u32; LANES],
    /// Particle species, gathered only for a law with [`ContactLaw::NEEDS_SPECIES`].
    pub species: [u16; LANES],
    /// Angular velocity of the wall, rad/s, gathered only for a law with
    /// [`ContactLaw::HAS_TORQUE`] (rolling resistance).
    pub wall_spin: [Lanes; 3],
    /// The wall of each lane.
    pub wall: [crate::geometry::WallId; LANES],
}

impl Default for WallBatch {
    /// A unit sphere barely touching a still wall (finite results in unused lanes).
    fn default() -> Self {
        let zero = [0.0; LANES];
        WallBatch {
            normal: [[1.0; LANES], zero, zero],
            overlap: [1e-3; LANES],
            wall_velocity: [zero; 3],
            v: [zero; 3],
            w: [zero; 3],
            r: [1.0; LANES],
            m: [1.0; LANES],
            id: [Kinematics::NO_ID; LANES],
            species: [0; LANES],
            wall_spin: [zero; 3],
            wall: [crate::geometry::WallId(0); LANES],
        }
    }
}

/// The single-contact wall kernel (`wall_kernel`) for the frictional contacts in lanes
/// `0..used`, lane by lane with the same arithmetic (bitwise the same results): force and torque on each particle. As in
/// [`contact_batch`], only a full batch is vectorised and the law sees only the used lanes.
/// Chosen at run time like [`contact_batch`].
#[inline(always)]
pub fn wall_batch<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
    used: usize,
) {
    if used < LANES {
        for (l, h) in history.iter_mut().enumerate().take(used) {
            wall_lane(law, c, l, h, dt, force, torque);
        }
        return;
    }
    law.visit_fixed(FullWallBatch { c, history, dt, force, torque })
}

/// A full [`wall_batch`], run by [`ContactLaw::visit_fixed`] (see [`FullContactBatch`]).
struct FullWallBatch<'a, H> {
    c: &'a WallBatch,
    history: &'a mut [H; LANES],
    dt: f64,
    force: &'a mut [Lanes; 3],
    torque: &'a mut [Lanes; 3],
}

impl<H> LawVisitor<H> for FullWallBatch<'_, H> {
    type Output = ();

    #[inline(always)]
    fn visit<L: ContactLaw<History = H>>(self, law: &L) {
        let FullWallBatch { c, history, dt, force, torque } = self;
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        if super::raw::simd::wall_batch_avx2(law, c, history, dt, force, torque) {
            return;
        }
        wall_batch_lanes(law, c, history, dt, force, torque)
    }
}

/// The scalar twin of [`super::raw::simd`]'s AVX2 copy.
#[inline(always)]
pub(super) fn wall_batch_lanes<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
) {
    for (l, h) in history.iter_mut().enumerate() {
        wall_lane(law, c, l, h, dt, force, torque);
    }
}

/// One lane of [`wall_batch`]: [`wall_kernel`]'s frictional case, repeated like
/// [`contact_lane`]; the same test holds the two equal bit for bit.
#[inline(always)]
fn wall_lane<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    l: usize,
    history: &mut L::History,
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
) {
    let n = Vec3::new(c.normal[0][l], c.normal[1][l], c.normal[2][l]);
    let v = Vec3::new(c.v[0][l], c.v[1][l], c.v[2][l]);
    let w = Vec3::new(c.w[0][l], c.w[1][l], c.w[2][l]);
    let wv = Vec3::new(c.wall_velocity[0][l], c.wall_velocity[1][l], c.wall_velocity[2][l]);
    let a = c.r[l] - 0.5 * c.overlap[l];
    let vrel = (v - wv) - (w * a).cross(&n);
    let k = Kinematics {
        normal: n,
        overlap: c.overlap[l],
        velocity: vrel,
        effective_mass: c.m[l],
        radii: [c.r[l], f64::INFINITY],
        masses: [c.m[l], f64::INFINITY],
        angular_velocities: [
            w,
            if L::HAS_TORQUE {
                Vec3::new(c.wall_spin[0][l], c.wall_spin[1][l], c.wall_spin[2][l])
            } else {
                Vec3::zeros()
            },
        ],
        ids: [if L::NEEDS_IDS { c.id[l] } else { Kinematics::NO_ID }, Kinematics::NO_ID],
        species: [if L::NEEDS_SPECIES { c.species[l] } else { 0 }, Kinematics::WALL_SPECIES],
        wall: Some(c.wall[l]),
    };
    let (f, tr) = law_force(law, &k, history, dt);
    let mut t = n.cross(&f) * -a;
    if L::HAS_TORQUE {
        t += tr;
    }
    for d in 0..3 {
        force[d][l] = f[d];
        torque[d][l] = t[d];
    }
}

/// The touching test over a run of listed pairs (the engine's first pass over a block).
///
/// Pair `q` of the run is (`first[q]`, `second[q]`), global particle indices; `x` and `r`
/// hold the positions (m) and radii (m) of the block's particles, global indices
/// `lo..lo + x.len()`. Every first particle lies in the block and every second one at or
/// after its start (in a neighbour list, first < second). A pair whose second particle lies
/// past the block (a cross-block pair, its force computed elsewhere) always passes;
/// `may_cross = false` promises there are none (a cheaper loop where the test runs pair by
/// pair). Writes `q0 + q` for every pair that passes to `out[kept..]`, in ascending order,
/// and returns the new `kept`. Positions past the returned count may be overwritten.
///
/// Two spheres touch when |min_image(x_i − x_j)|² < (r_i + r_j)², as [`touching`] tests;
/// with `REACH` (a law that acts across a gap) a pair passes when |min_image(x_i − x_j)|² <
/// ((r_i + r_j) + reach)², as [`within_reach`] tests, and `reach` (m) is read only then.
/// With a geometry whose [`Geometry::min_image_kind`](Geometry::min_image_kind)
/// is the identity or a finite positive axial period, on a CPU with AVX-512F, the test runs
/// 16 pairs at a time with gathers and a compress (chosen at run time, bitwise the same
/// decisions); otherwise pair by pair, without branches.
///
/// Panics if a first particle lies outside the block, a second one before it (or, with
/// `may_cross = false`, after it), if `r` and `x` or `first` and `second` differ in length,
/// or if `out` has fewer than `kept + first.len()` values.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn touching_pairs<G: Geometry, const REACH: bool>(
    geometry: &G,
    first: &[u32],
    second: &[u32],
    lo: usize,
    x: &[Vec3],
    r: &[f64],
    reach: f64,
    may_cross: bool,
    q0: usize,
    out: &mut [u32],
    kept: usize,
) -> usize {
    let n_b = x.len();
    assert!(r.len() == n_b && first.len() == second.len(), "one radius per particle, one second per first");
    assert!(kept <= out.len() && first.len() <= out.len() - kept, "room for every pair");
    #[cfg(target_arch = "x86_64")]
    if let Some(kept) =
        super::raw::simd::touching_pairs_avx512::<G, REACH>(geometry, first, second, lo, x, r, reach, q0, out, kept)
    {
        return kept;
    }
    if may_cross {
        touching_pairs_scalar::<G, true, REACH>(geometry, first, second, lo, x, r, reach, q0, out, kept)
    } else {
        touching_pairs_scalar::<G, false, REACH>(geometry, first, second, lo, x, r, reach, q0, out, kept)
    }
}

/// [`touching_pairs`], pair by pair; `CROSS` allows cross-block pairs, `REACH` tests
/// [`within_reach`] of `reach`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn touching_pairs_scalar<G: Geometry, const CROSS: bool, const REACH: bool>(
    geometry: &G,
    first: &[u32],
    second: &[u32],
    lo: usize,
    x: &[Vec3],
    r: &[f64],
    reach: f64,
    q0: usize,
    out: &mut [u32],
    mut kept: usize,
) -> usize {
    let n_b = x.len();
    let out = &mut out[..kept + first.len()];
    for (q, (&i, &j)) in first.iter().zip(second).enumerate() {
        // A first particle outside the block fails the bounds check of x[il]; a second one
        // before the block wraps to a large index, which fails it too (without cross pairs)
        // or is caught here.
        let (il, jl) = ((i as usize).wrapping_sub(lo), (j as usize).wrapping_sub(lo));
        let cross = CROSS && jl >= n_b;
        if cross {
            assert!(j as usize >= lo, "second particle of a pair before the block");
        }
        let jj = if cross { il } else { jl };
        let d = geometry.min_image(x[il] - x[jj]);
        let near = if REACH { within_reach(&d, r[il], r[jj], reach) } else { touching(&d, r[il], r[jj]) };
        let keep = near | cross;
        // Write unconditionally, advance only when kept.
        out[kept] = (q0 + q) as u32;
        kept += usize::from(keep);
    }
    kept
}

#[cfg(test)]
mod tests;
