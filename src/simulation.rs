//! The builder, the simulation loop, and observers.
//!
//! [`SimulationBuilder`] composes a geometry, a contact law and an integrator, validates
//! every setting, and returns a [`Simulation`] that other crates drive step by step.
//! Composition is generic: `Simulation<L, G, I>` is monomorphised for the law, geometry
//! and integrator it holds, so the hot loop contains only what the scene needs. Observers
//! are the one coarse-grained `dyn` hook.

use std::any::Any;
use std::time::Instant;

use rayon::prelude::*;

use crate::contact::{
    BatchForces, ContactBatch, ContactLaw, LANES, LinearSpringDashpot, WallBatch, contact_batch, touching,
    touching_pairs, wall_batch, wall_kernel,
};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::geometry::{FreeSpace, Geometry, WallContact, WallKind};
use crate::integrator::{AdamsBashforth3, ForceField, Integrator, ParticleUpdate};
use crate::math::{Vec3, vec3};
use crate::neighbour::NeighbourList;
use crate::particles::{Fill, ParticleInit, Particles, SizeDistribution, lattice_fill};

/// Most threads a simulation may ask for (far past any core count; a pool of tens of
/// thousands of threads takes minutes to start).
const MAX_THREADS: usize = 1024;

/// Gravity of Table 1: 9.81 m/s² along −y, perpendicular to the drum axis.
pub const TABLE1_GRAVITY: Vec3 = Vec3::new(0.0, -9.81, 0.0);

/// What an observer sees: the state after a step.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Steps taken so far.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Rotation angle of the drum shell, rad.
    pub phase: f64,
    /// The particles.
    pub particles: &'a Particles,
}

/// A hook called every `interval` steps with the current [`Frame`].
///
/// Any `FnMut(&Frame) + Send + 'static` closure is an observer.
pub trait Observer: Any + Send {
    /// Called after every `interval`-th step (and once at attach time, with the state then).
    fn observe(&mut self, frame: &Frame<'_>);
    /// State to keep in a checkpoint (default: none, for stateless observers).
    fn save(&self) -> Option<Vec<u8>> {
        None
    }
    /// Restores what [`Observer::save`] returned.
    fn load(&mut self, bytes: &[u8]) -> Result<()> {
        let _ = bytes;
        Ok(())
    }
}

impl<F: FnMut(&Frame<'_>) + Send + 'static> Observer for F {
    fn observe(&mut self, frame: &Frame<'_>) {
        self(frame)
    }
}

/// Handle to an attached observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ObserverId(usize);

/// Result of one pair's force evaluation, kept aligned with the pair list.
#[derive(Debug, Clone, Copy, Default)]
struct PairResult {
    force: Vec3,
    torque_i: Vec3,
    torque_j: Vec3,
}

/// Worst overlap seen in one force evaluation: overlap / radius, particle index, other.
#[derive(Debug, Clone, Copy)]
struct Worst {
    i: usize,
    other: Other,
    overlap: f64,
    radius: f64,
}

#[derive(Debug, Clone, Copy)]
enum Other {
    None,
    Particle(usize),
    Wall(WallKind),
}

impl Worst {
    const NONE: Worst = Worst { i: usize::MAX, other: Other::None, overlap: 0.0, radius: 1.0 };
    /// Pair (i, j) at separation `d` (minimum image), or `NONE` when apart.
    #[inline]
    fn pair(i: usize, j: usize, ri: f64, rj: f64, d: Vec3) -> Worst {
        let overlap = ri + rj - d.norm();
        if overlap > 0.0 { Worst { i, other: Other::Particle(j), overlap, radius: ri.min(rj) } } else { Worst::NONE }
    }
    /// Deterministic maximum of overlap / radius (compared without dividing): the larger
    /// ratio wins, ties go to the lower index.
    #[inline(always)]
    fn max(a: Worst, b: Worst) -> Worst {
        let (lhs, rhs) = (b.overlap * a.radius, a.overlap * b.radius);
        if lhs > rhs || (lhs == rhs && b.i < a.i) { b } else { a }
    }
}

/// Wall-clock time spent in each stage of the step since the simulation was built, s.
///
/// Measured with `std::time::Instant` around each stage (a few calls per step, negligible).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// Periodic wrap and the displacement check of the rebuild criterion, when they run as
    /// a pass of their own (with the crate's integrators they run inside `forces`).
    pub wrap: f64,
    /// Neighbour-list rebuilds, history carried over.
    pub rebuild: f64,
    /// Pair contact forces, wall contacts and gravity, and the integrator update, wrap and
    /// displacement check fused into the same pass (`ForceField::compute_and_update`).
    pub forces: f64,
    /// Everything else in the step: the integrator's updates, the finite-state check,
    /// observers.
    pub other: f64,
}

impl StageTimes {
    /// Sum of all stages, s.
    pub fn total(&self) -> f64 {
        self.wrap + self.rebuild + self.forces + self.other
    }
}

/// Minimum items per parallel work item in the force loops.
const MIN_LEN: usize = 256;

/// Everything that evaluates forces: geometry, laws, neighbour list, contact history.
#[derive(Debug)]
struct Engine<L: ContactLaw, G: Geometry> {
    geometry: G,
    law: L,
    wall_law: L,
    gravity: Vec3,
    dt: f64,
    max_overlap_fraction: f64,
    neighbours: NeighbourList,
    pair_history: Vec<L::History>,
    wall_history: Vec<L::History>,
    /// Particle ranges of the blocks of the parallel force loop.
    blocks: Vec<(u32, u32)>,
    /// Pairs whose members lie in different blocks, ascending; `boundary_start[b]..` per block.
    boundary: Vec<u32>,
    boundary_start: Vec<u32>,
    boundary_results: Vec<PairResult>,
    /// For each particle, the slots of `boundary` in which it is the second member.
    incoming_start: Vec<u32>,
    incoming: Vec<u32>,
    /// Per-block scratch: the touching pairs of the current evaluation.
    pair_lists: Vec<Vec<u32>>,
    /// The touching pairs of the evaluation before, per block (swapped with `pair_lists`).
    previous_lists: Vec<Vec<u32>>,
    /// Whether `pair_lists` hold the touching pairs of the last evaluation under the current
    /// pair list and blocks: only those pairs can hold a history that needs clearing.
    lists_valid: bool,
    /// Per block of the current plan: seconds spent in phase 2 since the plan (team only),
    /// and the block's weight at planning.
    block_busy: Vec<f64>,
    block_weight: Vec<f64>,
    unwrapped: Vec<Vec3>,
    step: u64,
    time: f64,
    times: StageTimes,
    /// Reorder particles by cell at each rebuild.
    spatial_sort: bool,
    /// Set by `prepare` for integrators that evaluate forces before moving particles: the
    /// next evaluation may skip the displacement check.
    prepared: bool,
    /// Largest squared displacement since the last build, measured by the last fused
    /// force-and-update pass (positions not moved since); `prepare` uses it instead of a pass.
    pending_displacement: Option<f64>,
    /// An evaluation of the current step reported an excessive overlap after applying the
    /// update (cleared at the start of every step).
    completed_on_error: bool,
    /// Spinning threads for the step's parallel regions, while `run_steps` runs.
    team: Option<crate::team::Team>,
}

impl<L: ContactLaw, G: Geometry> Engine<L, G> {
    /// Wraps positions into the periodic cell and returns the largest squared displacement
    /// since the last neighbour build.
    fn wrap_and_displacement(&mut self, p: &mut Particles) -> f64 {
        let geometry = &self.geometry;
        let period = geometry.period().unwrap_or(0.0);
        match self.neighbours.reference() {
            None => {
                if geometry.period().is_some() {
                    p.positions
                        .par_iter_mut()
                        .zip(p.images.par_iter_mut())
                        .with_min_len(MIN_LEN)
                        .for_each(|(x, im)| x.z = geometry.wrap(x.z, im));
                }
                f64::INFINITY
            }
            Some(reference) => p
                .positions
                .par_iter_mut()
                .zip(p.images.par_iter_mut())
                .zip(reference.par_iter())
                .with_min_len(MIN_LEN)
                .map(|((x, im), r)| {
                    x.z = geometry.wrap(x.z, im);
                    let u = vec3(x.x, x.y, x.z + *im as f64 * period);
                    (u - r).norm_squared()
                })
                .reduce(|| 0.0, f64::max),
        }
    }

