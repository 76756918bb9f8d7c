//! Phase 2a: one block's pair forces. Each particle starts from its incoming cross-block
//! contributions (phase 1's buffer; they precede the block's own pairs in pair order), then
//! pass A lists the block's touching pairs (for a law with a reach, those within it), ended
//! contacts drop their history, and pass B
//! evaluates the touching pairs in batches of [`LANES`] and adds them to both members in
//! ascending pair order.

use super::Phase2;
use super::batch::{BatchForces, ContactBatch, LANES, contact_batch, touching_pairs};
use crate::contact::{ContactLaw, LawVisitor};
use crate::geometry::Geometry;
use crate::math::{Vec3, vec3};

/// The pair forces of block `b` into `f` and `tq` (which it overwrites); `hist` is the
/// block's slice of the pair history, `list` and `prev` its touching lists of this and the
/// last evaluation; `rec` (with `RECORD`, a separate instance so that the pass without a
/// record compiles as if it had none) receives each touching pair with its force. Returns
/// whether a contact tripped the overlap guard.
///
/// The block runs with the law [`ContactLaw::visit_fixed`] hands out, so that its run-time
/// choices are constants for the whole block (a table's fixed copy is made once per block,
/// not once per batch).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn accumulate<L: ContactLaw, G: Geometry, const RECORD: bool>(
    p2: &Phase2<'_, L, G>,
    b: usize,
    hist: &mut [L::History],
    x: &[Vec3],
    v: &[Vec3],
    o: &[Vec3],
    f: &mut [Vec3],
    tq: &mut [Vec3],
    list: &mut Vec<u32>,
    prev: &mut Vec<u32>,
    rec: Option<&mut Vec<super::PairRecord>>,
) -> bool {
    p2.s.law.visit_fixed(Block::<'_, '_, L, G, RECORD> { p2, b, hist, x, v, o, f, tq, list, prev, rec })
}

/// [`accumulate`]'s arguments, for the visit.
struct Block<'a, 'p, L: ContactLaw, G, const RECORD: bool> {
    p2: &'a Phase2<'p, L, G>,
    b: usize,
    hist: &'a mut [L::History],
    x: &'a [Vec3],
    v: &'a [Vec3],
    o: &'a [Vec3],
    f: &'a mut [Vec3],
    tq: &'a mut [Vec3],
    list: &'a mut Vec<u32>,
    prev: &'a mut Vec<u32>,
    rec: Option<&'a mut Vec<super::PairRecord>>,
}

impl<L: ContactLaw, G: Geometry, const RECORD: bool> LawVisitor<L::History> for Block<'_, '_, L, G, RECORD> {
    type Output = bool;

    #[inline(always)]
    fn visit<F: ContactLaw<History = L::History>>(self, law: &F) -> bool {
        let Block { p2, b, hist, x, v, o, f, tq, list, prev, rec } = self;
        accumulate_with::<L, F, G, RECORD>(p2, law, b, hist, x, v, o, f, tq, list, prev, rec)
    }
}

