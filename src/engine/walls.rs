//! Phase 2b: one block's wall contacts and gravity, added after its pair forces.
//!
//! A particle whose only wall contact is frictional (the shell) joins a batch of [`LANES`]
//! evaluated together; its wall force and gravity are added when the batch is, so each
//! particle's sum keeps its order (pairs, walls, gravity). A particle with several wall
//! contacts, or one with a frictionless wall (an end plate), is evaluated contact by contact
//! in the geometry's order. Each frictional wall has its own history slot per particle, or
//! shares its group's ([`crate::geometry::Wall::in_history_group`]) (`wall_slots` of them,
//! particle-major); a slot whose wall the particle does not touch is
//! reset, so a particle off every frictional wall holds no wall history. A law with a reach
//! ([`ContactLaw::HAS_REACH`]) sees the walls within it, with a negative overlap across a gap;
//! a frictionless wall keeps no history, so a liquid bridge holds to it only while touching.

use super::Shared;
use super::batch::{LANES, WallBatch, wall_batch};
use crate::contact::kernel::wall_kernel;
use crate::contact::{ContactLaw, LawVisitor};
use crate::geometry::{Geometry, WallContact};
use crate::math::{Vec3, vec3};

/// Adds the wall forces and gravity of the block starting at particle `lo` (its positions,
/// velocities and spins `x`, `v`, `o`) to `f` and `tq`; `wh` is the block's wall history
/// (`s.wall_slots` slots per particle); `rec` (with `RECORD`, as in the pair pass) receives
/// each wall contact with its force. Returns whether a wall contact tripped the overlap guard.
/// The walls run with the wall law [`ContactLaw::visit_fixed`] hands out (as the pair pass).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn accumulate<L: ContactLaw, G: Geometry, const RECORD: bool>(
    s: &Shared<'_, L, G>,
    lo: usize,
    x: &[Vec3],
    v: &[Vec3],
    o: &[Vec3],
    f: &mut [Vec3],
    tq: &mut [Vec3],
    wh: &mut [L::History],
    rec: Option<&mut Vec<super::WallRecord>>,
) -> bool {
    s.wall_law.visit_fixed(Block::<'_, '_, L, G, RECORD> { s, lo, x, v, o, f, tq, wh, rec })
}

/// [`accumulate`]'s arguments, for the visit.
struct Block<'a, 's, L: ContactLaw, G, const RECORD: bool> {
    s: &'a Shared<'s, L, G>,
    lo: usize,
    x: &'a [Vec3],
    v: &'a [Vec3],
    o: &'a [Vec3],
    f: &'a mut [Vec3],
    tq: &'a mut [Vec3],
    wh: &'a mut [L::History],
    rec: Option<&'a mut Vec<super::WallRecord>>,
}

impl<L: ContactLaw, G: Geometry, const RECORD: bool> LawVisitor<L::History> for Block<'_, '_, L, G, RECORD> {
    type Output = bool;

    #[inline(always)]
    fn visit<F: ContactLaw<History = L::History>>(self, law: &F) -> bool {
        let Block { s, lo, x, v, o, f, tq, wh, rec } = self;
        accumulate_with::<L, F, G, RECORD>(s, law, lo, x, v, o, f, tq, wh, rec)
    }
}

