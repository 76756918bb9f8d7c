//! The force engine: everything between "the particles are here" and "the particles have
//! moved", for one time step. Internal to the crate; nothing here is public API.
//!
//! One file per stage (see `docs/architecture.md` for the invariants):
//!
//! | stage | file |
//! |---|---|
//! | wrap, rebuild test, spatial sort, rebuild (`Engine::prepare`) | this file |
//! | block plan: contiguous particle blocks, cross-block pair index | [`plan`] |
//! | phase 1: cross-block pairs into a buffer | [`cross`] |
//! | phase 2a: the block's own pairs (touching test, ended contacts, batched kernel) | [`pairs`] |
//! | phase 2b: walls and gravity | [`walls`] |
//! | overlap guard: the deepest contact, named in the error | [`guard`] |
//! | phase 2c: the integrator's update fused in, wrap, displacement | [`update`] |
//! | the batched contact and wall kernels (lanes), the touching test | [`batch`] |
//! | every `unsafe` block and all SIMD intrinsics, each with a scalar twin | [`raw`] |
//!
//! **Bits.** Each particle's force is summed in one fixed order whatever the blocking or
//! thread count: incoming cross-block pairs, own pairs in ascending pair order, walls in
//! the geometry's order, gravity. Anything that keeps that order and the arithmetic of the
//! kernels keeps the state hashes (`tests/golden.rs`).

mod batch;
mod cross;
mod guard;
mod pairs;
mod plan;
#[allow(unsafe_code)]
pub(crate) mod raw;
mod update;
mod walls;

use std::time::Instant;

use rayon::prelude::*;

#[cfg(any(test, feature = "internals"))]
pub use batch::touching;
#[cfg(test)]
pub(crate) use batch::touching_pairs;
#[cfg(feature = "internals")]
pub use batch::{BatchForces, ContactBatch, LANES, Lanes, WallBatch, contact_batch, wall_batch};
pub(crate) use batch::{pair_kernel, wall_kernel};
pub(crate) use cross::PairResult;
use guard::{Other, Worst};

use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::geometry::{Geometry, WallClock};
use crate::integrator::{ForceField, Integrator, ParticleUpdate};
use crate::math::{Vec3, vec3};
use crate::neighbour::NeighbourList;
use crate::particles::Particles;
use crate::simulation::StageTimes;

/// Minimum items per parallel work item in the force loops.
const MIN_LEN: usize = 256;

/// Everything that evaluates forces: geometry, laws, neighbour list, contact history.
#[derive(Debug)]
pub(crate) struct Engine<L: ContactLaw, G: Geometry> {
    pub(crate) geometry: G,
    pub(crate) law: L,
    pub(crate) wall_law: L,
    pub(crate) gravity: Vec3,
    pub(crate) dt: f64,
    pub(crate) max_overlap_fraction: f64,
    pub(crate) neighbours: NeighbourList,
    pub(crate) pair_history: Vec<L::History>,
    /// Wall histories, `wall_slots` per particle (particle-major): slot `s` of particle `i`
    /// at `i * wall_slots + s`, one slot per frictional wall of the geometry (at least one).
    pub(crate) wall_history: Vec<L::History>,
    /// History slots per particle.
    wall_slots: usize,
    /// For each wall of the geometry (by `WallId`), its history slot (`NO_SLOT` when the wall
    /// is frictionless).
    slot_of: Vec<u16>,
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
    pub(crate) step: u64,
    pub(crate) time: f64,
    /// Rotation angle of the container at the start of the step, rad.
    pub(crate) angle: f64,
    pub(crate) times: StageTimes,
    /// Reorder particles by cell at each rebuild.
    spatial_sort: bool,
    /// Set by `prepare` for integrators that evaluate forces before moving particles: the
    /// next evaluation may skip the displacement check.
    pub(crate) prepared: bool,
    /// Largest squared displacement since the last build, measured by the last fused
    /// force-and-update pass (positions not moved since); `prepare` uses it instead of a pass.
    pub(crate) pending_displacement: Option<f64>,
    /// An evaluation of the current step reported an excessive overlap after applying the
    /// update (cleared at the start of every step).
    pub(crate) completed_on_error: bool,
    /// Spinning threads for the step's parallel regions, while `run_steps` runs.
    pub(crate) team: Option<raw::team::Team>,
}

/// The settings an engine is built from (validated by the builder).
pub(crate) struct EngineSettings<L, G> {
    pub(crate) geometry: G,
    pub(crate) law: L,
    pub(crate) wall_law: L,
    pub(crate) gravity: Vec3,
    pub(crate) dt: f64,
    pub(crate) max_overlap_fraction: f64,
    pub(crate) skin: f64,
    pub(crate) spatial_sort: bool,
}

