//! The force engine: everything between "the particles are here" and "the particles have
//! moved", for one time step. Internal to the crate; nothing here is public API.
//!
//! One file per stage (see `docs/architecture.md` for the invariants):
//!
//! | stage | file |
//! |---|---|
//! | wrap, rebuild test, spatial sort, rebuild (`Engine::prepare`), the evaluation and its errors | this file |
//! | the force pass: phase 1 then phase 2 per block, on the team or rayon; what stages share | [`pass`] |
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
mod pass;
mod plan;
#[allow(unsafe_code)]
pub(crate) mod raw;
mod times;
mod update;
mod walls;

use std::time::Instant;

use rayon::prelude::*;

#[cfg(any(test, feature = "internals"))]
pub use crate::contact::kernel::touching;
#[cfg(test)]
pub(crate) use batch::touching_pairs;
#[cfg(feature = "internals")]
pub use batch::{BatchForces, ContactBatch, LANES, Lanes, WallBatch, contact_batch, wall_batch};
pub(crate) use cross::PairResult;
use guard::Other;
use pass::{Pass, Phase2, Shared, cut};
pub use times::StageTimes;

use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::integrator::{ForceField, Integrator, ParticleUpdate};
use crate::math::{Vec3, vec3};
use crate::neighbour::{ContactState, NeighbourList};
use crate::particles::Particles;

/// Minimum items per parallel work item in the force loops.
const MIN_LEN: usize = 256;

/// The parameters of the force pass, owned by the simulation and lent to the engine for a
/// step: geometry, laws, gravity, the overlap guard and the spatial sort.
#[derive(Debug, Clone)]
pub(crate) struct ForceModel<L, G> {
    pub(crate) geometry: G,
    pub(crate) law: L,
    pub(crate) wall_law: L,
    pub(crate) gravity: Vec3,
    pub(crate) max_overlap_fraction: f64,
    /// Reorder particles by cell at each rebuild.
    pub(crate) spatial_sort: bool,
}

impl<L, G: Geometry> ForceModel<L, G> {
    /// The name of wall `id`, for errors.
    pub(crate) fn wall_name(&self, id: crate::geometry::WallId) -> String {
        crate::geometry::wall_name(&self.geometry.walls(), id)
    }
}

/// Where a step stands, passed in by the simulation (which owns the clock): the step about
/// to be taken, its start time (s) and the container's angle then (rad).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Clock {
    pub(crate) step: u64,
    pub(crate) time: f64,
    pub(crate) angle: f64,
}

/// The engine: scratch space of the force pass only (block plan, cross-block buffers, the
/// touching lists, spare history storage for a rebuild, the thread team, stage timings).
/// Like rapier's pipeline, it can be dropped and rebuilt at any time between steps without
/// changing a bit of the result: the state it works on (particles, [`ContactState`]) and its
/// parameters ([`ForceModel`], the clock) come in as arguments, through [`Forces`].
#[derive(Debug)]
pub(crate) struct Engine<L: ContactLaw> {
    /// The pair history before the last rebuild: storage for the next one.
    pair_history_spare: Vec<L::History>,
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
    /// pair list and blocks: only those pairs can hold a history that needs clearing (when
    /// false, every pair that does not touch is cleared instead: the same result).
    lists_valid: bool,
    /// Per block of the current plan: seconds spent in phase 2 since the plan (team only),
    /// and the block's weight at planning.
    block_busy: Vec<f64>,
    block_weight: Vec<f64>,
    /// Unwrapped positions handed to the rebuild (the list keeps its own reference).
    unwrapped: Vec<Vec3>,
    pub(crate) times: StageTimes,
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

/// A pair the force pass recorded: the members' indices `i` < `j`, the branch the kernel
/// saw (`d = x_i − x_j`, minimum image), the force on `i` (N).
pub(crate) type PairRecord = (u32, u32, Vec3, Vec3);
/// A wall contact the force pass recorded: the particle, its centre then, the contact's
/// wall, normal and overlap, and the force on the particle (N).
pub(crate) type WallRecord = (u32, Vec3, crate::geometry::WallContact, Vec3);

/// The contacts of the last force pass with the forces it applied, kept while the simulation
/// records them (`Simulation::record_contacts`). Output of the pass: owned by the
/// simulation, lent to the pass through [`Forces`] like the contact state; each block
/// writes its own rows, so recording changes no bit of the forces.
#[derive(Debug, Clone, Default)]
pub(crate) struct ContactRecord {
    /// The pass's start time, s.
    pub(crate) time: f64,
    /// Per block of the pass, in pair order.
    pub(crate) pairs: Vec<Vec<PairRecord>>,
    /// Per block of the pass, by particle then in the geometry's order.
    pub(crate) walls: Vec<Vec<WallRecord>>,
    /// The branch of each cross-block pair, by boundary slot (phase 1 saw it).
    pub(crate) cross_d: Vec<Vec3>,
    /// The geometry's walls, by wall id (for their names).
    pub(crate) walls_of: Vec<crate::geometry::Wall>,
}

impl ContactRecord {
    /// An empty record for `geometry`'s walls.
    pub(crate) fn new<G: Geometry>(geometry: &G) -> Self {
        ContactRecord { walls_of: geometry.walls(), ..Default::default() }
    }

