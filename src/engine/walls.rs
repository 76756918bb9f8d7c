//! Phase 2b: one block's wall contacts and gravity, added after its pair forces.
//!
//! A particle whose only wall contact is frictional (the shell) joins a batch of [`LANES`]
//! evaluated together; its wall force and gravity are added when the batch is, so each
//! particle's sum keeps its order (pairs, walls, gravity). A particle with several wall
//! contacts, or one with a frictionless wall (an end plate), is evaluated contact by contact
//! in the geometry's order. A particle off every frictional wall drops its wall history.

use super::Shared;
use super::batch::{LANES, WallBatch, wall_batch, wall_kernel};
use crate::contact::ContactLaw;
use crate::geometry::{Geometry, WallContact};
use crate::math::{Vec3, vec3};

/// Adds the wall forces and gravity of the block starting at particle `lo` (its positions,
/// velocities and spins `x`, `v`, `o`) to `f` and `tq`; `wh` is the block's wall history.
/// Returns whether a wall contact tripped the overlap guard.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn accumulate<L: ContactLaw, G: Geometry>(
    s: &Shared<'_, L, G>,
    lo: usize,
    x: &[Vec3],
    v: &[Vec3],
    o: &[Vec3],
    f: &mut [Vec3],
    tq: &mut [Vec3],
    wh: &mut [L::History],
) -> bool {
    // Local copies, as in the pair pass.
    let (wall_law, geometry) = (&s.wall_law.clone(), &s.geometry.clone());
    let (dt, frac, g, t) = (s.dt, s.frac, s.gravity, s.time);
    let n_b = x.len();
    let (v, o, f, tq, wh) = (&v[..n_b], &o[..n_b], &mut f[..n_b], &mut tq[..n_b], &mut wh[..n_b]);
    let (rb, mb) = (&s.radii[lo..lo + n_b], &s.masses[lo..lo + n_b]);
    let mut w = false;
    let mut wb = WallBatch::default();
    let (mut wf, mut wt) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
    let mut whl = [L::History::default(); LANES];
    let mut wl = [0usize; LANES];
    let mut pending = 0;
    let mut flush = |pending: usize,
                     wb: &WallBatch,
                     whl: &mut [L::History; LANES],
                     wl: &[usize; LANES],
                     f: &mut [Vec3],
                     tq: &mut [Vec3],
                     wh: &mut [L::History]| {
        wall_batch(wall_law, wb, whl, dt, &mut wf, &mut wt, pending);
        for l in 0..pending {
            let il = wl[l];
            f[il] += vec3(wf[0][l], wf[1][l], wf[2][l]);
            tq[il] += vec3(wt[0][l], wt[1][l], wt[2][l]);
            wh[il] = whl[l];
            f[il] += g * mb[il];
        }
    };
    for il in 0..n_b {
        let (r, m) = (rb[il], mb[il]);
        let mut only: Option<WallContact> = None;
        let mut count = 0;
        geometry.wall_contacts(&x[il], r, t, |c| {
            only = Some(c);
            count += 1;
        });
        match only {
            None => {
                if wh[il] != L::History::default() {
                    wh[il] = L::History::default();
                }
                f[il] += g * m;
            }
            Some(c) if count == 1 && c.frictional => {
                w |= c.overlap > frac * r;
                for a in 0..3 {
                    wb.normal[a][pending] = c.normal[a];
                    wb.wall_velocity[a][pending] = c.wall_velocity[a];
                    wb.v[a][pending] = v[il][a];
                    wb.w[a][pending] = o[il][a];
                }
                wb.overlap[pending] = c.overlap;
                wb.r[pending] = r;
                wb.m[pending] = m;
                wb.wall[pending] = c.kind;
                if L::NEEDS_IDS {
                    wb.id[pending] = s.ids[lo + il];
                }
                whl[pending] = wh[il];
                wl[pending] = il;
                pending += 1;
                if pending == LANES {
                    flush(pending, &wb, &mut whl, &wl, f, tq, wh);
                    pending = 0;
                }
            }
            Some(_) => {
                // Several contacts, or an end plate: one by one, in order.
                let (fi, ti, whi) = (&mut f[il], &mut tq[il], &mut wh[il]);
                let mut touched_shell = false;
                geometry.wall_contacts(&x[il], r, t, |c| {
                    if c.frictional {
                        touched_shell = true;
                    }
                    let id = if L::NEEDS_IDS { s.ids[lo + il] } else { crate::contact::Kinematics::NO_ID };
                    let (wf, wt) = wall_kernel(wall_law, &c, r, &v[il], &o[il], m, id, whi, dt);
                    *fi += wf;
                    *ti += wt;
                    w |= c.overlap > frac * r;
                });
                if !touched_shell && *whi != L::History::default() {
                    *whi = L::History::default();
                }
                *fi += g * m;
            }
        }
    }
    if pending > 0 {
        flush(pending, &wb, &mut whl, &wl, f, tq, wh);
    }
    w
}