/// The history slot of a frictionless wall.
const NO_SLOT: u16 = u16::MAX;

/// Most frictional walls a geometry may declare (the touched slots of one particle are a
/// 64-bit mask).
pub(crate) const MAX_FRICTIONAL_WALLS: usize = 64;

impl<L: ContactLaw, G: Geometry> Engine<L, G> {
    /// An engine for `n` particles, with no pair list yet. Refuses a geometry with more than
    /// [`MAX_FRICTIONAL_WALLS`] frictional walls.
    pub(crate) fn new(s: EngineSettings<L, G>, n: usize) -> Result<Self> {
        let walls = s.geometry.walls();
        let frictional = walls.iter().filter(|w| w.frictional).count();
        if frictional > MAX_FRICTIONAL_WALLS {
            return Err(Error::OutOfRange {
                name: "frictional walls of the geometry",
                value: frictional as f64,
                range: "[0, 64]",
            });
        }
        let mut next = 0u16;
        let slot_of: Vec<u16> = walls
            .iter()
            .map(|w| {
                if w.frictional {
                    next += 1;
                    next - 1
                } else {
                    NO_SLOT
                }
            })
            .collect();
        let wall_slots = frictional.max(1);
        Ok(Engine {
            geometry: s.geometry,
            law: s.law,
            wall_law: s.wall_law,
            gravity: s.gravity,
            dt: s.dt,
            max_overlap_fraction: s.max_overlap_fraction,
            neighbours: NeighbourList::new(s.skin),
            pair_history: Vec::new(),
            wall_history: vec![L::History::default(); n * wall_slots],
            wall_slots,
            slot_of,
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
            angle: 0.0,
            times: StageTimes::default(),
            spatial_sort: s.spatial_sort,
            prepared: false,
            pending_displacement: None,
            completed_on_error: false,
            team: None,
        })
    }

    /// Heap bytes held by the engine's arrays (pair list, histories, block plan, scratch).
    pub(crate) fn memory_bytes(&self) -> usize {
        let h = std::mem::size_of::<L::History>();
        self.neighbours.memory_bytes()
            + self.pair_history.capacity() * h
            + self.wall_history.capacity() * h
            + self.boundary_results.capacity() * std::mem::size_of::<PairResult>()
            + 4 * (self.boundary.capacity() + self.incoming.capacity() + self.incoming_start.capacity())
            + 4 * (self.pair_lists.iter().chain(&self.previous_lists)).map(Vec::capacity).sum::<usize>()
            + 8 * (self.block_busy.capacity() + self.block_weight.capacity())
    }

    /// Wall-history slots per particle (one per frictional wall, at least one).
    pub(crate) fn wall_slots(&self) -> usize {
        self.wall_slots
    }

    /// The name of wall `id`, for errors.
    pub(crate) fn wall_name(&self, id: crate::geometry::WallId) -> String {
        self.geometry.walls().get(id.0 as usize).map_or_else(|| format!("wall {}", id.0), |w| w.name.clone())
    }