    /// The record as force-chain lines, for the particles `p` it was recorded on (their
    /// radii); `None` before a pass recorded.
    pub(crate) fn applied(&self, p: &Particles) -> Option<crate::network::AppliedContacts> {
        use crate::network::{AppliedContacts, ContactLine, WallLine, split};
        // Every pass leaves one row list per block: none yet means no pass recorded.
        if self.pairs.is_empty() {
            return None;
        }
        let pairs = self
            .pairs
            .iter()
            .flatten()
            .map(|&(i, j, d, force)| {
                let dist = d.norm();
                let (normal_force, tangential_force) = split(force, d / dist);
                let overlap = p.radii[i as usize] + p.radii[j as usize] - dist;
                ContactLine { i, j, branch: -d, overlap, normal_force, force, tangential_force }
            })
            .collect();
        // A particle's contacts are all batched (one frictional wall) or all in the
        // geometry's order, so a stable sort by particle gives one order for any blocking.
        let mut rows: Vec<_> = self.walls.iter().flatten().collect();
        rows.sort_by_key(|r| r.0);
        let walls = rows
            .into_iter()
            .map(|&(i, x, c, force)| {
                let (normal_force, tangential_force) = split(force, c.normal);
                WallLine {
                    i,
                    wall: crate::geometry::wall_name(&self.walls_of, c.wall),
                    point: x - c.normal * (p.radii[i as usize] - 0.5 * c.overlap),
                    normal: c.normal,
                    overlap: c.overlap,
                    normal_force,
                    force,
                    tangential_force,
                }
            })
            .collect();
        Some(AppliedContacts { time: self.time, pairs, walls })
    }
}

/// The engine at work on one simulation's state: scratch, parameters, contact state and
/// clock together, for one step (or one of its stages). The [`ForceField`] integrators
/// call.
pub(crate) struct Forces<'a, L: ContactLaw, G> {
    pub(crate) engine: &'a mut Engine<L>,
    pub(crate) model: &'a ForceModel<L, G>,
    pub(crate) contacts: &'a mut ContactState<L::History>,
    pub(crate) clock: Clock,
    /// The particles this process owns and moves, `[lo, hi)`; `None`: all of them (set only
    /// by the `mpi` domain, whose other particles are ghosts).
    pub(crate) owned: Option<(usize, usize)>,
    /// Where the pass records its contacts, when asked to.
    pub(crate) record: Option<&'a mut ContactRecord>,
}