    fn rebuild(&mut self, p: &Particles, previous: Option<&[u32]>) {
        self.unwrapped.clear();
        self.unwrapped.extend((0..p.len()).map(|i| p.unwrapped_position(i)));
        self.neighbours.rebuild_reordered(
            &self.geometry,
            &p.positions,
            &self.unwrapped,
            &p.radii,
            &mut self.pair_history,
            previous,
        );
        self.plan_blocks(p.len());
    }

    /// Start of a step: wrap, check the rebuild criterion, and when a rebuild is due, first
    /// reorder particles (and the integrator's history) by cell.
    fn prepare<I: Integrator>(&mut self, p: &mut Particles, integrator: &mut I) {
        let t0 = Instant::now();
        let disp2 = match self.pending_displacement.take().filter(|_| I::UPDATE_ENDS_STEP) {
            Some(d) => d,
            None => self.wrap_and_displacement(p),
        };
        let t1 = Instant::now();
        self.times.wrap += (t1 - t0).as_secs_f64();
        if self.neighbours.needs_rebuild(disp2) {
            if self.spatial_sort {
                let order = self.neighbours.cell_order(&self.geometry, &p.positions, &p.radii);
                p.permute(&order);
                integrator.permute(&order);
                crate::particles::permute_vec(&mut self.wall_history, &order);
                self.rebuild(p, Some(&order));
            } else {
                self.rebuild(p, None);
            }
        }
        self.times.rebuild += t1.elapsed().as_secs_f64();
        // Only an integrator that evaluates forces before moving anything may skip the
        // test in its evaluation.
        self.prepared = I::FORCES_BEFORE_MOVING;
    }

    /// Re-plans the blocks for the current threading, once a pair list exists.
    fn replan(&mut self, n: usize) {
        if self.neighbours.reference().is_some() {
            self.plan_blocks(n);
        }
    }

    /// Splits the particles into contiguous blocks for the parallel force loop and indexes
    /// the pairs that cross from one block into a later one. Needs a built pair list (see
    /// [`Self::replan`]).
    fn plan_blocks(&mut self, n: usize) {
        self.lists_valid = false;
        let threads = rayon::current_num_threads();
        // A team runs one block per thread (balanced by weight below, fewest cross-block
        // pairs); rayon's work stealing gets four per thread to balance.
        let per_thread = if self.team.is_some() { 1 } else { 4 };
        let nb = if threads <= 1 { 1 } else { (per_thread * threads).min(n / 128).max(1) };
        // Equal work per block: a particle weighs as much as about two listed pairs. On the
        // team, each block's measured time per unit of weight since the last plan scales the
        // weight of the particles now in its index range (the block holding the cross-block
        // pairs is slower per weight). The blocking never changes a result, only the balance.
        let mut scale: Vec<(usize, f64)> = Vec::new();
        let (busy, weights) = (&self.block_busy, &self.block_weight);
        let total_busy: f64 = busy.iter().sum();
        if self.team.is_some() && busy.len() == nb && busy.len() == self.blocks.len() && total_busy > 0.0 {
            let total_weight: f64 = weights.iter().sum();
            for (b, &(_, hi)) in self.blocks.iter().enumerate() {
                let k = (busy[b] / total_busy) / (weights[b] / total_weight).max(f64::MIN_POSITIVE);
                scale.push((hi as usize, k.clamp(0.5, 2.0)));
            }
        }
        let pairs = |i: usize| 2 + self.neighbours.row_start(i + 1) - self.neighbours.row_start(i);
        let weight: Vec<f64> = {
            let mut at = 0;
            (0..n)
                .map(|i| {
                    while at + 1 < scale.len() && i >= scale[at].0 {
                        at += 1;
                    }
                    pairs(i) as f64 * scale.get(at).map_or(1.0, |s| s.1)
                })
                .collect()
        };
        let total: f64 = weight.iter().sum();
        self.blocks.clear();
        let mut lo = 0;
        let mut acc = 0.0;
        for (i, &wi) in weight.iter().enumerate() {
            if self.blocks.len() + 1 == nb {
                break;
            }
            acc += wi;
            if acc * nb as f64 >= total * (self.blocks.len() + 1) as f64 {
                self.blocks.push((lo as u32, (i + 1) as u32));
                lo = i + 1;
            }
        }
        self.blocks.push((lo as u32, n as u32));
        self.block_busy = vec![0.0; self.blocks.len()];
        self.block_weight =
            self.blocks.iter().map(|&(lo, hi)| (lo as usize..hi as usize).map(pairs).sum::<usize>() as f64).collect();
        let (first, second) = (self.neighbours.first(), self.neighbours.second());
        self.boundary.clear();
        self.boundary_start.clear();
        for &(lo, hi) in &self.blocks {
            self.boundary_start.push(self.boundary.len() as u32);
            for k in self.neighbours.row_start(lo as usize)..self.neighbours.row_start(hi as usize) {
                debug_assert!(first[k] >= lo && first[k] < hi);
                if second[k] >= hi {
                    self.boundary.push(k as u32);
                }
            }
        }
        self.boundary_start.push(self.boundary.len() as u32);
        self.boundary_results.resize(self.boundary.len(), PairResult::default());
        // Incoming boundary pairs per particle (second member), in ascending pair order.
        self.incoming_start.clear();
        self.incoming_start.resize(n + 1, 0);
        for &k in &self.boundary {
            self.incoming_start[second[k as usize] as usize + 1] += 1;
        }
        for j in 0..n {
            self.incoming_start[j + 1] += self.incoming_start[j];
        }
        self.incoming.clear();
        self.incoming.resize(self.boundary.len(), 0);
        let mut fill = self.incoming_start.clone();
        for (slot, &k) in self.boundary.iter().enumerate() {
            let j = second[k as usize] as usize;
            self.incoming[fill[j] as usize] = slot as u32;
            fill[j] += 1;
        }
    }

    /// Contact forces, wall forces and gravity, accumulated per particle in ascending pair
    /// order whatever the blocking, so the result is bitwise independent of thread count.
    ///
    /// Phase 1 evaluates the pairs that cross blocks into a buffer. Phase 2 runs the blocks
    /// in parallel: each particle starts from its incoming cross-block contributions (all of
    /// which precede the block's own pairs in pair order), then the block's pairs are
    /// evaluated in order and added to both members directly, then walls and gravity. After
    /// that the block's forces are final and phase 2 reads and writes only the block's own
    /// particles, so an integrator's `update` runs on the block right away, followed by the
    /// periodic wrap and the displacement check of the next rebuild test.
    fn contact_forces<T, U>(&mut self, p: &mut Particles, dt: f64, update: Option<(&mut [T], &U)>) -> Pass
    where
        T: Send,
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        let (geometry, law, wall_law, g, t) = (&self.geometry, &self.law, &self.wall_law, self.gravity, self.time);
        let nl = &self.neighbours;
        let (first, second) = (nl.first(), nl.second());
        let (radii, masses) = (&p.radii, &p.masses);
        let blocks = &self.blocks;
        let (boundary, bstart) = (&self.boundary, &self.boundary_start);
        let pair_range = |b: usize| nl.row_start(blocks[b].0 as usize)..nl.row_start(blocks[b].1 as usize);
        // Cheap per-contact test; the worst offender is searched only on failure.
        let frac = self.max_overlap_fraction;
        // overlap > frac · min(r_i, r_j), without `min`'s NaN handling.
        let too_deep = |overlap: f64, ri: f64, rj: f64| (overlap > frac * ri) | (overlap > frac * rj);

