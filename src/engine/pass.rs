//! The force pass: phase 1 (cross-block pairs), then phase 2 (each block's pairs, walls and
//! gravity, guard and fused update) on the thread team or rayon, and the state every stage
//! shares. Each particle's force is summed in the same order whatever the blocking.

use std::time::Instant;

use rayon::prelude::*;

use super::guard::{self, Worst};
use super::{Forces, PairResult, cross, pairs, update, walls};
use crate::contact::ContactLaw;
use crate::geometry::{Geometry, WallClock};
use crate::integrator::ParticleUpdate;
use crate::math::Vec3;
use crate::neighbour::NeighbourList;
use crate::particles::Particles;

impl<L: ContactLaw, G: Geometry> Forces<'_, L, G> {
    /// Contact forces, wall forces and gravity, accumulated per particle in ascending pair
    /// order whatever the blocking, so the result is bitwise independent of thread count.
    ///
    /// Phase 1 ([`cross`]) evaluates the pairs that cross blocks into a buffer. Phase 2 runs
    /// the blocks in parallel: each particle starts from its incoming cross-block
    /// contributions (all of which precede the block's own pairs in pair order), then the
    /// block's pairs are evaluated in order and added to both members directly ([`pairs`]),
    /// then walls and gravity ([`walls`]). After that the block's forces are final and
    /// phase 2 reads and writes only the block's own particles, so an integrator's `update`
    /// runs on the block right away ([`update`]), followed by the periodic wrap and the
    /// displacement check of the next rebuild test.
    pub(super) fn contact_forces<T, U>(&mut self, p: &mut Particles, dt: f64, update: Option<(&mut [T], &U)>) -> Pass
    where
        T: Send,
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        let nl = &self.contacts.neighbours;
        let blocks = &self.engine.blocks;
        let shared = Shared {
            law: &self.model.law,
            wall_law: &self.model.wall_law,
            geometry: &self.model.geometry,
            dt,
            frac: self.model.max_overlap_fraction,
            gravity: self.model.gravity,
            clock: WallClock::new(self.clock.time, self.clock.angle),
            wall_slots: self.contacts.wall_slots,
            slot_of: &self.contacts.slot_of,
            period: self.model.geometry.period().unwrap_or(0.0),
            neighbours: nl,
            first: nl.first(),
            second: nl.second(),
            radii: &p.radii,
            masses: &p.masses,
            ids: &p.ids,
            species: &p.species,
            blocks,
            boundary: &self.engine.boundary,
            boundary_start: &self.engine.boundary_start,
        };

        // Split the per-pair history by block.
        let mut hist_chunks: Vec<&mut [L::History]> = Vec::with_capacity(blocks.len());
        {
            let mut rest: &mut [L::History] = &mut self.contacts.pair_history;
            let mut at = 0;
            for b in 0..blocks.len() {
                let r = shared.pair_range(b);
                let (_, tail) = std::mem::take(&mut rest).split_at_mut(r.start - at);
                let (mine, tail) = tail.split_at_mut(r.len());
                hist_chunks.push(mine);
                rest = tail;
                at = r.end;
            }
        }

        // Phase 1: cross-block pairs into the buffer (reads every block's particles).
        let worst = cross::evaluate(
            &shared,
            (&p.positions, &p.velocities, &p.angular_velocities),
            &mut hist_chunks,
            &mut self.engine.boundary_results,
            self.engine.team.as_ref(),
        );

        // What the pass records, when asked: the cross-block branches now (phase 2 moves
        // positions), the rows per block during phase 2.
        let (mut pair_rows, mut wall_rows, cross_d): (Vec<_>, Vec<_>, &[Vec3]) = match self.record.as_deref_mut() {
            Some(rec) => {
                rec.time = self.clock.time;
                rec.cross_d.clear();
                rec.cross_d.extend(self.engine.boundary.iter().map(|&k| {
                    let (i, j) = (shared.first[k as usize] as usize, shared.second[k as usize] as usize);
                    shared.geometry.min_image(p.positions[i] - p.positions[j])
                }));
                rec.pairs.resize_with(blocks.len(), Vec::new);
                rec.pairs.iter_mut().for_each(Vec::clear);
                rec.walls.resize_with(blocks.len(), Vec::new);
                rec.walls.iter_mut().for_each(Vec::clear);
                (rec.pairs.iter_mut().map(Some).collect(), rec.walls.iter_mut().map(Some).collect(), &rec.cross_d[..])
            }
            None => (Vec::new(), Vec::new(), &[]),
        };
        pair_rows.resize_with(blocks.len(), || None);
        wall_rows.resize_with(blocks.len(), || None);

        // Phase 2: blocks in parallel, accumulating directly, then the update.
        let mut lists = std::mem::take(&mut self.engine.pair_lists);
        lists.resize_with(blocks.len(), Vec::new);
        let mut previous = std::mem::take(&mut self.engine.previous_lists);
        previous.resize_with(blocks.len(), Vec::new);
        let phase2 = Phase2 {
            s: &shared,
            results: &self.engine.boundary_results,
            incoming: &self.engine.incoming,
            incoming_start: &self.engine.incoming_start,
            reference: nl.reference(),
            inv_masses: &p.inv_masses,
            inv_inertias: &p.inv_inertias,
            // Stays false if the pass panics half way.
            lists_valid: std::mem::take(&mut self.engine.lists_valid),
            cross_d,
            owned: self.owned.unwrap_or((0, p.positions.len())),
        };
        let (mut e_rest, update) = match update {
            Some((e, u)) => {
                assert_eq!(e.len(), p.positions.len(), "one extra item per particle");
                (Some(e), Some(u))
            }
            None => (None, None),
        };
        let mut items = Vec::with_capacity(blocks.len());
        {
            let mut x_rest: &mut [Vec3] = &mut p.positions;
            let mut v_rest: &mut [Vec3] = &mut p.velocities;
            let mut o_rest: &mut [Vec3] = &mut p.angular_velocities;
            let mut im_rest: &mut [i32] = &mut p.images;
            let mut f_rest: &mut [Vec3] = &mut p.forces;
            let mut t_rest: &mut [Vec3] = &mut p.torques;
            let mut w_rest: &mut [L::History] = &mut self.contacts.wall_history;
            let lists = lists.iter_mut().zip(previous.iter_mut());
            let rows = pair_rows.into_iter().zip(wall_rows);
            for (((b, hist), (list, prev)), (pair_rec, wall_rec)) in
                hist_chunks.into_iter().enumerate().zip(lists).zip(rows)
            {
                let len = (blocks[b].1 - blocks[b].0) as usize;
                let (x, v, o) = (cut(&mut x_rest, len), cut(&mut v_rest, len), cut(&mut o_rest, len));
                let (f, tq) = (cut(&mut f_rest, len), cut(&mut t_rest, len));
                let (im, wh) = (cut(&mut im_rest, len), cut(&mut w_rest, len * self.contacts.wall_slots));
                let e = e_rest.as_mut().map(|rest| cut(rest, len));
                items.push(BlockData { b, hist, x, v, o, im, f, tq, wh, e, list, prev, pair_rec, wall_rec });
            }
        }
        let block = |data: BlockData<'_, L::History, T>| phase2.block(data, update);
        let none = Pass { worst: Worst::NONE, finite: true, displacement2: 0.0 };
        let pass = match &self.engine.team {
            Some(team) => {
                let timed = |item: BlockData<'_, L::History, T>| {
                    let t0 = Instant::now();
                    let pass = block(item);
                    (pass, t0.elapsed().as_secs_f64())
                };
                let out = team.map(items, timed);
                if self.engine.block_busy.len() == out.len() {
                    for (acc, (_, secs)) in self.engine.block_busy.iter_mut().zip(&out) {
                        *acc += secs;
                    }
                }
                out.into_iter().map(|(p, _)| p).fold(none, Pass::combine)
            }
            None => items.into_par_iter().map(block).reduce(|| none, Pass::combine),
        };
        self.engine.pair_lists = lists;
        self.engine.previous_lists = previous;
        self.engine.lists_valid = true;
        Pass { worst: Worst::max(worst, pass.worst), ..pass }
    }
}

