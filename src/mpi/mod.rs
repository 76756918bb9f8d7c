//! Domain decomposition over MPI ranks (feature `mpi`): slabs along the drum's axis, one per
//! rank, with the **same bits as one process** for any rank count.
//!
//! Every rank builds the same [`Simulation`] (the same builder, or the same checkpoint
//! restored) and hands it to [`Domain::new`], which keeps the rank's slab:
//!
//! - **Slabs** are runs of whole layers of the neighbour list's cell grid along z (the grid
//!   of the whole run: the same on every rank). A cell is at least the interaction range
//!   (largest diameter plus skin) deep, so the particles a slab's particles can touch before
//!   the next rebuild lie in the slab or in the one layer on either side: those are its
//!   **ghosts**, copied from their owners after every step (position, velocity, angular
//!   velocity, image count). With periodic ends the slabs close a ring, with capped ends
//!   they form a line. The slabs are re-balanced by particle count at every rebuild.
//! - **Rebuilds** are decided globally: the largest displacement since the last build over
//!   all ranks (one `MPI_Allreduce` per step, which also carries a failed step's flag).
//!   At a rebuild, particles whose cell now lies in another rank's slab **migrate** with
//!   everything they own: their columns, wall histories, the integrator's history, and the
//!   tangential springs of their contacts.
//! - **Same bits.** One process orders its particles by cell at each rebuild (stable, in the
//!   previous order) and sums each particle's force over its partners in that order. Cell
//!   order is layer-major, so each slab is one contiguous run of that global order: a rank
//!   holds its particles and ghosts in global order, finds the same partners in the same
//!   order, and evaluates the same contact from the same inputs. A pair spanning two slabs
//!   is evaluated by both ranks, each keeping an identical copy of its spring.
//! - **Observers, checkpoints, hashes** see the whole state, gathered on rank 0 into a
//!   simulation laid out exactly as one process's: [`Domain::state_hash`] and
//!   [`Domain::save_checkpoint`] are those of that simulation, and a checkpoint written by
//!   P ranks restores on Q ranks or on one process (one file, the same format).
//!
//! MPI must be initialised with at least `Threading::Serialized` (the steps run on the
//! simulation's thread pool; see [`init`]). Threads inside each rank work as usual.
//!
//! ```no_run
//! use drumdem::prelude::*;
//! let universe = drumdem::mpi::init()?;
//! let world = universe.world();
//! let sim = SimulationBuilder::new()
//!     .geometry(Drum::periodic(0.07, 0.152, rpm(10.0)))
//!     .fill(Fill::lattice(11_220))
//!     .threads(1)
//!     .build()?;
//! let mut domain = drumdem::mpi::Domain::new(sim, &world)?;
//! domain.run_steps(1000)?;
//! let hash = domain.state_hash()?; // the same on every rank, and as one process's
//! if domain.rank() == 0 {
//!     println!("state hash {hash:016x}");
//! }
//! # Ok::<(), drumdem::Error>(())
//! ```

use mpi::environment::Threading;
use mpi::traits::*;

mod halo;
mod migration;
mod wire;

use halo::Halo;
use wire::*;

use crate::checkpoint::{HistoryData, Reader, Writer};
use crate::contact::ContactLaw;
use crate::engine::raw::serialized::Serialized;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::integrator::Integrator;
use crate::neighbour::NeighbourList;
use crate::particles::Particles;
use crate::simulation::{Observer, ObserverId, Simulation};

pub use mpi::environment::Universe;
pub use mpi::topology::SimpleCommunicator;
/// rsmpi's traits (`Communicator`, collectives), for code that uses the communicator itself.
pub use mpi::traits;

/// No index.
const NONE: u32 = u32::MAX;