        // Split the per-pair history by block.
        let mut hist_chunks: Vec<&mut [L::History]> = Vec::with_capacity(blocks.len());
        {
            let mut rest: &mut [L::History] = &mut self.pair_history;
            let mut at = 0;
            for b in 0..blocks.len() {
                let r = pair_range(b);
                let (_, tail) = std::mem::take(&mut rest).split_at_mut(r.start - at);
                let (mine, tail) = tail.split_at_mut(r.len());
                hist_chunks.push(mine);
                rest = tail;
                at = r.end;
            }
        }

        // Phase 1: cross-block pairs into the buffer (reads every block's particles), in
        // pieces of about equal length so that every thread takes a share.
        let mut worst = Worst::NONE;
        if !boundary.is_empty() {
            let (positions, velocities, omegas) = (&p.positions, &p.velocities, &p.angular_velocities);
            // Four pieces per thread, dealt round-robin, balance well on any thread count.
            let piece = boundary.len().div_ceil(4 * rayon::current_num_threads().max(1)).max(64);
            let mut items = Vec::new();
            let mut res_rest: &mut [PairResult] = &mut self.boundary_results;
            for (b, h) in hist_chunks.iter_mut().enumerate() {
                let (s1, range) = (bstart[b + 1] as usize, pair_range(b));
                let mut h_rest: &mut [L::History] = h;
                let (mut base, mut s) = (range.start, bstart[b] as usize);
                while s < s1 {
                    let e = (s + piece).min(s1);
                    // The piece's history runs up to the next piece's first pair.
                    let end = if e < s1 { boundary[e] as usize } else { range.end };
                    items.push((base, &boundary[s..e], cut(&mut h_rest, end - base), cut(&mut res_rest, e - s)));
                    (base, s) = (end, e);
                }
            }
            let cross = |(base, pairs, hist, res): (usize, &[u32], &mut [L::History], &mut [PairResult])| {
                // Local copies, as in phase 2.
                let (law, geometry, dt) = (&law.clone(), &geometry.clone(), dt);
                let mut w = false;
                // Touching pairs are collected into a batch of LANES and evaluated together.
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
                    if !touching(&d, radii[i], radii[j]) {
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
            };
            worst = match &self.team {
                Some(team) => team.map(items, cross).into_iter().fold(Worst::NONE, Worst::max),
                None => items.into_par_iter().map(cross).reduce(|| Worst::NONE, Worst::max),
            };
        }

        // Phase 2: blocks in parallel, accumulating directly, then the update.
        let (bres, incoming, incoming_start) = (&self.boundary_results, &self.incoming, &self.incoming_start);
        let reference = nl.reference();
        let period = geometry.period().unwrap_or(0.0);
        let (inv_masses, inv_inertias) = (&p.inv_masses, &p.inv_inertias);
        let mut lists = std::mem::take(&mut self.pair_lists);
        lists.resize_with(blocks.len(), Vec::new);
        let mut previous = std::mem::take(&mut self.previous_lists);
        previous.resize_with(blocks.len(), Vec::new);
        // Stays false if the pass panics half way.
        let lists_valid = std::mem::take(&mut self.lists_valid);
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
            let mut w_rest: &mut [L::History] = &mut self.wall_history;
            let lists = lists.iter_mut().zip(previous.iter_mut());
            for ((b, hist), (list, prev)) in hist_chunks.into_iter().enumerate().zip(lists) {
                let len = (blocks[b].1 - blocks[b].0) as usize;
                let (x, v, o) = (cut(&mut x_rest, len), cut(&mut v_rest, len), cut(&mut o_rest, len));
                let (f, tq) = (cut(&mut f_rest, len), cut(&mut t_rest, len));
                let (im, wh) = (cut(&mut im_rest, len), cut(&mut w_rest, len));
                let e = e_rest.as_mut().map(|rest| cut(rest, len));
                items.push(BlockData { b, hist, x, v, o, im, f, tq, wh, e, list, prev });
            }
        }
        let block = |BlockData { b, hist, x, v, o, im, f, tq, wh, e, list, prev }: BlockData<'_, L::History, T>| {
            // Local copies: the compiler can then keep the law's constants (and the drum's
            // length) in registers across the stores to forces, which might otherwise alias.
            let (law, wall_law, geometry) = (&law.clone(), &wall_law.clone(), &geometry.clone());
            let (dt, frac, g, t, period) = (dt, frac, g, t, period);
            let too_deep = |overlap: f64, ri: f64, rj: f64| (overlap > frac * ri) | (overlap > frac * rj);
            let (lo, hi) = (blocks[b].0 as usize, blocks[b].1 as usize);
            // Every per-particle slice of the block has length n_b, so one bounds check per
            // local index covers them all.
            let n_b = hi - lo;
            let (x, v, o, f, tq) = (&mut x[..n_b], &mut v[..n_b], &mut o[..n_b], &mut f[..n_b], &mut tq[..n_b]);
            let (rb, mb) = (&radii[lo..hi], &masses[lo..hi]);
            for j in lo..hi {
                let (mut fj, mut tj) = (Vec3::zeros(), Vec3::zeros());
                for &s in &incoming[incoming_start[j] as usize..incoming_start[j + 1] as usize] {
                    let r = &bres[s as usize];
                    fj -= r.force;
                    tj += r.torque_j;
                }
                f[j - lo] = fj;
                tq[j - lo] = tj;
            }
            let range = pair_range(b);
            let k0 = range.start;
            // Pass A: which of the block's pairs touch (cross-block pairs always pass,
            // their forces are in the buffer). Branch-free (vectorised where the CPU
            // allows), so the unpredictable contact test costs no mispredictions.
            std::mem::swap(list, prev);
            list.clear();
            list.resize(range.len(), 0);
            let ls = list.as_mut_slice();
            let (fs, ss) = (&first[range.clone()], &second[range.clone()]);
            let m_b = fs.len();
            let hist = &mut hist[..m_b];
            let kept = touching_pairs(geometry, fs, ss, lo, x, rb, bstart[b + 1] > bstart[b], 0, ls, 0);
            list.truncate(kept);
            // Ended contacts drop their history. Only the pairs that touched in the last
            // evaluation can hold one: those of `prev` missing from `list` (both ascending;
            // nearly all match, so the branches predict well). Without a valid `prev` (after
            // a rebuild or a re-plan), every pair that is not kept is cleared.
            if lists_valid {
                let mut at = 0;
                for &q in prev.iter() {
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
            // Pass B: the touching pairs, in batches of LANES evaluated side by side, then
            // accumulated in ascending pair order.
            let mut slot = bstart[b] as usize;
            let mut w = false;
            let mut batch = ContactBatch::default();
            let mut out = BatchForces::default();
            let mut hl = [L::History::default(); LANES];
            // Own pairs fill the batch; cross-block pairs get no lane. Each run of the list
            // up to a full batch (or the end) is accumulated in order once evaluated.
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
                        l += 1;
                    } else {
                        // Cross-block pairs are in `boundary` in the same ascending order.
                        while boundary[slot] as usize != k0 + q {
                            slot += 1;
                        }
                        let r = &bres[slot];
                        f[il] += r.force;
                        tq[il] += r.torque_i;
                    }
                }
                (start, filled) = (pos + 1, 0);
            }
            let wh = &mut wh[..n_b];
            // Walls. A particle whose only wall contact is frictional (the shell) joins a
            // batch of LANES evaluated together; its wall force and gravity are added when
            // the batch is, so each particle's sum keeps its order (pairs, walls, gravity).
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
                            let (wf, wt) = wall_kernel(wall_law, &c, r, &v[il], &o[il], m, whi, dt);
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
            // The culprit is named from the state the forces saw, before any update.
            let mut worst = Worst::NONE;
            if w {
                for k in range.clone() {
                    let (i, j) = (first[k] as usize, second[k] as usize);
                    if j < hi {
                        let d = geometry.min_image(x[i - lo] - x[j - lo]);
                        worst = Worst::max(worst, Worst::pair(i, j, radii[i], radii[j], d));
                    }
                }
                for i in lo..hi {
                    let r = radii[i];
                    geometry.wall_contacts(&x[i - lo], r, t, |c| {
                        worst =
                            Worst::max(worst, Worst { i, other: Other::Wall(c.kind), overlap: c.overlap, radius: r });
                    });
                }
            }
            let (Some(update), Some(e)) = (update, e) else {
                return Pass { worst, finite: true, displacement2: f64::INFINITY };
            };
            let mut finite = true;
            let mut disp2 = 0.0f64;
            let (e, im) = (&mut e[..n_b], &mut im[..n_b]);
            let (imb, iib) = (&inv_masses[lo..hi], &inv_inertias[lo..hi]);
            let refb = reference.map(|r| &r[lo..hi]);
            for il in 0..n_b {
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
                if let Some(reference) = refb {
                    let u = vec3(xi.x, xi.y, xi.z + im[il] as f64 * period);
                    disp2 = disp2.max((u - reference[il]).norm_squared());
                }
            }
            if reference.is_none() {
                disp2 = f64::INFINITY;
            }
            Pass { worst, finite, displacement2: disp2 }
        };
        let none = Pass { worst: Worst::NONE, finite: true, displacement2: 0.0 };
        let pass = match &self.team {
            Some(team) => {
                let timed = |item: BlockData<'_, L::History, T>| {
                    let t0 = Instant::now();
                    let pass = block(item);
                    (pass, t0.elapsed().as_secs_f64())
                };
                let out = team.map(items, timed);
                if self.block_busy.len() == out.len() {
                    for (acc, (_, secs)) in self.block_busy.iter_mut().zip(&out) {
                        *acc += secs;
                    }
                }
                out.into_iter().map(|(p, _)| p).fold(none, Pass::combine)
            }
            None => items.into_par_iter().map(block).reduce(|| none, Pass::combine),
        };
        self.pair_lists = lists;
        self.previous_lists = previous;
        self.lists_valid = true;
        Pass { worst: Worst::max(worst, pass.worst), ..pass }
    }

    /// Forces (and, when given, the integrator's update), as [`ForceField`] promises.
    fn evaluate<T, U>(&mut self, p: &mut Particles, history_dt: f64, update: Option<(&mut [T], &U)>) -> Result<bool>
    where
        T: Send,
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        if !std::mem::take(&mut self.prepared) {
            // Positions moved inside the integrator's step (e.g. a Verlet drift).
            let t0 = Instant::now();
            let disp2 = self.wrap_and_displacement(p);
            let t1 = Instant::now();
            self.times.wrap += (t1 - t0).as_secs_f64();
            if self.neighbours.needs_rebuild(disp2) {
                self.rebuild(p, None);
            }
            self.times.rebuild += t1.elapsed().as_secs_f64();
        }
        let fused = update.is_some();
        let t2 = Instant::now();
        let pass = self.contact_forces(p, history_dt, update);
        self.times.forces += t2.elapsed().as_secs_f64();
        // After the fused update, positions are wrapped and the next step's rebuild test
        // needs no pass of its own.
        self.pending_displacement = if fused { Some(pass.displacement2) } else { None };
        if pass.worst.i != usize::MAX {
            self.completed_on_error = fused;
            let worst = pass.worst;
            let other = match worst.other {
                Other::Particle(j) => format!("particle {}", p.ids[j]),
                Other::Wall(WallKind::Shell) => "the shell".into(),
                Other::Wall(_) => "an end plate".into(),
                Other::None => "nothing".into(),
            };
            return Err(Error::ExcessiveOverlap {
                id: p.ids[worst.i],
                other,
                overlap: worst.overlap,
                radius: worst.radius,
                max_fraction: self.max_overlap_fraction,
                step: self.step,
            });
        }
        Ok(pass.finite)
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
struct Pass {
    /// Deepest overlap, when one exceeded the guard (`Worst::NONE` otherwise).
    worst: Worst,
    /// Whether every update call returned true.
    finite: bool,
    /// Largest squared displacement since the last build, after the update (infinite
    /// without an update or without a list).
    displacement2: f64,
}

