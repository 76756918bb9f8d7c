//! The single-contact kernels: one particle pair or one particle against a wall, from the
//! two bodies' states to forces and torques, with the law's history advanced. The public
//! [`evaluate_pair`](super::evaluate_pair) and [`evaluate_wall`](super::evaluate_wall) are
//! built on them, and the engine's batched kernels (`engine/batch.rs`) repeat their
//! arithmetic lane by lane, bitwise equal (tested there).

use super::{ContactLaw, Kinematics};
use crate::geometry::WallContact;
use crate::math::Vec3;

/// Whether two spheres of radii `ri`, `rj` (m) at separation `d` (m) overlap.
#[inline(always)]
pub fn touching(d: &Vec3, ri: f64, rj: f64) -> bool {
    let sum = ri + rj;
    d.norm_squared() < sum * sum
}

/// Whether two spheres of radii `ri`, `rj` (m) at separation `d` (m) are closer than
/// `reach` (m) surface to surface: the test of a law with [`ContactLaw::HAS_REACH`]
/// (|d|² < ((r_i + r_j) + reach)²; with `reach` = 0 the decisions of [`touching`]).
#[inline(always)]
pub fn within_reach(d: &Vec3, ri: f64, rj: f64, reach: f64) -> bool {
    let sum = (ri + rj) + reach;
    d.norm_squared() < sum * sum
}

/// [`touching`], or [`within_reach`] of `reach` for a law with [`ContactLaw::HAS_REACH`]
/// (`reach` is then the law's [`ContactLaw::reach`], read once by the caller).
#[inline(always)]
pub fn in_range<L: ContactLaw>(d: &Vec3, ri: f64, rj: f64, reach: f64) -> bool {
    if L::HAS_REACH { within_reach(d, ri, rj, reach) } else { touching(d, ri, rj) }
}

/// The pair kernel of [`evaluate_pair`](super::evaluate_pair).
///
/// `d` is the (minimum-image) separation x_i − x_j, `r` and `m` the radii and masses of i
/// and j. Returns `None` (and resets the history) when the spheres do not overlap (or, for a
/// law with a reach, are farther apart than it); otherwise (force on i, torque on i, torque
/// on j, overlap).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn pair_kernel<L: ContactLaw>(
    law: &L,
    d: Vec3,
    r: [f64; 2],
    m: [f64; 2],
    vi: &Vec3,
    vj: &Vec3,
    wi: &Vec3,
    wj: &Vec3,
    species: [u16; 2],
    history: &mut L::History,
    dt: f64,
) -> Option<(Vec3, Vec3, Vec3, f64)> {
    let reach = if L::HAS_REACH { law.reach() } else { 0.0 };
    if !in_range::<L>(&d, r[0], r[1], reach) {
        if *history != L::History::default() {
            *history = L::History::default();
        }
        return None;
    }
    Some(contact_kernel(law, d, r, m, vi, vj, wi, wj, species, history, dt))
}

/// The pair kernel for spheres known to overlap ([`touching`]; within the reach, [`in_range`],
/// for a law with one): (force on i, torque on i,
/// torque on j, overlap). The arithmetic of one lane of the engine's batched pair kernel.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn contact_kernel<L: ContactLaw>(
    law: &L,
    d: Vec3,
    [ri, rj]: [f64; 2],
    [mi, mj]: [f64; 2],
    vi: &Vec3,
    vj: &Vec3,
    wi: &Vec3,
    wj: &Vec3,
    species: [u16; 2],
    history: &mut L::History,
    dt: f64,
) -> (Vec3, Vec3, Vec3, f64) {
    let dist = d.norm_squared().sqrt();
    let overlap = (ri + rj) - dist;
    // Coincident centres have no normal; pick +x so the result stays finite (the overlap
    // check of the engine reports such a state). A cold call, so the common case is a
    // predicted branch rather than a select of both vectors.
    let n = if dist > 0.0 { d * (1.0 / dist) } else { coincident_normal() };
    let ai = ri - 0.5 * overlap;
    let aj = rj - 0.5 * overlap;
    let v = (vi - vj) - (wi * ai + wj * aj).cross(&n);
    let k = Kinematics {
        normal: n,
        overlap,
        velocity: v,
        effective_mass: mi * mj / (mi + mj),
        radii: [ri, rj],
        masses: [mi, mj],
        angular_velocities: [*wi, *wj],
        ids: [Kinematics::NO_ID; 2],
        species: if L::NEEDS_SPECIES { species } else { [0; 2] },
        wall: None,
    };
    let (f, tr) = law_force(law, &k, history, dt);
    let nxf = n.cross(&f);
    let (mut ti, mut tj) = (nxf * -ai, nxf * -aj);
    if L::HAS_TORQUE {
        ti += tr;
        tj -= tr;
    }
    (f, ti, tj, overlap)
}

/// The law's force, and its own torque when it has one ([`ContactLaw::HAS_TORQUE`]; zero
/// otherwise, and then never added).
#[inline(always)]
pub fn law_force<L: ContactLaw>(law: &L, k: &Kinematics, history: &mut L::History, dt: f64) -> (Vec3, Vec3) {
    if L::HAS_TORQUE { law.force_and_torque(k, history, dt) } else { (law.force(k, history, dt), Vec3::zeros()) }
}

/// The normal used for coincident centres.
#[cold]
#[inline(never)]
fn coincident_normal() -> Vec3 {
    Vec3::x()
}

/// The wall kernel shared by the simulation and [`evaluate_wall`](super::evaluate_wall): a particle against a wall
/// of infinite mass and radius. Returns (force, torque) on the particle.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn wall_kernel<L: ContactLaw>(
    law: &L,
    wall: &WallContact,
    r: f64,
    v: &Vec3,
    w: &Vec3,
    mass: f64,
    id: u32,
    species: u16,
    history: &mut L::History,
    dt: f64,
) -> (Vec3, Vec3) {
    let n = wall.normal;
    let a = r - 0.5 * wall.overlap;
    let vrel = (v - wall.wall_velocity) - (w * a).cross(&n);
    let k = Kinematics {
        normal: n,
        overlap: wall.overlap,
        velocity: vrel,
        effective_mass: mass,
        radii: [r, f64::INFINITY],
        masses: [mass, f64::INFINITY],
        angular_velocities: [*w, if L::HAS_TORQUE { wall.wall_angular_velocity } else { Vec3::zeros() }],
        ids: [id, Kinematics::NO_ID],
        species: [species, Kinematics::WALL_SPECIES],
        wall: Some(wall.wall),
    };
    if wall.frictional {
        let (f, tr) = law_force(law, &k, history, dt);
        let mut t = n.cross(&f) * -a;
        if L::HAS_TORQUE {
            t += tr;
        }
        (f, t)
    } else {
        (n * law.normal_force(&k), Vec3::zeros())
    }
}