/// What a step's start found: no rebuild, a rebuild in the current order, or a rebuild after
/// the particles are sorted by cell in `order` (`order[k]` is the old index of new particle
/// `k`), which the owner of every per-particle array applies before [`Forces::rebuild`].
#[derive(Debug)]
pub(crate) enum Prepared {
    Ready,
    Sort(Vec<u32>),
}

impl<L: ContactLaw> Default for Engine<L> {
    fn default() -> Self {
        Engine {
            pair_history_spare: Vec::new(),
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
            unwrapped: Vec::new(),
            times: StageTimes::default(),
            prepared: false,
            pending_displacement: None,
            completed_on_error: false,
            team: None,
        }
    }
}

impl<L: ContactLaw> Engine<L> {
    /// Heap bytes of the scratch arrays (block plan, buffers, touching lists, spare history).
    pub(crate) fn memory_bytes(&self) -> usize {
        let h = std::mem::size_of::<L::History>();
        self.pair_history_spare.capacity() * h
            + self.boundary_results.capacity() * std::mem::size_of::<PairResult>()
            + 4 * (self.boundary.capacity() + self.incoming.capacity() + self.incoming_start.capacity())
            + 4 * (self.pair_lists.iter().chain(&self.previous_lists)).map(Vec::capacity).sum::<usize>()
            + 8 * (self.block_busy.capacity() + self.block_weight.capacity())
            + 24 * self.unwrapped.capacity()
    }

    /// Forgets the fused pass's state after the particles were replaced (a restore, a
    /// migration).
    pub(crate) fn invalidate(&mut self) {
        self.prepared = false;
        self.pending_displacement = None;
    }

    /// Forgets the last evaluation's touching lists (the GPU backend advanced the histories
    /// since): the next pass clears every history whose pair does not touch, not only those
    /// that stopped touching since its list. The same bits where every pair that does not
    /// touch has a cleared history, as after any evaluation.
    #[cfg_attr(not(feature = "gpu"), allow(dead_code))]
    pub(crate) fn forget_touching(&mut self) {
        self.invalidate();
        self.lists_valid = false;
    }

    /// Re-plans the blocks for the current threading, once a pair list exists.
    pub(crate) fn replan(&mut self, nl: &NeighbourList, n: usize) {
        if nl.reference().is_some() {
            self.plan_blocks(nl, n);
        }
    }
}