/// Splits the first `len` items off `rest`.
fn cut<'a, X>(rest: &mut &'a mut [X], len: usize) -> &'a mut [X] {
    let (mine, tail) = std::mem::take(rest).split_at_mut(len);
    *rest = tail;
    mine
}

/// One block's share of the per-particle and per-pair arrays in phase 2.
struct BlockData<'a, H, T> {
    b: usize,
    hist: &'a mut [H],
    x: &'a mut [Vec3],
    v: &'a mut [Vec3],
    o: &'a mut [Vec3],
    im: &'a mut [i32],
    f: &'a mut [Vec3],
    tq: &'a mut [Vec3],
    wh: &'a mut [H],
    e: Option<&'a mut [T]>,
    list: &'a mut Vec<u32>,
    prev: &'a mut Vec<u32>,
}

impl<L: ContactLaw, G: Geometry> ForceField for Engine<L, G> {
    fn compute(&mut self, p: &mut Particles, history_dt: f64) -> Result<()> {
        self.evaluate::<(), fn(ParticleUpdate<'_>, &mut ()) -> bool>(p, history_dt, None).map(|_| ())
    }

    fn compute_and_update<T, U>(
        &mut self,
        p: &mut Particles,
        history_dt: f64,
        extra: &mut [T],
        update: U,
    ) -> Result<bool>
    where
        T: Send,
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        self.evaluate(p, history_dt, Some((extra, &update)))
    }
}

/// One active contact, as reported by [`Simulation::contacts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactInfo {
    /// Stable id of the first particle.
    pub id_i: u32,
    /// Stable id of the second particle.
    pub id_j: u32,
    /// Overlap, m.
    pub overlap: f64,
}

/// A running simulation: particles, forces, integrator, clock and observers.
///
/// Build one with [`SimulationBuilder`]. Other crates drive it with [`Simulation::step`],
/// [`Simulation::run_steps`] or [`Simulation::run_for`], and read the state through
/// [`Simulation::particles`].
pub struct Simulation<L: ContactLaw = LinearSpringDashpot, G: Geometry = FreeSpace, I: Integrator = AdamsBashforth3> {
    particles: Particles,
    engine: Engine<L, G>,
    integrator: I,
    time: f64,
    step: u64,
    /// Rotation angle of the shell, rad (integrated, so speed changes keep it continuous).
    phase: f64,
    pool: std::sync::Arc<rayon::ThreadPool>,
    observers: Vec<Option<(u64, Box<dyn Observer>)>>,
}