    /// Forgets the fused pass's state after the particles were replaced (a restore).
    pub(crate) fn invalidate(&mut self) {
        self.prepared = false;
        self.pending_displacement = None;
    }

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
    pub(crate) fn prepare<I: Integrator>(&mut self, p: &mut Particles, integrator: &mut I) {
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
                if self.wall_slots == 1 {
                    crate::particles::permute_vec(&mut self.wall_history, &order);
                } else {
                    crate::particles::permute_chunks(&mut self.wall_history, &order, self.wall_slots);
                }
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
    pub(crate) fn replan(&mut self, n: usize) {
        if self.neighbours.reference().is_some() {
            self.plan_blocks(n);
        }
    }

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
    fn contact_forces<T, U>(&mut self, p: &mut Particles, dt: f64, update: Option<(&mut [T], &U)>) -> Pass
    where
        T: Send,
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        let nl = &self.neighbours;
        let blocks = &self.blocks;
        let shared = Shared {
            law: &self.law,
            wall_law: &self.wall_law,
            geometry: &self.geometry,
            dt,
            frac: self.max_overlap_fraction,
            gravity: self.gravity,
            clock: WallClock::new(self.time, self.angle),
            wall_slots: self.wall_slots,
            slot_of: &self.slot_of,
            period: self.geometry.period().unwrap_or(0.0),
            neighbours: nl,
            first: nl.first(),
            second: nl.second(),
            radii: &p.radii,
            masses: &p.masses,
            ids: &p.ids,
            blocks,
            boundary: &self.boundary,
            boundary_start: &self.boundary_start,
        };

        // Split the per-pair history by block.
        let mut hist_chunks: Vec<&mut [L::History]> = Vec::with_capacity(blocks.len());
        {
            let mut rest: &mut [L::History] = &mut self.pair_history;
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
            &mut self.boundary_results,
            self.team.as_ref(),
        );

        // Phase 2: blocks in parallel, accumulating directly, then the update.
        let mut lists = std::mem::take(&mut self.pair_lists);
        lists.resize_with(blocks.len(), Vec::new);
        let mut previous = std::mem::take(&mut self.previous_lists);
        previous.resize_with(blocks.len(), Vec::new);
        let phase2 = Phase2 {
            s: &shared,
            results: &self.boundary_results,
            incoming: &self.incoming,
            incoming_start: &self.incoming_start,
            reference: nl.reference(),
            inv_masses: &p.inv_masses,
            inv_inertias: &p.inv_inertias,
            // Stays false if the pass panics half way.
            lists_valid: std::mem::take(&mut self.lists_valid),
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
            let mut w_rest: &mut [L::History] = &mut self.wall_history;
            let lists = lists.iter_mut().zip(previous.iter_mut());
            for ((b, hist), (list, prev)) in hist_chunks.into_iter().enumerate().zip(lists) {
                let len = (blocks[b].1 - blocks[b].0) as usize;
                let (x, v, o) = (cut(&mut x_rest, len), cut(&mut v_rest, len), cut(&mut o_rest, len));
                let (f, tq) = (cut(&mut f_rest, len), cut(&mut t_rest, len));
                let (im, wh) = (cut(&mut im_rest, len), cut(&mut w_rest, len * self.wall_slots));
                let e = e_rest.as_mut().map(|rest| cut(rest, len));
                items.push(BlockData { b, hist, x, v, o, im, f, tq, wh, e, list, prev });
            }
        }
        let block = |data: BlockData<'_, L::History, T>| phase2.block(data, update);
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
                Other::Wall(id) => self.wall_name(id),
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

/// What every stage of one force pass reads and nobody writes during it.
struct Shared<'a, L, G> {
    law: &'a L,
    wall_law: &'a L,
    geometry: &'a G,
    /// History advance of this evaluation, s.
    dt: f64,
    /// Overlap guard: the largest overlap allowed, as a fraction of the smaller radius (a
    /// contact trips it when overlap > frac · min(r_i, r_j), tested without `min`'s NaN
    /// handling; the kernels copy it into a local first).
    frac: f64,
    gravity: Vec3,
    /// Where the walls are: time and container angle at the start of the step.
    clock: WallClock,
    /// Wall-history slots per particle, and each wall's slot (see [`Engine::wall_history`]).
    wall_slots: usize,
    slot_of: &'a [u16],
    /// Axial period, m (0 without one).
    period: f64,
    neighbours: &'a NeighbourList,
    first: &'a [u32],
    second: &'a [u32],
    radii: &'a [f64],
    masses: &'a [f64],
    /// Particle ids (gathered into the batches only for a law with `NEEDS_IDS`).
    ids: &'a [u32],
    blocks: &'a [(u32, u32)],
    boundary: &'a [u32],
    boundary_start: &'a [u32],
}

impl<L, G> Shared<'_, L, G> {
    /// The pair-list slots of block `b`.
    fn pair_range(&self, b: usize) -> std::ops::Range<usize> {
        let (lo, hi) = self.blocks[b];
        self.neighbours.row_start(lo as usize)..self.neighbours.row_start(hi as usize)
    }
}

/// What phase 2 reads besides [`Shared`]: phase 1's results and the particles' constants.
struct Phase2<'a, L, G> {
    s: &'a Shared<'a, L, G>,
    results: &'a [PairResult],
    incoming: &'a [u32],
    incoming_start: &'a [u32],
    reference: Option<&'a [Vec3]>,
    inv_masses: &'a [f64],
    inv_inertias: &'a [f64],
    lists_valid: bool,
}

impl<L: ContactLaw, G: Geometry> Phase2<'_, L, G> {
    /// One block of phase 2: pairs, walls and gravity, the guard, then the update.
    #[inline(always)]
    fn block<T, U>(&self, d: BlockData<'_, L::History, T>, update: Option<&U>) -> Pass
    where
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        let BlockData { b, hist, x, v, o, im, f, tq, wh, e, list, prev } = d;
        let (lo, hi) = (self.s.blocks[b].0 as usize, self.s.blocks[b].1 as usize);
        // Every per-particle slice of the block has length n_b, so one bounds check per
        // local index covers them all.
        let n_b = hi - lo;
        let (x, v, o, f, tq) = (&mut x[..n_b], &mut v[..n_b], &mut o[..n_b], &mut f[..n_b], &mut tq[..n_b]);
        let mut deep = pairs::accumulate(self, b, hist, x, v, o, f, tq, list, prev);
        deep |= walls::accumulate(self.s, lo, x, v, o, f, tq, &mut wh[..n_b * self.s.wall_slots]);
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
