//! Phase 1: the pairs whose members lie in different blocks, evaluated into a buffer before
//! the blocks run, in pieces of about equal length so that every thread takes a share.
//!
//! Reads every block's particles and writes only the buffer and these pairs' histories;
//! phase 2 adds each result to its two particles at the place the pair has in pair order.

use rayon::prelude::*;

use super::batch::{BatchForces, ContactBatch, LANES, contact_batch};
use super::guard::Worst;
use super::raw::team::Team;
use super::{Shared, cut};
use crate::contact::ContactLaw;
use crate::contact::kernel::in_range;
use crate::geometry::Geometry;
use crate::math::{Vec3, vec3};

/// Result of one pair's force evaluation, kept aligned with the cross-block pair index.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PairResult {
    pub(super) force: Vec3,
    pub(super) torque_i: Vec3,
    pub(super) torque_j: Vec3,
}

/// One piece of phase 1: the first pair slot its history starts at, its cross-block pairs,
/// their history and their result slots.
type Piece<'a, H> = (usize, &'a [u32], &'a mut [H], &'a mut [PairResult]);

/// Evaluates every cross-block pair into `results`; returns the deepest overlap when one
/// trips the guard.
pub(super) fn evaluate<L: ContactLaw, G: Geometry>(
    s: &Shared<'_, L, G>,
    (positions, velocities, omegas): (&[Vec3], &[Vec3], &[Vec3]),
    hist_chunks: &mut [&mut [L::History]],
    results: &mut [PairResult],
    team: Option<&Team>,
) -> Worst {
    let (boundary, bstart) = (s.boundary, s.boundary_start);
    if boundary.is_empty() {
        return Worst::NONE;
    }
    // Four pieces per thread, dealt round-robin, balance well on any thread count.
    let piece = boundary.len().div_ceil(4 * rayon::current_num_threads().max(1)).max(64);
    let mut items: Vec<Piece<'_, L::History>> = Vec::new();
    let mut res_rest: &mut [PairResult] = results;
    for (b, h) in hist_chunks.iter_mut().enumerate() {
        let (s1, range) = (bstart[b + 1] as usize, s.pair_range(b));
        let mut h_rest: &mut [L::History] = h;
        let (mut base, mut at) = (range.start, bstart[b] as usize);
        while at < s1 {
            let e = (at + piece).min(s1);
            // The piece's history runs up to the next piece's first pair.
            let end = if e < s1 { boundary[e] as usize } else { range.end };
            items.push((base, &boundary[at..e], cut(&mut h_rest, end - base), cut(&mut res_rest, e - at)));
            (base, at) = (end, e);
        }
    }
    let one = |item: Piece<'_, L::History>| piece_forces(s, (positions, velocities, omegas), item);
    match team {
        Some(team) => team.map(items, one).into_iter().fold(Worst::NONE, Worst::max),
        None => items.into_par_iter().map(one).reduce(|| Worst::NONE, Worst::max),
    }
}

/// One piece: touching pairs collected into batches of [`LANES`] and evaluated together.
fn piece_forces<L: ContactLaw, G: Geometry>(
    s: &Shared<'_, L, G>,
    (positions, velocities, omegas): (&[Vec3], &[Vec3], &[Vec3]),
    (base, pairs, hist, res): Piece<'_, L::History>,
) -> Worst {
    let (first, second, radii, masses) = (s.first, s.second, s.radii, s.masses);
    // Local copies, as in phase 2.
    let (law, geometry, dt, frac) = (&s.law.clone(), &s.geometry.clone(), s.dt, s.frac);
    let too_deep = |overlap: f64, ri: f64, rj: f64| (overlap > frac * ri) | (overlap > frac * rj);
    let reach = if L::HAS_REACH { law.reach() } else { 0.0 };
    let mut w = false;
    let mut batch = ContactBatch::default();
    let mut out = BatchForces::default();
    let mut hl = [L::History::default(); LANES];
    let mut slots = [0usize; LANES];
    let mut filled = 0;
    let mut flush = |filled: usize,
                     batch: &ContactBatch,
                     hl: &mut [L::History; LANES],
                     slots: &[usize; LANES],
                     hist: &mut [L::History],
                     res: &mut [PairResult]| {
        contact_batch(law, batch, hl, dt, &mut out, filled);
        for l in 0..filled {
            let k = pairs[slots[l]] as usize;
            hist[k - base] = hl[l];
            res[slots[l]] = PairResult {
                force: vec3(out.force[0][l], out.force[1][l], out.force[2][l]),
                torque_i: vec3(out.torque_i[0][l], out.torque_i[1][l], out.torque_i[2][l]),
                torque_j: vec3(out.torque_j[0][l], out.torque_j[1][l], out.torque_j[2][l]),
            };
            w |= too_deep(out.overlap[l], batch.r[0][l], batch.r[1][l]);
        }
    };
    for (slot, &k) in pairs.iter().enumerate() {
        let k = k as usize;
        let (i, j) = (first[k] as usize, second[k] as usize);
        let d = geometry.min_image(positions[i] - positions[j]);
        let h = &mut hist[k - base];
        if !in_range::<L>(&d, radii[i], radii[j], reach) {
            *h = L::History::default();
            res[slot] = PairResult::default();
            continue;
        }
        let dv = velocities[i] - velocities[j];
        for a in 0..3 {
            batch.d[a][filled] = d[a];
            batch.dv[a][filled] = dv[a];
            batch.wi[a][filled] = omegas[i][a];
            batch.wj[a][filled] = omegas[j][a];
        }
        batch.r[0][filled] = radii[i];
        batch.r[1][filled] = radii[j];
        batch.m[0][filled] = masses[i];
        batch.m[1][filled] = masses[j];
        if L::NEEDS_IDS {
            batch.id[0][filled] = s.ids[i];
            batch.id[1][filled] = s.ids[j];
        }
        if L::NEEDS_SPECIES {
            batch.species[0][filled] = s.species[i];
            batch.species[1][filled] = s.species[j];
        }
        hl[filled] = *h;
        slots[filled] = slot;
        filled += 1;
        if filled == LANES {
            flush(filled, &batch, &mut hl, &slots, hist, res);
            filled = 0;
        }
    }
    if filled > 0 {
        flush(filled, &batch, &mut hl, &slots, hist, res);
    }
    if !w {
        return Worst::NONE;
    }
    let mut worst = Worst::NONE;
    for &k in pairs {
        let (i, j) = (first[k as usize] as usize, second[k as usize] as usize);
        let d = geometry.min_image(positions[i] - positions[j]);
        worst = Worst::max(worst, Worst::pair(i, j, radii[i], radii[j], d));
    }
    worst
}