impl<L: ContactLaw, G: Geometry, I: Integrator> std::fmt::Debug for Simulation<L, G, I> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("particles", &self.particles.len())
            .field("geometry", &self.engine.geometry)
            .field("law", &self.engine.law)
            .field("integrator", &self.integrator.name())
            .field("time", &self.time)
            .field("step", &self.step)
            .finish()
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// Advances the simulation by one time step.
    ///
    /// On error the error names the particle and the step. A non-finite state stops the step
    /// where it was detected. An excessive overlap is found while the forces are evaluated;
    /// with the integrators of this crate (which update each particle as soon as its forces
    /// are final) the step is then completed before the error is returned, so the state and
    /// [`Self::steps`] are those after the step named in the error. Observers are not called
    /// for a step that ends with an error.
    pub fn step(&mut self) -> Result<()> {
        self.run_steps(1)
    }

    /// Advances by `n` steps (inside one entry into the thread pool, so prefer this to
    /// calling [`Self::step`] in a loop).
    pub fn run_steps(&mut self, n: u64) -> Result<()> {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            if n > 1 && crate::team::Team::worthwhile() {
                self.engine.team = Some(crate::team::Team::start());
                self.engine.replan(self.particles.len());
            }
            // The team ends (its threads return to the pool) however the steps end, a panic
            // (in an observer, a user's law or integrator) included.
            let r =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (0..n).try_for_each(|_| self.step_in_pool())));
            if self.engine.team.take().is_some() {
                self.engine.replan(self.particles.len());
            }
            r.unwrap_or_else(|payload| std::panic::resume_unwind(payload))
        })
    }

    fn step_in_pool(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let force_time = self.engine.times.total();
        let out = self.step_unmeasured();
        let elapsed = t0.elapsed().as_secs_f64();
        self.engine.times.other += elapsed - (self.engine.times.total() - force_time);
        out
    }

    fn step_unmeasured(&mut self) -> Result<()> {
        self.engine.completed_on_error = false;
        self.engine.step = self.step;
        self.engine.time = self.time;
        let dt = self.engine.dt;
        self.engine.prepare(&mut self.particles, &mut self.integrator);
        let stepped = self.integrator.step(&mut self.particles, &mut self.engine, dt).and_then(|()| {
            if I::CHECKS_FINITE { Ok(()) } else { crate::integrator::first_non_finite(&self.particles) }
        });
        if let Err(Error::NonFiniteState { id, what, .. }) = stepped {
            return Err(Error::NonFiniteState { id, what, step: self.step + 1 });
        }
        if stepped.is_err() && !std::mem::take(&mut self.engine.completed_on_error) {
            return stepped;
        }
        // Also after an overlap found by a fused force-and-update pass: the step is complete.
        self.step += 1;
        self.time = self.step as f64 * dt;
        self.phase += self.engine.geometry.angular_velocity() * dt;
        stepped?;
        self.notify();
        Ok(())
    }

    /// Advances by `seconds` of simulated time (rounded to whole steps).
    pub fn run_for(&mut self, seconds: f64) -> Result<()> {
        let n = (check_finite("run duration", seconds)?.max(0.0) / self.engine.dt).round() as u64;
        self.run_steps(n)
    }

    fn notify(&mut self) {
        if self.observers.is_empty() {
            return;
        }
        let frame = Frame {
            step: self.step,
            time: self.time,
            dt: self.engine.dt,
            phase: self.phase,
            particles: &self.particles,
        };
        for (interval, obs) in self.observers.iter_mut().flatten() {
            if self.step.is_multiple_of(*interval) {
                obs.observe(&frame);
            }
        }
    }

    /// Attaches an observer called every `interval` steps (≥ 1). It is called once right
    /// away with the current state.
    pub fn attach(&mut self, interval: u64, observer: impl Observer) -> ObserverId {
        let mut boxed: Box<dyn Observer> = Box::new(observer);
        let frame = Frame {
            step: self.step,
            time: self.time,
            dt: self.engine.dt,
            phase: self.phase,
            particles: &self.particles,
        };
        boxed.observe(&frame);
        self.observers.push(Some((interval.max(1), boxed)));
        ObserverId(self.observers.len() - 1)
    }

    /// The attached observer `id`, if it is of type `T`.
    pub fn observer<T: Observer>(&self, id: ObserverId) -> Option<&T> {
        let (_, o) = self.observers.get(id.0)?.as_ref()?;
        let any: &dyn Any = o.as_ref();
        any.downcast_ref::<T>()
    }

    /// Detaches observer `id` and gives it back.
    pub fn detach(&mut self, id: ObserverId) -> Option<Box<dyn Observer>> {
        self.observers.get_mut(id.0)?.take().map(|(_, o)| o)
    }

    /// Wall-clock time spent in each stage of the step so far.
    pub fn stage_times(&self) -> StageTimes {
        self.engine.times
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Rotation angle of the drum shell since the start, rad.
    pub fn phase(&self) -> f64 {
        self.phase
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.engine.dt
    }
    /// The geometry.
    pub fn geometry(&self) -> &G {
        &self.engine.geometry
    }
    /// The particle–particle law.
    pub fn law(&self) -> &L {
        &self.engine.law
    }
    /// The particle–wall law.
    pub fn wall_law(&self) -> &L {
        &self.engine.wall_law
    }
    /// The integrator.
    pub fn integrator(&self) -> &I {
        &self.integrator
    }
    /// Gravity, m/s².
    pub fn gravity(&self) -> Vec3 {
        self.engine.gravity
    }
    /// The neighbour list (pairs, rebuild count).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.engine.neighbours
    }
    /// Number of rayon threads the simulation runs on.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    /// Contact history of each pair in the neighbour list, in list order.
    pub fn pair_history(&self) -> &[L::History] {
        &self.engine.pair_history
    }
    /// Shell-contact history of each particle, by index.
    pub fn wall_history(&self) -> &[L::History] {
        &self.engine.wall_history
    }

    /// Particle–particle pairs that overlap in the current state.
    pub fn contacts(&self) -> Vec<ContactInfo> {
        let p = &self.particles;
        self.engine
            .neighbours
            .pairs()
            .filter_map(|(i, j)| {
                let (i, j) = (i as usize, j as usize);
                let d = self.engine.geometry.min_image(p.positions[i] - p.positions[j]);
                let overlap = p.radii[i] + p.radii[j] - d.norm();
                (overlap > 0.0).then(|| ContactInfo { id_i: p.ids[i], id_j: p.ids[j], overlap })
            })
            .collect()
    }

    /// Everything the run needs to continue, as checkpoint bytes (see [`crate::checkpoint`]).
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        use crate::checkpoint::HistoryData;
        let mut w = crate::checkpoint::Writer::default();
        w.bytes(self.fingerprint().as_bytes());
        w.u64(self.step);
        w.f64(self.time);
        w.f64(self.phase);
        let p = &self.particles;
        w.u32s(&p.ids);
        w.vecs(&p.positions);
        w.vecs(&p.velocities);
        w.vecs(&p.angular_velocities);
        w.f64s(&p.radii);
        w.f64s(&p.masses);
        w.f64s(&p.inv_masses);
        w.f64s(&p.inv_inertias);
        w.i32s(&p.images);
        w.vecs(&p.forces);
        w.vecs(&p.torques);
        self.engine.neighbours.save(&mut w);
        let mut h = Vec::new();
        self.engine.pair_history.iter().for_each(|x| x.store(&mut h));
        w.f64s(&h);
        h.clear();
        self.engine.wall_history.iter().for_each(|x| x.store(&mut h));
        w.f64s(&h);
        self.integrator.save(&mut w);
        w.u64(self.observers.len() as u64);
        for o in &self.observers {
            match o.as_ref().and_then(|(_, o)| o.save()) {
                Some(b) => {
                    w.u64(1);
                    w.bytes(&b);
                }
                None => w.u64(0),
            }
        }
        w.finish()
    }

    /// A 64-bit FNV-1a hash of the dynamic state, bit for bit: the step count and time, then
    /// for each particle in storage order its id, position, velocity, angular velocity,
    /// force, torque and periodic image count, then every non-zero contact history (pair
    /// histories with both ids, wall histories with the particle's id).
    ///
    /// Two runs with equal hashes hold the same bits; the crate's golden tests compare it
    /// with recorded values, and the same seed gives the same hash for any thread count.
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// let build = |threads| {
    ///     SimulationBuilder::new()
    ///         .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
    ///         .fill(Fill::lattice(200))
    ///         .seed(7)
    ///         .threads(threads)
    ///         .build()
    /// };
    /// let (mut a, mut b) = (build(1)?, build(2)?);
    /// a.run_steps(200)?;
    /// b.run_steps(200)?;
    /// assert_eq!(a.state_hash(), b.state_hash());
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn state_hash(&self) -> u64 {
        use crate::checkpoint::HistoryData;
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |v: u64| {
            for b in v.to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(self.step);
        eat(self.time.to_bits());
        let p = &self.particles;
        for i in 0..p.len() {
            eat(p.ids[i] as u64);
            for v in [p.positions[i], p.velocities[i], p.angular_velocities[i], p.forces[i], p.torques[i]] {
                v.iter().for_each(|c| eat(c.to_bits()));
            }
            eat(p.images[i] as u32 as u64);
        }
        let mut values = Vec::new();
        let history = |values: &mut Vec<f64>, ids: &[u32], eat: &mut dyn FnMut(u64)| {
            if values.iter().any(|&v| v != 0.0) {
                ids.iter().for_each(|&id| eat(id as u64));
                values.iter().for_each(|v| eat(v.to_bits()));
            }
            values.clear();
        };
        let (first, second) = (self.engine.neighbours.first(), self.engine.neighbours.second());
        for (k, x) in self.engine.pair_history.iter().enumerate() {
            x.store(&mut values);
            history(&mut values, &[p.ids[first[k] as usize], p.ids[second[k] as usize]], &mut eat);
        }
        for (i, x) in self.engine.wall_history.iter().enumerate() {
            x.store(&mut values);
            history(&mut values, &[p.ids[i]], &mut eat);
        }
        h
    }

    /// Writes a checkpoint to `path` (through a temporary file and a rename, so an
    /// interrupted write never replaces a good checkpoint with a broken one).
    pub fn save_checkpoint(&self, path: impl AsRef<std::path::Path>) -> Result<()> {
        // A unique temporary file, fsync of file and folder, no leftover on failure; an
        // I/O failure is `Error::Io` with its `io::ErrorKind` (see `crate::fs`).
        crate::fs::write_atomic(path, &self.checkpoint_bytes())
    }

    /// Restores a checkpoint written by [`Self::save_checkpoint`] into this simulation,
    /// which must have been built from the same scene. Nothing is changed unless the whole
    /// checkpoint is valid (an observer that refuses its saved state is given back the state
    /// it had, through its own [`Observer::save`] and [`Observer::load`]; an observer whose
    /// `save` returns `None` cannot be given back its state, and keeps the checkpoint's if it
    /// loaded one).
    pub fn restore_checkpoint(&mut self, path: impl AsRef<std::path::Path>) -> Result<()> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| Error::checkpoint(format!("{}: {e}", path.display())))?;
        self.restore_bytes(&bytes)
    }

    /// Restores checkpoint bytes (see [`Self::restore_checkpoint`]).
    pub fn restore_bytes(&mut self, bytes: &[u8]) -> Result<()> {
        use crate::checkpoint::HistoryData;
        let mut r = crate::checkpoint::Reader::open(bytes)?;
        let fp = r.bytes()?;
        if fp != self.fingerprint().as_bytes() {
            return Err(Error::checkpoint(format!(
                "written for another scene:\n  checkpoint: {}\n  this run:   {}",
                String::from_utf8_lossy(&fp),
                self.fingerprint()
            )));
        }
        let n = self.particles.len();
        let step = r.u64()?;
        let time = r.f64()?;
        let phase = if r.version() >= 2 { r.f64()? } else { self.engine.geometry.angular_velocity() * time };
        let mut p = self.particles.clone();
        p.ids = r.u32s(Some(n), "ids")?;
        p.positions = r.vecs(Some(n), "positions")?;
        p.velocities = r.vecs(Some(n), "velocities")?;
        p.angular_velocities = r.vecs(Some(n), "angular velocities")?;
        p.radii = r.f64s(Some(n), "radii")?;
        p.masses = r.f64s(Some(n), "masses")?;
        p.inv_masses = r.f64s(Some(n), "inverse masses")?;
        p.inv_inertias = r.f64s(Some(n), "inverse inertias")?;
        p.images = r.i32s(Some(n), "images")?;
        p.forces = r.vecs(Some(n), "forces")?;
        p.torques = r.vecs(Some(n), "torques")?;
        let mut nl = NeighbourList::new(self.engine.neighbours.skin());
        nl.load(&mut r, n)?;
        let hl = <L::History as HistoryData>::LEN;
        let ph = r.f64s(Some(nl.len() * hl), "pair history")?;
        let wh = r.f64s(Some(n * hl), "wall history")?;
        let mut integrator = self.integrator.clone();
        integrator.load(&mut r, n)?;
        let n_obs = r.u64()? as usize;
        if n_obs != self.observers.len() {
            return Err(Error::checkpoint(format!("{n_obs} observers saved, {} attached", self.observers.len())));
        }
        let mut obs_states = Vec::with_capacity(n_obs);
        for _ in 0..n_obs {
            obs_states.push(if r.u64()? == 1 { Some(r.bytes()?) } else { None });
        }
        r.done()?;
        // Everything read and checked. The observers check their own states as they load
        // them: if one refuses, those already loaded (and the one that refused) get back the
        // state they saved just before, and nothing else has been changed.
        let mut before: Vec<(usize, Option<Vec<u8>>)> = Vec::new();
        for (k, st) in obs_states.into_iter().enumerate() {
            let (Some((_, o)), Some(b)) = (self.observers[k].as_mut(), st) else { continue };
            before.push((k, o.save()));
            if let Err(e) = o.load(&b) {
                for (k, old) in before {
                    if let (Some((_, o)), Some(old)) = (self.observers[k].as_mut(), old) {
                        // The state came from the observer itself a moment ago.
                        let _ = o.load(&old);
                    }
                }
                return Err(e);
            }
        }
        self.integrator = integrator;
        self.particles = p;
        self.engine.neighbours = nl;
        // `count` histories of `hl` values each (a law without history stores none).
        let unpack = |values: &[f64], count: usize| -> Vec<L::History> {
            if hl == 0 { vec![L::History::default(); count] } else { values.chunks(hl).map(L::History::load).collect() }
        };
        self.engine.pair_history = unpack(&ph, self.engine.neighbours.len());
        self.engine.wall_history = unpack(&wh, n);
        self.step = step;
        self.time = time;
        self.phase = phase;
        self.engine.prepared = false;
        self.engine.pending_displacement = None;
        let pool = std::sync::Arc::clone(&self.pool);
        let n = self.particles.len();
        pool.install(|| self.engine.replan(n));
        Ok(())
    }

    /// The scene a checkpoint belongs to: geometry, laws, integrator, time step, gravity,
    /// skin, overlap guard and particle count, as text.
    fn fingerprint(&self) -> String {
        format!(
            "drumdem scene: {:?}; law {:?}; wall law {:?}; integrator {}; dt {:?}; gravity {:?}; skin {:?}; max overlap {:?}; {} particles",
            self.engine.geometry,
            self.engine.law,
            self.engine.wall_law,
            self.integrator.name(),
            self.engine.dt,
            [self.engine.gravity.x, self.engine.gravity.y, self.engine.gravity.z],
            self.engine.neighbours.skin(),
            self.engine.max_overlap_fraction,
            self.particles.len()
        )
    }

    /// Approximate heap memory of the particle state, neighbour list, contact history and
    /// integrator history, bytes.
    pub fn memory_bytes(&self) -> usize {
        let p = &self.particles;
        let per_particle = 4 + 8 * 24 + 3 * 8 + 4 + 4;
        let h = std::mem::size_of::<L::History>();
        p.len() * per_particle
            + self.engine.neighbours.memory_bytes()
            + self.engine.pair_history.capacity() * h
            + self.engine.wall_history.capacity() * h
            + self.engine.boundary_results.capacity() * std::mem::size_of::<PairResult>()
            + 4 * (self.engine.boundary.capacity()
                + self.engine.incoming.capacity()
                + self.engine.incoming_start.capacity())
            + 4 * (self.engine.pair_lists.iter().chain(&self.engine.previous_lists)).map(Vec::capacity).sum::<usize>()
            + 8 * (self.engine.block_busy.capacity() + self.engine.block_weight.capacity())
            + self.integrator.memory_bytes()
    }
}

