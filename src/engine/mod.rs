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
use guard::Other;
use pass::{Pass, Phase2, Shared, cut};

use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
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
    /// The pair history before the last rebuild: storage for the next one.
    pair_history_spare: Vec<L::History>,
    /// Wall histories, `wall_slots` per particle (particle-major): slot `s` of particle `i`
    /// at `i * wall_slots + s`, one slot per frictional wall of the geometry or per history
    /// group of walls (at least one).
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
    /// The pair list was built for other settings (a restore into a changed geometry): the
    /// next step rebuilds it whatever the displacement.
    pub(crate) stale_list: bool,
    /// An evaluation of the current step reported an excessive overlap after applying the
    /// update (cleared at the start of every step).
    pub(crate) completed_on_error: bool,
    /// Spinning threads for the step's parallel regions, while `run_steps` runs.
    pub(crate) team: Option<raw::team::Team>,
    /// The particles this process owns and moves, `[lo, hi)`; `None`: all of them. Set only
    /// by the `mpi` domain, whose other particles are ghosts.
    pub(crate) owned: Option<(usize, usize)>,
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

/// Most wall-history slots a geometry may need (the touched slots of one particle are a
/// 64-bit mask): frictional walls outside a history group, plus groups.
pub(crate) const MAX_FRICTIONAL_WALLS: usize = 64;

impl<L: ContactLaw, G: Geometry> Engine<L, G> {
    /// An engine for `n` particles, with no pair list yet. Refuses a geometry with more than
    /// [`MAX_FRICTIONAL_WALLS`] frictional walls.
    pub(crate) fn new(s: EngineSettings<L, G>, n: usize) -> Result<Self> {
        let walls = s.geometry.walls();
        // One slot per frictional wall outside a group, one per group.
        let mut groups: Vec<(u16, u16)> = Vec::new();
        let mut next = 0u16;
        let mut slot_of = Vec::with_capacity(walls.len());
        for w in &walls {
            let slot = match (w.frictional, w.history_group) {
                (false, _) => NO_SLOT,
                (true, None) => {
                    next = next.saturating_add(1);
                    next - 1
                }
                (true, Some(g)) => match groups.iter().find(|(k, _)| *k == g) {
                    Some(&(_, slot)) => slot,
                    None => {
                        next = next.saturating_add(1);
                        groups.push((g, next - 1));
                        next - 1
                    }
                },
            };
            slot_of.push(slot);
        }
        let frictional = usize::from(next);
        if frictional > MAX_FRICTIONAL_WALLS {
            return Err(Error::OutOfRange {
                name: "wall-history slots of the geometry (frictional walls outside a history group, plus \
                       groups)",
                value: frictional as f64,
                range: "[0, 64]",
            });
        }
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
            pair_history_spare: Vec::new(),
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
            stale_list: false,
            completed_on_error: false,
            team: None,
            owned: None,
        })
    }

    /// A copy of the engine's settings and state (pair list, histories, clock) for `n`
    /// particles, with no block plan or team.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn twin(&self, n: usize) -> Result<Self> {
        let mut e = Engine::new(
            EngineSettings {
                geometry: self.geometry.clone(),
                law: self.law.clone(),
                wall_law: self.wall_law.clone(),
                gravity: self.gravity,
                dt: self.dt,
                max_overlap_fraction: self.max_overlap_fraction,
                skin: self.neighbours.skin(),
                spatial_sort: self.spatial_sort,
            },
            n,
        )?;
        e.neighbours = self.neighbours.clone();
        e.pair_history = self.pair_history.clone();
        e.wall_history = self.wall_history.clone();
        (e.step, e.time, e.angle) = (self.step, self.time, self.angle);
        Ok(e)
    }

    /// Heap bytes held by the engine's arrays (pair list, histories, block plan, scratch).
    pub(crate) fn memory_bytes(&self) -> usize {
        let h = std::mem::size_of::<L::History>();
        self.neighbours.memory_bytes()
            + (self.pair_history.capacity() + self.pair_history_spare.capacity()) * h
            + self.wall_history.capacity() * h
            + self.boundary_results.capacity() * std::mem::size_of::<PairResult>()
            + 4 * (self.boundary.capacity() + self.incoming.capacity() + self.incoming_start.capacity())
            + 4 * (self.pair_lists.iter().chain(&self.previous_lists)).map(Vec::capacity).sum::<usize>()
            + 8 * (self.block_busy.capacity() + self.block_weight.capacity())
    }

    /// Whether particles are reordered by cell at each rebuild.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn spatial_sort(&self) -> bool {
        self.spatial_sort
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
    pub(crate) fn wrap_and_displacement(&mut self, p: &mut Particles) -> f64 {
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

    pub(crate) fn rebuild(&mut self, p: &Particles, previous: Option<&[u32]>) -> Result<()> {
        // The build count, checked before it advances (a restore accepts at most MAX_BUILDS).
        let builds = self.neighbours.builds();
        if builds.checked_add(1).is_none_or(|b| b >= crate::simulation::MAX_BUILDS) {
            return Err(Error::CounterLimit {
                name: "neighbour-list build count",
                value: builds,
                limit: crate::simulation::MAX_BUILDS - 1,
            });
        }
        self.unwrapped.clear();
        self.unwrapped.extend((0..p.len()).map(|i| p.unwrapped_position(i)));
        self.neighbours.rebuild_reordered(
            &self.geometry,
            &p.positions,
            &self.unwrapped,
            &p.radii,
            &mut self.pair_history,
            &mut self.pair_history_spare,
            previous,
            |h: L::History| crate::checkpoint::HistoryData::reversed(&h),
        );
        self.plan_blocks(p.len());
        Ok(())
    }

    /// Start of a step: wrap, check the rebuild criterion, and when a rebuild is due, first
    /// reorder particles (and the integrator's history) by cell.
    pub(crate) fn prepare<I: Integrator>(&mut self, p: &mut Particles, integrator: &mut I) -> Result<()> {
        let t0 = Instant::now();
        let disp2 = match self.pending_displacement.take().filter(|_| I::UPDATE_ENDS_STEP) {
            Some(d) => d,
            None => self.wrap_and_displacement(p),
        };
        let t1 = Instant::now();
        self.times.wrap += (t1 - t0).as_secs_f64();
        if std::mem::take(&mut self.stale_list) || self.neighbours.needs_rebuild(disp2) {
            if self.spatial_sort {
                let order = self.neighbours.cell_order(&self.geometry, &p.positions, &p.radii);
                p.permute(&order);
                integrator.permute(&order);
                if self.wall_slots == 1 {
                    crate::particles::permute_vec(&mut self.wall_history, &order);
                } else {
                    crate::particles::permute_chunks(&mut self.wall_history, &order, self.wall_slots);
                }
                self.rebuild(p, Some(&order))?;
            } else {
                self.rebuild(p, None)?;
            }
        }
        self.times.rebuild += t1.elapsed().as_secs_f64();
        // Only an integrator that evaluates forces before moving anything may skip the
        // test in its evaluation.
        self.prepared = I::FORCES_BEFORE_MOVING;
        Ok(())
    }

    /// Re-plans the blocks for the current threading, once a pair list exists.
    pub(crate) fn replan(&mut self, n: usize) {
        if self.neighbours.reference().is_some() {
            self.plan_blocks(n);
        }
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
            if std::mem::take(&mut self.stale_list) || self.neighbours.needs_rebuild(disp2) {
                self.rebuild(p, None)?;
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