/// What every stage of one force pass reads and nobody writes during it.
pub(super) struct Shared<'a, L, G> {
    pub(super) law: &'a L,
    pub(super) wall_law: &'a L,
    pub(super) geometry: &'a G,
    /// History advance of this evaluation, s.
    pub(super) dt: f64,
    /// Overlap guard: the largest overlap allowed, as a fraction of the smaller radius (a
    /// contact trips it when overlap > frac · min(r_i, r_j), tested without `min`'s NaN
    /// handling; the kernels copy it into a local first).
    pub(super) frac: f64,
    pub(super) gravity: Vec3,
    /// Where the walls are: time and container angle at the start of the step.
    pub(super) clock: WallClock,
    /// Wall-history slots per particle, and each wall's slot (see
    /// [`ContactState::wall_history`](crate::neighbour::ContactState)).
    pub(super) wall_slots: usize,
    pub(super) slot_of: &'a [u16],
    /// Axial period, m (0 without one).
    pub(super) period: f64,
    pub(super) neighbours: &'a NeighbourList,
    pub(super) first: &'a [u32],
    pub(super) second: &'a [u32],
    pub(super) radii: &'a [f64],
    pub(super) masses: &'a [f64],
    /// Particle ids (gathered into the batches only for a law with `NEEDS_IDS`).
    pub(super) ids: &'a [u32],
    /// Particle species (gathered only for a law with `NEEDS_SPECIES`).
    pub(super) species: &'a [u16],
    pub(super) blocks: &'a [(u32, u32)],
    pub(super) boundary: &'a [u32],
    pub(super) boundary_start: &'a [u32],
}