/// [`accumulate`] with the law `law` (the scene's, or its fixed equivalent).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn accumulate_with<L: ContactLaw, F: ContactLaw<History = L::History>, G: Geometry, const RECORD: bool>(
    p2: &Phase2<'_, L, G>,
    law: &F,
    b: usize,
    hist: &mut [L::History],
    x: &[Vec3],
    v: &[Vec3],
    o: &[Vec3],
    f: &mut [Vec3],
    tq: &mut [Vec3],
    list: &mut Vec<u32>,
    prev: &mut Vec<u32>,
    mut rec: Option<&mut Vec<super::PairRecord>>,
) -> bool {
    let s = p2.s;
    // Local copies: the compiler can then keep the law's constants (and the drum's length)
    // in registers across the stores to forces, which might otherwise alias.
    let (law, geometry, dt, frac) = (&law.clone(), &s.geometry.clone(), s.dt, s.frac);
    let too_deep = |overlap: f64, ri: f64, rj: f64| (overlap > frac * ri) | (overlap > frac * rj);
    let (first, second, boundary, bstart) = (s.first, s.second, s.boundary, s.boundary_start);
    let (lo, hi) = (s.blocks[b].0 as usize, s.blocks[b].1 as usize);
    let n_b = hi - lo;
    let (x, v, o, f, tq) = (&x[..n_b], &v[..n_b], &o[..n_b], &mut f[..n_b], &mut tq[..n_b]);
    let (rb, mb) = (&s.radii[lo..hi], &s.masses[lo..hi]);
    let (bres, incoming, incoming_start) = (p2.results, p2.incoming, p2.incoming_start);
    for j in lo..hi {
        let (mut fj, mut tj) = (Vec3::zeros(), Vec3::zeros());
        for &q in &incoming[incoming_start[j] as usize..incoming_start[j + 1] as usize] {
            let r = &bres[q as usize];
            fj -= r.force;
            tj += r.torque_j;
        }
        f[j - lo] = fj;
        tq[j - lo] = tj;
    }
    let range = s.pair_range(b);
    let k0 = range.start;
    // Pass A: which of the block's pairs touch (cross-block pairs always pass, their
    // forces are in the buffer). Branch-free (vectorised where the CPU allows), so the
    // unpredictable contact test costs no mispredictions.
    std::mem::swap(list, prev);
    list.clear();
    list.resize(range.len(), 0);
    let ls = list.as_mut_slice();
    let (fs, ss) = (&first[range.clone()], &second[range.clone()]);
    let m_b = fs.len();
    let hist = &mut hist[..m_b];
    let may_cross = bstart[b + 1] > bstart[b];
    let kept = if F::HAS_REACH {
        touching_pairs::<G, true>(geometry, fs, ss, lo, x, rb, law.reach(), may_cross, 0, ls, 0)
    } else {
        touching_pairs::<G, false>(geometry, fs, ss, lo, x, rb, 0.0, may_cross, 0, ls, 0)
    };
    list.truncate(kept);
    clear_ended::<L>(hist, list, prev, p2.lists_valid);
    // Pass B: the touching pairs, in batches of LANES evaluated side by side, then
    // accumulated in ascending pair order.
    let mut slot = bstart[b] as usize;
    let mut w = false;
    let mut batch = ContactBatch::default();
    let mut out = BatchForces::default();
    let mut hl = [L::History::default(); LANES];
    // Own pairs fill the batch; cross-block pairs get no lane. Each run of the list up to a
    // full batch (or the end) is accumulated in order once evaluated.
    let (mut start, mut filled) = (0, 0);
    let n_list = list.len();
    for pos in 0..n_list {
        let q = list[pos] as usize;
        let (il, jl) = (fs[q] as usize - lo, ss[q] as usize - lo);
        if jl < n_b {
            let d = geometry.min_image(x[il] - x[jl]);
            let dv = v[il] - v[jl];
            let (wi, wj) = (&o[il], &o[jl]);
            for a in 0..3 {
                batch.d[a][filled] = d[a];
                batch.dv[a][filled] = dv[a];
                batch.wi[a][filled] = wi[a];
                batch.wj[a][filled] = wj[a];
            }
            batch.r[0][filled] = rb[il];
            batch.r[1][filled] = rb[jl];
            batch.m[0][filled] = mb[il];
            batch.m[1][filled] = mb[jl];
            if F::NEEDS_IDS {
                batch.id[0][filled] = s.ids[lo + il];
                batch.id[1][filled] = s.ids[lo + jl];
            }
            if F::NEEDS_SPECIES {
                batch.species[0][filled] = s.species[lo + il];
                batch.species[1][filled] = s.species[lo + jl];
            }
            hl[filled] = hist[q];
            filled += 1;
        }
        if filled < LANES && pos + 1 < n_list {
            continue;
        }
        contact_batch(law, &batch, &mut hl, dt, &mut out, filled);
        let mut l = 0;
        for &q in &list[start..=pos] {
            let q = q as usize;
            let (il, jl) = (fs[q] as usize - lo, ss[q] as usize - lo);
            if jl < n_b {
                hist[q] = hl[l];
                let force = vec3(out.force[0][l], out.force[1][l], out.force[2][l]);
                let ti = vec3(out.torque_i[0][l], out.torque_i[1][l], out.torque_i[2][l]);
                let tj = vec3(out.torque_j[0][l], out.torque_j[1][l], out.torque_j[2][l]);
                f[il] += force;
                tq[il] += ti;
                f[jl] -= force;
                tq[jl] += tj;
                w |= too_deep(out.overlap[l], rb[il], rb[jl]);
                if RECORD && let Some(rec) = rec.as_deref_mut() {
                    rec.push((fs[q], ss[q], vec3(batch.d[0][l], batch.d[1][l], batch.d[2][l]), force));
                }
                l += 1;
            } else {
                // Cross-block pairs are in `boundary` in the same ascending order.
                while boundary[slot] as usize != k0 + q {
                    slot += 1;
                }
                let r = &bres[slot];
                f[il] += r.force;
                tq[il] += r.torque_i;
                // Cross-block pairs are listed whether or not they touch.
                if RECORD
                    && let Some(rec) = rec.as_deref_mut()
                    && crate::contact::kernel::in_range::<F>(
                        &p2.cross_d[slot],
                        rb[il],
                        s.radii[ss[q] as usize],
                        if F::HAS_REACH { law.reach() } else { 0.0 },
                    )
                {
                    rec.push((fs[q], ss[q], p2.cross_d[slot], r.force));
                }
            }
        }
        (start, filled) = (pos + 1, 0);
    }
    w
}

/// Ended contacts drop their history. Only the pairs that touched in the last evaluation
/// can hold one: those of `prev` missing from `list` (both ascending; nearly all match, so
/// the branches predict well). Without a valid `prev` (after a rebuild or a re-plan), every
/// pair that is not kept is cleared.
#[inline(always)]
fn clear_ended<L: ContactLaw>(hist: &mut [L::History], list: &[u32], prev: &[u32], prev_valid: bool) {
    let kept = list.len();
    if prev_valid {
        let mut at = 0;
        for &q in prev {
            while at < kept && list[at] < q {
                at += 1;
            }
            if at == kept || list[at] != q {
                hist[q as usize] = L::History::default();
            }
        }
    } else {
        let mut at = 0;
        for (q, h) in hist.iter_mut().enumerate() {
            if at < kept && list[at] as usize == q {
                at += 1;
            } else {
                *h = L::History::default();
            }
        }
    }
}