impl<L: ContactLaw, E: crate::geometry::Ends, I: Integrator> Simulation<L, crate::geometry::Drum<E>, I> {
    /// Changes the drum's angular velocity (rad/s) from the next step on, for staged runs
    /// (settle at rest, then rotate).
    pub fn set_drum_speed(&mut self, omega: f64) -> Result<()> {
        check_finite("drum angular velocity", omega)?;
        self.engine.geometry.omega = omega;
        Ok(())
    }
}

/// Composes and validates a [`Simulation`].
///
/// Defaults: free space, Table 1 contact law for pairs and walls, Adams–Bashforth 3,
/// density 2500 kg/m³, Table 1 sizes, gravity 9.81 m/s² along −y, dt = 1e-5 s, seed 0,
/// skin 0.3 mm, all available threads, dt ≤ t_col/30 enforced, overlaps above 0.5 r
/// reported as errors.
#[derive(Debug, Clone)]
pub struct SimulationBuilder<
    L: ContactLaw = LinearSpringDashpot,
    G: Geometry = FreeSpace,
    I: Integrator + Clone = AdamsBashforth3,
> {
    geometry: G,
    law: L,
    wall_law: Option<L>,
    integrator: I,
    density: f64,
    sizes: SizeDistribution,
    fill: Option<Fill>,
    explicit: Vec<ParticleInit>,
    gravity: Vec3,
    dt: f64,
    seed: u64,
    threads: usize,
    skin: f64,
    steps_per_collision: u32,
    allow_large_dt: bool,
    max_overlap_fraction: f64,
    spatial_sort: bool,
}