/// Initialises MPI with the threading level the domain needs (`MPI_THREAD_SERIALIZED`).
/// Keep the returned universe alive while any [`Domain`] runs; MPI ends when it is dropped.
pub fn init() -> Result<Universe> {
    match mpi::initialize_with_threading(Threading::Serialized) {
        Some((u, Threading::Serialized | Threading::Multiple)) => Ok(u),
        Some((_, t)) => Err(distributed(format!("MPI offers threading level {t:?}, the domain needs Serialized"))),
        None => Err(distributed("MPI was already initialised (call drumdem::mpi::init once, first)")),
    }
}

fn distributed(message: impl Into<String>) -> Error {
    Error::Distributed { message: message.into() }
}

/// What a rank's part of a [`Domain`] holds and what its exchanges cost, since the domain
/// was made.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[non_exhaustive]
pub struct DomainStats {
    /// Particles this rank owns now.
    pub owned: usize,
    /// Ghost particles it holds now (owned by its neighbours).
    pub ghosts: usize,
    /// Particles that arrived from another rank at rebuilds.
    pub migrated_in: u64,
    /// Rebuilds (each a migration and a new halo).
    pub rebuilds: u64,
    /// Steps taken.
    pub steps: u64,
    /// Bytes this rank sent in the ghost refreshes of every step.
    pub halo_bytes_sent: u64,
    /// Wall-clock seconds in the step's exchanges (ghost refresh and the allreduce, waiting
    /// for the slowest rank included), s.
    pub exchange_seconds: f64,
    /// Wall-clock seconds in rebuilds (migration, halo, sort, pair list), s.
    pub rebuild_seconds: f64,
}

/// A simulation split into slabs over the ranks of an MPI communicator (see the
/// [module documentation](self)). Every method that advances, gathers or writes is
/// **collective**: every rank calls it, in the same order.
pub struct Domain<L: ContactLaw, G: Geometry, I: Integrator> {
    local: Simulation<L, G, I>,
    halo: Halo,
    /// Rank 0: the whole state, gathered on demand, and the observers.
    view: Option<Simulation<L, G, I>>,
    /// A step failed (on every rank, by construction): the ranks' states may disagree (a
    /// rank whose own step failed did not advance its clock), so nothing collective may
    /// follow.
    poisoned: bool,
}