/// Wraps positions into the periodic cell and returns the largest squared displacement since
/// the last neighbour build (infinite before the first).
pub(crate) fn wrap_and_displacement<G: Geometry>(geometry: &G, nl: &NeighbourList, p: &mut Particles) -> f64 {
    let period = geometry.period().unwrap_or(0.0);
    match nl.reference() {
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

impl<L: ContactLaw, G: Geometry> Forces<'_, L, G> {
    /// Wraps positions and returns the largest squared displacement since the last build.
    pub(crate) fn wrap_and_displacement(&mut self, p: &mut Particles) -> f64 {
        wrap_and_displacement(&self.model.geometry, &self.contacts.neighbours, p)
    }

    /// Rebuilds the pair list (carrying each surviving pair's history over; `previous`: the
    /// sort order the particles were just permuted by) and re-plans the blocks.
    pub(crate) fn rebuild(&mut self, p: &Particles, previous: Option<&[u32]>) -> Result<()> {
        // The build count, checked before it advances (a restore accepts at most MAX_BUILDS).
        let builds = self.contacts.neighbours.builds();
        if builds.checked_add(1).is_none_or(|b| b >= crate::limits::MAX_BUILDS) {
            return Err(Error::CounterLimit {
                name: "neighbour-list build count",
                value: builds,
                limit: crate::limits::MAX_BUILDS - 1,
            });
        }
        let t0 = Instant::now();
        let e = &mut *self.engine;
        e.unwrapped.clear();
        e.unwrapped.extend((0..p.len()).map(|i| p.unwrapped_position(i)));
        let c = &mut *self.contacts;
        c.neighbours.rebuild_reordered(
            &self.model.geometry,
            &p.positions,
            &e.unwrapped,
            &p.radii,
            &p.bodies,
            &mut c.pair_history,
            &mut e.pair_history_spare,
            previous,
            |h: L::History| crate::checkpoint::HistoryData::reversed(&h),
        );
        e.plan_blocks(&c.neighbours, p.len());
        e.times.rebuild += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Whether the neighbour list is due for a rebuild after a largest squared displacement
    /// `disp2` (m²): half the skin, or half of skin − reach for a law with a reach.
    #[inline]
    fn rebuild_due(&self, disp2: f64) -> bool {
        if L::HAS_REACH {
            self.contacts.neighbours.needs_rebuild_within(disp2, self.model.law.reach())
        } else {
            self.contacts.neighbours.needs_rebuild(disp2)
        }
    }

    /// Start of a step: wrap, and check the rebuild criterion. A rebuild in the current
    /// order is done here; with spatial sorting the sort order is returned instead, for the
    /// simulation to permute every per-particle array (particles, integrator history,
    /// contact state) before it calls [`Self::rebuild`] with it.
    pub(crate) fn prepare<I: Integrator>(&mut self, p: &mut Particles) -> Result<Prepared> {
        let t0 = Instant::now();
        let disp2 = match self.engine.pending_displacement.take().filter(|_| I::UPDATE_ENDS_STEP) {
            Some(d) => d,
            None => self.wrap_and_displacement(p),
        };
        let t1 = Instant::now();
        self.engine.times.wrap += (t1 - t0).as_secs_f64();
        // Only an integrator that evaluates forces before moving anything may skip the
        // test in its evaluation.
        self.engine.prepared = I::FORCES_BEFORE_MOVING;
        if std::mem::take(&mut self.contacts.stale_list) || self.rebuild_due(disp2) {
            if self.model.spatial_sort {
                let order = self.contacts.neighbours.cell_order(&self.model.geometry, &p.positions, &p.radii);
                self.engine.times.rebuild += t1.elapsed().as_secs_f64();
                return Ok(Prepared::Sort(order));
            }
            self.rebuild(p, None)?;
        }
        Ok(Prepared::Ready)
    }

    /// Forces (and, when given, the integrator's update), as [`ForceField`] promises.
    fn evaluate<T, U>(&mut self, p: &mut Particles, history_dt: f64, update: Option<(&mut [T], &U)>) -> Result<bool>
    where
        T: Send,
        U: Fn(ParticleUpdate<'_>, &mut T) -> bool + Sync,
    {
        if !std::mem::take(&mut self.engine.prepared) {
            // Positions moved inside the integrator's step (e.g. a Verlet drift).
            let t0 = Instant::now();
            let disp2 = self.wrap_and_displacement(p);
            self.engine.times.wrap += t0.elapsed().as_secs_f64();
            if std::mem::take(&mut self.contacts.stale_list) || self.rebuild_due(disp2) {
                self.rebuild(p, None)?;
            }
        }
        let fused = update.is_some();
        let t2 = Instant::now();
        let pass = self.contact_forces(p, history_dt, update);
        self.engine.times.forces += t2.elapsed().as_secs_f64();
        // After the fused update, positions are wrapped and the next step's rebuild test
        // needs no pass of its own.
        self.engine.pending_displacement = if fused { Some(pass.displacement2) } else { None };
        if pass.worst.i != usize::MAX {
            self.engine.completed_on_error = fused;
            let worst = pass.worst;
            let other = match worst.other {
                Other::Particle(j) => format!("particle {}", p.ids[j]),
                Other::Wall(id) => self.model.wall_name(id),
                Other::None => "nothing".into(),
            };
            return Err(Error::ExcessiveOverlap {
                id: p.ids[worst.i],
                other,
                overlap: worst.overlap,
                radius: worst.radius,
                max_fraction: self.model.max_overlap_fraction,
                step: self.clock.step,
            });
        }
        Ok(pass.finite)
    }
}

impl<L: ContactLaw, G: Geometry> ForceField for Forces<'_, L, G> {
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