impl Default for SimulationBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SimulationBuilder {
    /// A builder with the defaults listed on [`SimulationBuilder`].
    pub fn new() -> Self {
        SimulationBuilder {
            geometry: FreeSpace,
            law: LinearSpringDashpot::table1(),
            wall_law: None,
            integrator: AdamsBashforth3::new(),
            density: 2500.0,
            sizes: SizeDistribution::table1(),
            fill: None,
            explicit: Vec::new(),
            gravity: TABLE1_GRAVITY,
            dt: 1e-5,
            seed: 0,
            threads: 0,
            skin: 0.3e-3,
            steps_per_collision: 30,
            allow_large_dt: false,
            max_overlap_fraction: 0.5,
            spatial_sort: true,
        }
    }

    /// The paper's scene (Table 1) in `drum`: 11 220 particles on a lattice, 2500 kg/m³,
    /// ±5 % sizes, Table 1 law, gravity, dt = 1e-5 s.
    pub fn table1<G: Geometry>(drum: G) -> SimulationBuilder<LinearSpringDashpot, G, AdamsBashforth3> {
        Self::new().geometry(drum).fill(Fill::table1())
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator + Clone> SimulationBuilder<L, G, I> {
    /// Sets the container.
    pub fn geometry<G2: Geometry>(self, geometry: G2) -> SimulationBuilder<L, G2, I> {
        SimulationBuilder {
            geometry,
            law: self.law,
            wall_law: self.wall_law,
            integrator: self.integrator,
            density: self.density,
            sizes: self.sizes,
            fill: self.fill,
            explicit: self.explicit,
            gravity: self.gravity,
            dt: self.dt,
            seed: self.seed,
            threads: self.threads,
            skin: self.skin,
            steps_per_collision: self.steps_per_collision,
            allow_large_dt: self.allow_large_dt,
            max_overlap_fraction: self.max_overlap_fraction,
            spatial_sort: self.spatial_sort,
        }
    }

    /// Sets the contact law, for particle pairs and (unless [`Self::wall_law`] is called)
    /// for particle–wall contacts.
    pub fn law<L2: ContactLaw>(self, law: L2) -> SimulationBuilder<L2, G, I> {
        SimulationBuilder {
            geometry: self.geometry,
            law,
            wall_law: None,
            integrator: self.integrator,
            density: self.density,
            sizes: self.sizes,
            fill: self.fill,
            explicit: self.explicit,
            gravity: self.gravity,
            dt: self.dt,
            seed: self.seed,
            threads: self.threads,
            skin: self.skin,
            steps_per_collision: self.steps_per_collision,
            allow_large_dt: self.allow_large_dt,
            max_overlap_fraction: self.max_overlap_fraction,
            spatial_sort: self.spatial_sort,
        }
    }

    /// Sets the integrator.
    pub fn integrator<I2: Integrator + Clone>(self, integrator: I2) -> SimulationBuilder<L, G, I2> {
        SimulationBuilder {
            geometry: self.geometry,
            law: self.law,
            wall_law: self.wall_law,
            integrator,
            density: self.density,
            sizes: self.sizes,
            fill: self.fill,
            explicit: self.explicit,
            gravity: self.gravity,
            dt: self.dt,
            seed: self.seed,
            threads: self.threads,
            skin: self.skin,
            steps_per_collision: self.steps_per_collision,
            allow_large_dt: self.allow_large_dt,
            max_overlap_fraction: self.max_overlap_fraction,
            spatial_sort: self.spatial_sort,
        }
    }

    /// Sets a separate law for particle–wall contacts.
    pub fn wall_law(mut self, law: L) -> Self {
        self.wall_law = Some(law);
        self
    }
    /// Particle density, kg/m³ (> 0).
    pub fn density(mut self, rho: f64) -> Self {
        self.density = rho;
        self
    }
    /// Size distribution used by [`Self::fill`].
    pub fn sizes(mut self, sizes: SizeDistribution) -> Self {
        self.sizes = sizes;
        self
    }
    /// Fills the container with a lattice of particles (after any explicit particles).
    pub fn fill(mut self, fill: Fill) -> Self {
        self.fill = Some(fill);
        self
    }
    /// Adds one particle; explicit particles get ids 0, 1, … in the order added.
    pub fn add_particle(mut self, p: ParticleInit) -> Self {
        self.explicit.push(p);
        self
    }
    /// Adds particles; ids continue from the particles added so far.
    pub fn add_particles(mut self, ps: impl IntoIterator<Item = ParticleInit>) -> Self {
        self.explicit.extend(ps);
        self
    }
    /// Gravity, m/s².
    pub fn gravity(mut self, g: Vec3) -> Self {
        self.gravity = g;
        self
    }
    /// Time step, s.
    pub fn dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }
    /// Seed of the initial state.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Number of rayon threads (0 = all available, at most 1024). Results do not depend on it.
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }
    /// Verlet skin, m (> 0): the list is rebuilt when a particle has moved half of it.
    pub fn skin(mut self, skin: f64) -> Self {
        self.skin = skin;
        self
    }
    /// Required steps per collision for the time-step check (default 30).
    pub fn steps_per_collision(mut self, n: u32) -> Self {
        self.steps_per_collision = n;
        self
    }
    /// Opts out of the time-step check, for studies of large time steps.
    pub fn allow_large_dt(mut self) -> Self {
        self.allow_large_dt = true;
        self
    }
    /// Largest overlap, as a fraction of the smaller radius, before a step fails
    /// (default 0.5, allowed (0, 1]).
    pub fn max_overlap_fraction(mut self, f: f64) -> Self {
        self.max_overlap_fraction = f;
        self
    }