impl<L: ContactLaw, G: Geometry, I: Integrator> std::fmt::Debug for Domain<L, G, I> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Domain")
            .field("rank", &self.halo.rank)
            .field("size", &self.halo.size)
            .field("stats", &self.halo.stats)
            .finish()
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator> Domain<L, G, I> {
    /// Splits `sim` over the ranks of `comm`. Every rank passes the same simulation (built
    /// from the same settings and seed, or restored from the same checkpoint), with the
    /// same observers attached; rank 0 keeps the observers, the others drop theirs.
    ///
    /// Refused ([`Error::Distributed`], on every rank alike): ranks given different
    /// simulations (particle count or state hash) or different observer intervals (an
    /// observer attached on rank 0 only, say); MPI below `Threading::Serialized`; an integrator
    /// that moves particles outside the force pass (velocity Verlet); a simulation without
    /// spatial sorting; a geometry without bounds; a drum with fewer cell layers along its
    /// axis than there are ranks.
    pub fn new(mut sim: Simulation<L, G, I>, comm: &SimpleCommunicator) -> Result<Self> {
        if !matches!(mpi::environment::threading_support(), Threading::Serialized | Threading::Multiple) {
            return Err(distributed("MPI must be initialised with Threading::Serialized (drumdem::mpi::init)"));
        }
        // First of all, on every rank: was every rank given the same simulation and the same
        // observer intervals? (Everything below is then decided alike on every rank; a rank
        // deciding otherwise would leave the others waiting in a collective.)
        let intervals: Vec<u64> = sim.observers.iter().flatten().map(|(k, _)| *k).collect();
        agree(comm, &[sim.particles.len() as u64, sim.state_hash(), intervals.len() as u64], &intervals)?;
        if !(I::UPDATE_ENDS_STEP && I::FORCES_BEFORE_MOVING) {
            return Err(distributed(format!(
                "integrator {} moves particles outside the force pass; the domain runs Adams-Bashforth 3 \
                 or symplectic Euler",
                sim.integrator.name()
            )));
        }
        if !sim.model.spatial_sort {
            return Err(distributed("the domain needs spatial sorting (the builder's default)"));
        }
        // The halo's rebuild test is the skin's, without a law's reach (cohesion across a
        // gap): refused rather than missing contacts.
        if L::HAS_REACH {
            return Err(distributed(format!(
                "a law that acts across a gap (reach {} m: cohesion) is not distributed yet; run it in one process",
                sim.model.law.reach()
            )));
        }
        // A clump's members would be split between ranks.
        if sim.clumps.is_some() {
            return Err(distributed("rigid clumps are not distributed yet; run them in one process"));
        }
        let (rank, size) = (comm.rank() as usize, comm.size() as usize);
        let n_global = sim.particles.len();
        if n_global >= NONE as usize {
            return Err(distributed(format!("{n_global} particles: at most {} under mpi", NONE - 1)));
        }
        let r_max = sim.particles.radii.iter().copied().fold(0.0, f64::max);
        sim.contacts.neighbours.set_grid_hint(n_global, r_max);
        let (layers, per_layer) = sim
            .contacts
            .neighbours
            .cell_layers(&sim.model.geometry, n_global, r_max)
            .ok_or_else(|| distributed("the geometry has no bounds to cut into slabs"))?;
        if layers < size {
            return Err(distributed(format!(
                "the drum is {layers} cell layers long along its axis, too short for {size} ranks (one layer \
                 per rank at least)"
            )));
        }
        let observers = std::mem::take(&mut sim.observers);
        let view = if rank == 0 { Some(sim.twin()) } else { None };
        // Rank 0's twin may fail: every rank learns it before the scatter's collectives.
        let mut failed = u8::from(matches!(view, Some(Err(_))));
        comm.process_at_rank(0).broadcast_into(&mut failed);
        let view = match view {
            Some(v) => {
                let mut v = v?;
                v.observers = observers;
                Some(v)
            }
            None if failed == 1 => return Err(distributed("rank 0 could not set up the gathered view")),
            None => None,
        };
        let mut halo = Halo {
            comm: Serialized::new(comm.duplicate()),
            rank,
            size,
            n_global,
            layers,
            per_layer,
            periodic: sim.model.geometry.period().is_some(),
            gidx: Vec::new(),
            owned: (0, 0),
            send: vec![Vec::new(); size],
            recv: vec![Vec::new(); size],
            intervals,
            rebuild_due: true,
            stats: DomainStats::default(),
        };
        halo.scatter(&mut sim);
        Ok(Domain { local: sim, halo, view, poisoned: false })
    }

    /// This rank.
    pub fn rank(&self) -> usize {
        self.halo.rank
    }
    /// Number of ranks.
    pub fn size(&self) -> usize {
        self.halo.size
    }
    /// This rank's part: its particles (owned, then ghosts on either side, in one process's
    /// order) and their pair list. Read-outs of it cover this rank only.
    pub fn local(&self) -> &Simulation<L, G, I> {
        &self.local
    }
    /// Particles in the whole simulation.
    pub fn global_len(&self) -> usize {
        self.halo.n_global
    }
    /// This rank's counters.
    pub fn stats(&self) -> DomainStats {
        DomainStats {
            owned: self.halo.owned.1 - self.halo.owned.0,
            ghosts: self.local.particles.len() - (self.halo.owned.1 - self.halo.owned.0),
            ..self.halo.stats
        }
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.local.time()
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.local.steps()
    }

    /// Advances by `n` steps (collective). A step that fails on any rank fails on every
    /// rank: with its own error where it failed, [`Error::Distributed`] elsewhere.
    ///
    /// After a failed step the domain refuses every further collective call (the ranks'
    /// states may disagree); restore it from a checkpoint saved before.
    pub fn run_steps(&mut self, n: u64) -> Result<()> {
        self.check_usable()?;
        let Domain { local, halo, view, .. } = self;
        let r = local.run_steps_with(n, |sim, r| match r {
            None => halo.before_step(sim),
            Some(r) => halo.after_step(sim, r, view.as_mut()),
        });
        self.poisoned = r.is_err();
        r
    }

    fn check_usable(&self) -> Result<()> {
        if self.poisoned {
            return Err(distributed(
                "a step failed on some rank, so the ranks' states may disagree: build the domain again \
                 (from a checkpoint saved before the failure)",
            ));
        }
        Ok(())
    }

    /// Advances by `seconds` of simulated time (collective; as [`Simulation::run_for`]).
    pub fn run_for(&mut self, seconds: f64) -> Result<()> {
        let n = crate::simulation::steps_named("run duration (s)", seconds, self.local.dt())?;
        self.run_steps(n)
    }

    /// Attaches an observer, called every `interval` steps on rank 0 with the whole state
    /// (collective: every rank calls it, with the same interval; the observer given on other
    /// ranks is dropped). Returns its id on rank 0, `None` elsewhere.
    pub fn attach(&mut self, interval: u64, observer: impl Observer) -> Result<Option<ObserverId>> {
        self.check_usable()?;
        if interval == 0 {
            return Err(Error::OutOfRange { name: "observer interval (steps)", value: 0.0, range: "[1, 2^64)" });
        }
        self.halo.intervals.push(interval);
        self.halo.gather_into_view(&self.local, self.view.as_mut(), false)?;
        match &mut self.view {
            Some(v) => Ok(Some(v.attach(interval, observer)?)),
            None => Ok(None),
        }
    }

    /// The observer `id` on rank 0, if it is of type `T`.
    pub fn observer<T: Observer>(&self, id: ObserverId) -> Option<&T> {
        self.view.as_ref()?.observer(id)
    }

    /// Gathers the whole state (collective) and returns it on rank 0, laid out as one
    /// process's simulation: particles, pair list, histories, integrator, clock, observers.
    pub fn gather(&mut self) -> Result<Option<&Simulation<L, G, I>>> {
        self.check_usable()?;
        self.gather_all()?;
        Ok(self.view.as_ref())
    }

    /// The state hash of the whole simulation (collective), equal to
    /// [`Simulation::state_hash`] of one process run from the same start, on every rank.
    pub fn state_hash(&mut self) -> Result<u64> {
        self.check_usable()?;
        let g = self.gather_all();
        // Rank 0 says whether its gather worked, with the hash: no rank waits on one that
        // returned early.
        let mut h = [self.view.as_ref().filter(|_| g.is_ok()).map_or(0, |v| v.state_hash()), u64::from(g.is_err())];
        self.halo.comm.get().process_at_rank(0).broadcast_into(&mut h[..]);
        g?;
        if h[1] == 1 {
            return Err(distributed("rank 0 could not gather the state"));
        }
        Ok(h[0])
    }

    /// Writes one checkpoint of the whole simulation from rank 0 (collective), in the format
    /// of [`Simulation::save_checkpoint`]: it restores on any rank count or on one process.
    /// An I/O error on rank 0 is returned on every rank.
    pub fn save_checkpoint(&mut self, path: impl AsRef<std::path::Path>) -> Result<()> {
        self.check_usable()?;
        let g = self.gather_all();
        let r = self.view.as_ref().map(|v| g.and_then(|()| v.save_checkpoint(path)));
        let mut failed = u8::from(matches!(r, Some(Err(_))));
        self.halo.comm.get().process_at_rank(0).broadcast_into(&mut failed);
        match r {
            Some(r) => r,
            None if failed == 1 => Err(distributed("rank 0 could not write the checkpoint")),
            None => Ok(()),
        }
    }

    /// Gathers everything a checkpoint holds into the view on rank 0.
    fn gather_all(&mut self) -> Result<()> {
        let sim = &self.local;
        let (lo, hi) = self.halo.owned;
        let slots = sim.contacts.wall_slots;
        let nl = &sim.contacts.neighbours;
        let mut w = Writer::default();
        let idx: Vec<u32> = (lo as u32..hi as u32).collect();
        pack_particles(&mut w, &sim.particles.select(&idx));
        let mut values = Vec::new();
        sim.contacts.wall_history[lo * slots..hi * slots].iter().for_each(|h| h.store(&mut values));
        w.f64s(&values);
        values.clear();
        let mut state = Vec::new();
        sim.integrator.particle_state(sim.particles.len(), &mut state);
        let k = sim.integrator.particle_state_len();
        w.f64s(&state[lo * k..hi * k]);
        w.vecs(nl.reference().map_or(&[][..], |r| &r[lo..hi]));
        // Rows of the owned particles (one process's rows: every partner is local).
        let (mut counts, mut partners) = (Vec::new(), Vec::new());
        if nl.builds() > 0 {
            for i in lo..hi {
                let (a, b) = (nl.row_start(i), nl.row_start(i + 1));
                counts.push((b - a) as u32);
                partners.extend(nl.second()[a..b].iter().map(|&j| self.halo.gidx[j as usize]));
                sim.contacts.pair_history[a..b].iter().for_each(|h| h.store(&mut values));
            }
        }
        w.u32s(&counts);
        w.u32s(&partners);
        w.f64s(&values);
        let parts = self.halo.gather_bytes(w.finish())?;
        let Some(view) = &mut self.view else { return Ok(()) };
        let hl = <L::History as HistoryData>::LEN;
        let unpack = |v: &[f64]| -> Vec<L::History> {
            if hl == 0 { vec![L::History::default(); v.len()] } else { v.chunks(hl).map(L::History::load).collect() }
        };
        let mut all = Particles::select(&sim.particles, &[]);
        let (mut wall, mut istate, mut reference) = (Vec::new(), Vec::new(), Vec::new());
        let (mut row_start, mut first, mut second, mut hist) = (vec![0u32], Vec::new(), Vec::new(), Vec::new());
        for bytes in &parts {
            let mut r = Reader::open(bytes)?;
            let p = unpack_particles(&mut r, sim.particles.period)?;
            let base = all.len() as u32;
            all.append(&p);
            let m = p.len();
            let wh = r.f64s(Some(m * slots * hl), "wall history")?;
            wall.extend(if hl == 0 { vec![L::History::default(); m * slots] } else { unpack(&wh) });
            istate.extend(r.f64s(Some(m * k), "integrator history")?);
            reference.extend(r.vecs(None, "reference")?);
            let c = r.u32s(None, "row counts")?;
            let s = r.u32s(None, "partners")?;
            let h = r.f64s(Some(s.len() * hl), "pair history")?;
            for (row, &cnt) in c.iter().enumerate() {
                let at = *row_start.last().unwrap_or(&0);
                row_start.push(at + cnt);
                first.extend(std::iter::repeat_n(base + row as u32, cnt as usize));
            }
            second.extend(s);
            hist.extend(if hl == 0 { vec![L::History::default(); second.len() - hist.len()] } else { unpack(&h) });
            r.done()?;
        }
        let n = all.len();
        view.particles = all;
        let builds = sim.contacts.neighbours.builds();
        if builds == 0 {
            row_start.clear();
        }
        view.contacts.neighbours = NeighbourList::from_parts(nl.skin(), builds, row_start, first, second, reference);
        view.contacts.pair_history = hist;
        view.contacts.wall_history = wall;
        view.integrator = sim.integrator.clone();
        view.integrator.set_particle_state(&istate, n);
        (view.step, view.time, view.phase) = (sim.step, sim.time, sim.phase);
        view.engine.invalidate();
        Ok(())
    }
}

#[cfg(test)]
mod tests;