/// [`accumulate`] with the wall law `wall_law` (the scene's, or its fixed equivalent).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn accumulate_with<L: ContactLaw, F: ContactLaw<History = L::History>, G: Geometry, const RECORD: bool>(
    s: &Shared<'_, L, G>,
    wall_law: &F,
    lo: usize,
    x: &[Vec3],
    v: &[Vec3],
    o: &[Vec3],
    f: &mut [Vec3],
    tq: &mut [Vec3],
    wh: &mut [L::History],
    mut rec: Option<&mut Vec<super::WallRecord>>,
) -> bool {
    // Local copies, as in the pair pass.
    let (wall_law, geometry) = (&wall_law.clone(), &s.geometry.clone());
    let (dt, frac, g, clock) = (s.dt, s.frac, s.gravity, &s.clock);
    let (slots, slot_of) = (s.wall_slots, s.slot_of);
    let n_b = x.len();
    let (v, o, f, tq, wh) = (&v[..n_b], &o[..n_b], &mut f[..n_b], &mut tq[..n_b], &mut wh[..n_b * slots]);
    // The slot of a frictional wall; a wall the geometry declared frictionless (or did not
    // declare) has none, and its contacts use a scratch history that is never kept.
    let slot = |c: &WallContact| slot_of.get(c.wall.0 as usize).copied().filter(|&k| (k as usize) < slots);
    // Resets the slots of particle `il` not in `touched` (a bit per slot).
    let clear = |wh: &mut [L::History], il: usize, touched: u64| {
        for k in 0..slots {
            let h = &mut wh[il * slots + k];
            if touched & (1 << k) == 0 && *h != L::History::default() {
                *h = L::History::default();
            }
        }
    };
    let (rb, mb) = (&s.radii[lo..lo + n_b], &s.masses[lo..lo + n_b]);
    // A law with a reach sees every wall within it: the contacts of a sphere grown by the
    // reach, their overlaps taken back by it (minus the gap when apart).
    let reach = if F::HAS_REACH { wall_law.reach() } else { 0.0 };
    let near = |c: WallContact| if F::HAS_REACH { WallContact { overlap: c.overlap - reach, ..c } } else { c };
    let mut w = false;
    let mut wb = WallBatch::default();
    let (mut wf, mut wt) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
    let mut whl = [L::History::default(); LANES];
    let mut wl = [0usize; LANES];
    // History index of each lane: particle · slots + slot.
    let mut wk = [0usize; LANES];
    // The lanes' contacts, kept only while recording.
    let mut wc = [None::<WallContact>; LANES];
    let mut pending = 0;
    let mut flush = |pending: usize,
                     wb: &WallBatch,
                     whl: &mut [L::History; LANES],
                     (wl, wk): (&[usize; LANES], &[usize; LANES]),
                     f: &mut [Vec3],
                     tq: &mut [Vec3],
                     wh: &mut [L::History],
                     rec: &mut Option<&mut Vec<super::WallRecord>>,
                     wc: &[Option<WallContact>; LANES]| {
        wall_batch(wall_law, wb, whl, dt, &mut wf, &mut wt, pending);
        for l in 0..pending {
            let il = wl[l];
            if RECORD && let (Some(rec), Some(c)) = (rec.as_deref_mut(), wc[l]) {
                rec.push(((lo + il) as u32, x[il], c, vec3(wf[0][l], wf[1][l], wf[2][l])));
            }
            f[il] += vec3(wf[0][l], wf[1][l], wf[2][l]);
            tq[il] += vec3(wt[0][l], wt[1][l], wt[2][l]);
            wh[wk[l]] = whl[l];
            f[il] += g * mb[il];
        }
    };
    for il in 0..n_b {
        let (r, m) = (rb[il], mb[il]);
        let r_near = if F::HAS_REACH { r + reach } else { r };
        let mut only: Option<WallContact> = None;
        let mut count = 0;
        geometry.wall_contacts(&x[il], r_near, clock, |c| {
            only = Some(near(c));
            count += 1;
        });
        // The batched case: the only contact, frictional, with its slot (looked up once).
        let batched = only.filter(|c| count == 1 && c.frictional).and_then(|c| slot(&c).map(|k| (c, k as usize)));
        match (only, batched) {
            (None, _) => {
                clear(wh, il, 0);
                f[il] += g * m;
            }
            (Some(_), Some((c, k))) => {
                if slots > 1 {
                    clear(wh, il, 1 << k);
                }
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
                wb.wall[pending] = c.wall;
                if F::NEEDS_IDS {
                    wb.id[pending] = s.ids[lo + il];
                }
                if F::NEEDS_SPECIES {
                    wb.species[pending] = s.species[lo + il];
                }
                if F::HAS_TORQUE {
                    for a in 0..3 {
                        wb.wall_spin[a][pending] = c.wall_angular_velocity[a];
                    }
                }
                whl[pending] = wh[il * slots + k];
                if RECORD {
                    wc[pending] = Some(c);
                }
                wl[pending] = il;
                wk[pending] = il * slots + k;
                pending += 1;
                if pending == LANES {
                    flush(pending, &wb, &mut whl, (&wl, &wk), f, tq, wh, &mut rec, &wc);
                    pending = 0;
                }
            }
            (Some(_), None) => {
                // Several contacts, or a frictionless wall: one by one, in order, each
                // frictional wall with its own slot.
                let (fi, ti) = (&mut f[il], &mut tq[il]);
                let own = &mut wh[il * slots..(il + 1) * slots];
                let mut touched = 0u64;
                geometry.wall_contacts(&x[il], r_near, clock, |c| {
                    let c = near(c);
                    let mut scratch = L::History::default();
                    let h = match slot(&c) {
                        // A second contact in one history group gets the scratch history.
                        Some(k) if c.frictional && touched & (1 << k) == 0 => {
                            touched |= 1 << k;
                            &mut own[k as usize]
                        }
                        _ => &mut scratch,
                    };
                    let id = if F::NEEDS_IDS { s.ids[lo + il] } else { crate::contact::Kinematics::NO_ID };
                    let sp = if F::NEEDS_SPECIES { s.species[lo + il] } else { 0 };
                    let (wf, wt) = wall_kernel(wall_law, &c, r, &v[il], &o[il], m, id, sp, h, dt);
                    if RECORD && let Some(rec) = rec.as_deref_mut() {
                        rec.push(((lo + il) as u32, x[il], c, wf));
                    }
                    *fi += wf;
                    *ti += wt;
                    w |= c.overlap > frac * r;
                });
                clear(wh, il, touched);
                *fi += g * m;
            }
        }
    }
    if pending > 0 {
        flush(pending, &wb, &mut whl, (&wl, &wk), f, tq, wh, &mut rec, &wc);
    }
    w
}
