//! Phase 2c: the integrator's update, fused into the force pass. Once a block's forces are
//! final (pairs, walls, gravity), the block reads and writes only its own particles, so the
//! integrator moves them right away; then the periodic wrap and the largest displacement
//! since the last neighbour build, for the next step's rebuild test. The finiteness the
//! pass reports covers the state after the wrap.

use super::guard::Worst;
use super::{Pass, Phase2};
use crate::contact::ContactLaw;
use crate::geometry::Geometry;
use crate::integrator::ParticleUpdate;
use crate::math::{Vec3, vec3};

/// Applies `update` to the block starting at particle `lo` and wraps it; `worst` is the
/// guard's finding for the block, passed through.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn apply<L: ContactLaw, G: Geometry, T, U>(
    p2: &Phase2<'_, L, G>,
    lo: usize,
    update: &U,
    x: &mut [Vec3],
    v: &mut [Vec3],
    o: &mut [Vec3],
    f: &[Vec3],
    tq: &[Vec3],
    im: &mut [i32],
    e: &mut [T],
    worst: Worst,
) -> Pass
where
    U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
{
    let (geometry, period) = (&p2.s.geometry.clone(), p2.s.period);
    let n_b = x.len();
    let mut finite = true;
    let mut disp2 = 0.0f64;
    let (v, o, f, tq, e, im) = (&mut v[..n_b], &mut o[..n_b], &f[..n_b], &tq[..n_b], &mut e[..n_b], &mut im[..n_b]);
    let (imb, iib) = (&p2.inv_masses[lo..lo + n_b], &p2.inv_inertias[lo..lo + n_b]);
    let refb = p2.reference.map(|r| &r[lo..lo + n_b]);
    // Only the particles this process owns move (all of them but under `mpi`, where the
    // others are ghosts, overwritten by their owners' states after the step).
    let (own_lo, own_hi) = p2.owned;
    let first = own_lo.saturating_sub(lo).min(n_b);
    let last = own_hi.saturating_sub(lo).min(n_b).max(first);
    for il in first..last {
        finite &= update(
            ParticleUpdate {
                position: &mut x[il],
                velocity: &mut v[il],
                angular_velocity: &mut o[il],
                force: &f[il],
                torque: &tq[il],
                inv_mass: imb[il],
                inv_inertia: iib[il],
            },
            &mut e[il],
        );
        let xi = &mut x[il];
        xi.z = geometry.wrap(xi.z, &mut im[il]);
        // The wrap makes a NaN of its own when the image count would leave the range of
        // `i32` (see `Geometry::wrap`): checked after it, so no step returns `Ok` with it.
        finite &= xi.z.is_finite();
        if let Some(reference) = refb {
            let u = vec3(xi.x, xi.y, xi.z + im[il] as f64 * period);
            disp2 = disp2.max((u - reference[il]).norm_squared());
        }
    }
    if p2.reference.is_none() {
        disp2 = f64::INFINITY;
    }
    Pass { worst, finite, displacement2: disp2 }
}