    /// Whether to reorder particles by cell at each neighbour rebuild (default `true`).
    /// Sorting improves memory locality; indices then change at rebuilds while ids stay.
    pub fn spatial_sort(mut self, on: bool) -> Self {
        self.spatial_sort = on;
        self
    }

    /// Validates everything and returns the simulation.
    pub fn build(self) -> Result<Simulation<L, G, I>> {
        self.law.validate()?;
        let wall_law = self.wall_law.clone().unwrap_or_else(|| self.law.clone());
        wall_law.validate()?;
        check_positive("density", self.density)?;
        check_positive("time step dt", self.dt)?;
        check_positive("skin", self.skin)?;
        for c in self.gravity.iter() {
            check_finite("gravity", *c)?;
        }
        check_finite("max overlap fraction", self.max_overlap_fraction)?;
        if !(self.max_overlap_fraction > 0.0 && self.max_overlap_fraction <= 1.0) {
            return Err(Error::OutOfRange {
                name: "max overlap fraction",
                value: self.max_overlap_fraction,
                range: "(0, 1]",
            });
        }
        if self.steps_per_collision == 0 {
            return Err(Error::NotPositive { name: "steps per collision", value: 0.0 });
        }
        if self.threads > MAX_THREADS {
            return Err(Error::OutOfRange { name: "threads", value: self.threads as f64, range: "[0, 1024]" });
        }
        if self.explicit.is_empty() && self.fill.is_none() {
            return Err(Error::NoParticles);
        }
        // Explicit particles are checked first, then the geometry for the largest size.
        let mut particles = Particles::from_inits(&self.explicit, self.density, self.geometry.period())?;
        let mut r_max = particles.radii.iter().copied().fold(0.0, f64::max);
        if self.fill.is_some() {
            self.sizes.validate()?;
            r_max = r_max.max(0.5 * self.sizes.max_diameter);
        }
        self.geometry.validate(r_max, 2.0 * r_max + self.skin)?;
        if let Some(fill) = &self.fill {
            let mut inits = self.explicit.clone();
            inits.extend(lattice_fill(&self.geometry, fill, &self.sizes, self.density, &self.gravity, self.seed)?);
            particles = Particles::from_inits(&inits, self.density, self.geometry.period())?;
        }
        if particles.is_empty() {
            return Err(Error::NoParticles);
        }
        for (k, q) in self.explicit.iter().enumerate() {
            if !self.geometry.contains(&q.position) {
                let x = q.position;
                return Err(Error::ParticleOutside { id: k as u32, x: x.x, y: x.y, z: x.z });
            }
        }
        // Time step against the shortest collision (the lightest pair).
        let m_min = particles.masses.iter().copied().fold(f64::INFINITY, f64::min);
        let t_col = self.law.collision_time(0.5 * m_min).min(wall_law.collision_time(m_min));
        let limit = t_col / self.steps_per_collision as f64;
        if !self.allow_large_dt && self.dt > limit {
            return Err(Error::TimeStepTooLarge {
                dt: self.dt,
                limit,
                t_col,
                steps_per_collision: self.steps_per_collision,
            });
        }
        for i in 0..particles.len() {
            let (z, im) = (particles.positions[i].z, &mut particles.images[i]);
            particles.positions[i].z = self.geometry.wrap(z, im);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .map_err(|e| Error::ThreadPool { threads: self.threads, reason: e.to_string() })?;
        let n = particles.len();
        Ok(Simulation {
            engine: Engine {
                geometry: self.geometry,
                law: self.law,
                wall_law,
                gravity: self.gravity,
                dt: self.dt,
                max_overlap_fraction: self.max_overlap_fraction,
                neighbours: NeighbourList::new(self.skin),
                pair_history: Vec::new(),
                wall_history: vec![L::History::default(); n],
                blocks: Vec::new(),
                boundary: Vec::new(),
                boundary_start: Vec::new(),
                boundary_results: Vec::new(),
                incoming_start: Vec::new(),
                incoming: Vec::new(),
                pair_lists: Vec::new(),
                previous_lists: Vec::new(),
                lists_valid: false,
                block_busy: Vec::new(),
                block_weight: Vec::new(),
                unwrapped: Vec::with_capacity(n),
                step: 0,
                time: 0.0,
                times: StageTimes::default(),
                spatial_sort: self.spatial_sort,
                prepared: false,
                pending_displacement: None,
                completed_on_error: false,
                team: None,
            },
            particles,
            integrator: self.integrator,
            time: 0.0,
            step: 0,
            phase: 0.0,
            pool: std::sync::Arc::new(pool),
            observers: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Drum, rpm};

    #[test]
    fn format_version_1_checkpoints_still_load() {
        // Version 1 had no shell angle after (step, time): strip it from a version-2 file,
        // frame it as version 1, and restore: the angle is then taken as Ω t.
        let b = || {
            SimulationBuilder::new()
                .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
                .fill(Fill::lattice(100))
                .seed(3)
                .threads(1)
        };
        let mut a = b().build().unwrap();
        a.run_steps(200).unwrap();
        let v2 = a.checkpoint_bytes();
        let payload = crate::checkpoint::payload(&v2);
        let fp_len = u64::from_le_bytes(payload[..8].try_into().unwrap()) as usize;
        let at = 8 + fp_len + 16;
        let v1_payload = [&payload[..at], &payload[at + 8..]].concat();
        let v1 = crate::checkpoint::writer_from(&v1_payload).finish_as(1);
        let mut c = b().build().unwrap();
        c.restore_bytes(&v1).unwrap();
        assert_eq!(c.steps(), 200);
        assert!((c.phase() - rpm(10.0) * c.time()).abs() < 1e-12);
        assert_eq!(c.particles().positions(), a.particles().positions());
        // And the version-2 file restores the integrated angle exactly.
        let mut d = b().build().unwrap();
        d.restore_bytes(&v2).unwrap();
        assert_eq!(d.phase(), a.phase());
    }
}