impl<L, G> Shared<'_, L, G> {
    /// The pair-list slots of block `b`.
    pub(super) fn pair_range(&self, b: usize) -> std::ops::Range<usize> {
        let (lo, hi) = self.blocks[b];
        self.neighbours.row_start(lo as usize)..self.neighbours.row_start(hi as usize)
    }
}

/// What phase 2 reads besides [`Shared`]: phase 1's results and the particles' constants.
pub(super) struct Phase2<'a, L, G> {
    pub(super) s: &'a Shared<'a, L, G>,
    pub(super) results: &'a [PairResult],
    pub(super) incoming: &'a [u32],
    pub(super) incoming_start: &'a [u32],
    pub(super) reference: Option<&'a [Vec3]>,
    pub(super) inv_masses: &'a [f64],
    pub(super) inv_inertias: &'a [f64],
    pub(super) lists_valid: bool,
    /// The branch of each cross-block pair by boundary slot, when the pass records its
    /// contacts (empty otherwise).
    pub(super) cross_d: &'a [Vec3],
    /// The particles the update moves, `[lo, hi)` (every particle but under `mpi`).
    pub(super) owned: (usize, usize),
}

impl<L: ContactLaw, G: Geometry> Phase2<'_, L, G> {
    /// One block of phase 2: pairs, walls and gravity, the guard, then the update.
    #[inline(always)]
    fn block<T, U>(&self, d: BlockData<'_, L::History, T>, update: Option<&U>) -> Pass
    where
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        let BlockData { b, hist, x, v, o, im, f, tq, wh, e, list, prev, pair_rec, wall_rec } = d;
        let (lo, hi) = (self.s.blocks[b].0 as usize, self.s.blocks[b].1 as usize);
        // Every per-particle slice of the block has length n_b, so one bounds check per
        // local index covers them all.
        let n_b = hi - lo;
        let (x, v, o, f, tq) = (&mut x[..n_b], &mut v[..n_b], &mut o[..n_b], &mut f[..n_b], &mut tq[..n_b]);
        let wh = &mut wh[..n_b * self.s.wall_slots];
        // Recording is a separate instance of each stage: without it the code is as before.
        let deep = match (pair_rec, wall_rec) {
            (None, None) => {
                pairs::accumulate::<L, G, false>(self, b, hist, x, v, o, f, tq, list, prev, None)
                    | walls::accumulate::<L, G, false>(self.s, lo, x, v, o, f, tq, wh, None)
            }
            (pr, wr) => {
                pairs::accumulate::<L, G, true>(self, b, hist, x, v, o, f, tq, list, prev, pr)
                    | walls::accumulate::<L, G, true>(self.s, lo, x, v, o, f, tq, wh, wr)
            }
        };
        // The culprit is named from the state the forces saw, before any update.
        let worst = if deep { guard::culprit(self.s, b, x) } else { Worst::NONE };
        match (update, e) {
            (Some(update), Some(e)) => {
                update::apply(self, lo, update, x, v, o, f, tq, &mut im[..n_b], &mut e[..n_b], worst)
            }
            _ => Pass { worst, finite: true, displacement2: f64::INFINITY },
        }
    }
}

impl Pass {
    fn combine(a: Pass, b: Pass) -> Pass {
        Pass {
            worst: Worst::max(a.worst, b.worst),
            finite: a.finite & b.finite,
            displacement2: a.displacement2.max(b.displacement2),
        }
    }
}

/// Outcome of one force pass.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pass {
    /// Deepest overlap, when one exceeded the guard (`Worst::NONE` otherwise).
    pub(super) worst: Worst,
    /// Whether every update call returned true.
    pub(super) finite: bool,
    /// Largest squared displacement since the last build, after the update (infinite
    /// without an update or without a list).
    pub(super) displacement2: f64,
}

/// Splits the first `len` items off `rest`.
pub(super) fn cut<'a, X>(rest: &mut &'a mut [X], len: usize) -> &'a mut [X] {
    let (mine, tail) = std::mem::take(rest).split_at_mut(len);
    *rest = tail;
    mine
}

/// One block's share of the per-particle and per-pair arrays in phase 2.
pub(super) struct BlockData<'a, H, T> {
    pub(super) b: usize,
    pub(super) hist: &'a mut [H],
    pub(super) x: &'a mut [Vec3],
    pub(super) v: &'a mut [Vec3],
    pub(super) o: &'a mut [Vec3],
    pub(super) im: &'a mut [i32],
    pub(super) f: &'a mut [Vec3],
    pub(super) tq: &'a mut [Vec3],
    pub(super) wh: &'a mut [H],
    pub(super) e: Option<&'a mut [T]>,
    pub(super) list: &'a mut Vec<u32>,
    pub(super) prev: &'a mut Vec<u32>,
    /// The block's recorded rows, when the pass records its contacts.
    pub(super) pair_rec: Option<&'a mut Vec<super::PairRecord>>,
    pub(super) wall_rec: Option<&'a mut Vec<super::WallRecord>>,
}
