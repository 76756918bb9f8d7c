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

use std::collections::HashMap;
use std::time::Instant;

use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Threading;
use mpi::traits::*;

use crate::checkpoint::{HistoryData, Reader, Writer};
use crate::contact::ContactLaw;
use crate::engine::raw::serialized::Serialized;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::integrator::Integrator;
use crate::math::Vec3;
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

/// Everything but the local simulation (so the step hooks can borrow both).
struct Halo {
    comm: Serialized<SimpleCommunicator>,
    rank: usize,
    size: usize,
    n_global: usize,
    layers: usize,
    per_layer: usize,
    periodic: bool,
    /// Global index (position in one process's order) of each local particle, ascending.
    gidx: Vec<u32>,
    /// Local index range of the owned particles.
    owned: (usize, usize),
    /// Per rank: local indices of owned particles whose state goes to it after each step.
    send: Vec<Vec<u32>>,
    /// Per rank: local indices of the ghosts it sends, in its order.
    recv: Vec<Vec<u32>>,
    /// Observer intervals (the same on every rank), steps.
    intervals: Vec<u64>,
    rebuild_due: bool,
    stats: DomainStats,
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
        if !sim.engine.spatial_sort() {
            return Err(distributed("the domain needs spatial sorting (the builder's default)"));
        }
        let (rank, size) = (comm.rank() as usize, comm.size() as usize);
        let n_global = sim.particles.len();
        if n_global >= NONE as usize {
            return Err(distributed(format!("{n_global} particles: at most {} under mpi", NONE - 1)));
        }
        let r_max = sim.particles.radii.iter().copied().fold(0.0, f64::max);
        sim.engine.neighbours.set_grid_hint(n_global, r_max);
        let (layers, per_layer) = sim
            .engine
            .neighbours
            .cell_layers(&sim.engine.geometry, n_global, r_max)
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
            periodic: sim.engine.geometry.period().is_some(),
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
        let slots = sim.engine.wall_slots();
        let nl = &sim.engine.neighbours;
        let mut w = Writer::default();
        let idx: Vec<u32> = (lo as u32..hi as u32).collect();
        pack_particles(&mut w, &sim.particles.select(&idx));
        let mut values = Vec::new();
        sim.engine.wall_history[lo * slots..hi * slots].iter().for_each(|h| h.store(&mut values));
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
                sim.engine.pair_history[a..b].iter().for_each(|h| h.store(&mut values));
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
        let builds = sim.engine.neighbours.builds();
        if builds == 0 {
            row_start.clear();
        }
        view.engine.neighbours = NeighbourList::from_parts(nl.skin(), builds, row_start, first, second, reference);
        view.engine.pair_history = hist;
        view.engine.wall_history = wall;
        view.integrator = sim.integrator.clone();
        view.integrator.set_particle_state(&istate, n);
        (view.step, view.time, view.phase) = (sim.step, sim.time, sim.phase);
        view.engine.invalidate();
        Ok(())
    }
}

/// Writes `p` (count, then every column).
fn pack_particles(w: &mut Writer, p: &Particles) {
    w.u64(p.len() as u64);
    p.save_columns(w);
}

/// Reads what [`pack_particles`] wrote.
fn unpack_particles(r: &mut Reader<'_>, period: Option<f64>) -> Result<Particles> {
    let n = r.u64()? as usize;
    Particles::load_columns(r, n, period)
}

/// Splits layers holding `counts` particles into `parts` runs of at least one layer,
/// balanced by particle count: the runs' boundaries are the first layers at which the
/// running count reaches k/parts of the total.
fn split(counts: &[u64], parts: usize) -> Vec<(usize, usize)> {
    let d = counts.len();
    let mut prefix = vec![0u128; d + 1];
    for (l, &c) in counts.iter().enumerate() {
        prefix[l + 1] = prefix[l] + c as u128;
    }
    let total = prefix[d];
    let mut bounds = vec![0usize; parts + 1];
    bounds[parts] = d;
    for k in 1..parts {
        let (lo, hi) = (bounds[k - 1] + 1, d - (parts - k));
        let target = k as u128 * total;
        bounds[k] = (lo..=hi).find(|&b| prefix[b] * parts as u128 >= target).unwrap_or(hi);
    }
    (0..parts).map(|k| (bounds[k], bounds[k + 1])).collect()
}

/// The rows `idx` of `src`, `k` items per row.
fn rows<T: Copy>(src: &[T], idx: &[u32], k: usize) -> Vec<T> {
    let mut out = Vec::with_capacity(idx.len() * k);
    for &i in idx {
        out.extend_from_slice(&src[i as usize * k..(i as usize + 1) * k]);
    }
    out
}

/// Prefix sums of `counts` (MPI displacements).
fn displacements(counts: &[i32]) -> Vec<i32> {
    let mut at = 0;
    counts
        .iter()
        .map(|&c| {
            let d = at;
            at += c;
            d
        })
        .collect()
}

/// Rank 0's `head` and `list` broadcast and compared on every rank; every rank returns the
/// same answer (an error when any rank's differ from rank 0's).
fn agree(comm: &SimpleCommunicator, head: &[u64; 3], list: &[u64]) -> Result<()> {
    let root = comm.process_at_rank(0);
    let mut theirs = *head;
    root.broadcast_into(&mut theirs[..]);
    // Lists of rank 0's length (a rank with another length differs anyway).
    let mut their_list = vec![0u64; theirs[2] as usize];
    if comm.rank() == 0 {
        their_list.copy_from_slice(list);
    }
    root.broadcast_into(&mut their_list[..]);
    let differs = u8::from(theirs != *head || their_list != list);
    let mut any = 0u8;
    comm.all_reduce_into(&differs, &mut any, SystemOperation::max());
    if any == 1 {
        return Err(distributed(
            "the ranks were given different simulations (particle count or state hash) or different \
             observer intervals: every rank must pass the same simulation with the same observers",
        ));
    }
    Ok(())
}

impl Halo {
    fn comm(&self) -> &SimpleCommunicator {
        self.comm.get()
    }

    /// Sends `send[q]` to rank `q` and returns what each rank sent here; `expect[q]`, when
    /// given, is the count rank `q` sends (no count exchange).
    fn exchange<T: Equivalence + Copy + Default>(
        &self,
        send: &[Vec<T>],
        expect: Option<&[i32]>,
    ) -> Result<Vec<Vec<T>>> {
        let fits = send.iter().all(|b| i32::try_from(b.len()).is_ok());
        let too_big = || distributed("a message of more than 2^31 items");
        // A rank whose message would not fit sends −1 to every rank in the count exchange,
        // so that all of them refuse together instead of waiting in the next collective.
        let counts: Vec<i32> = if fits { send.iter().map(|b| b.len() as i32).collect() } else { vec![-1; self.size] };
        let rcounts = match expect {
            // Counts agreed at the last count exchange: the messages have those sizes.
            Some(_) if !fits => return Err(too_big()),
            Some(e) => e.to_vec(),
            None => {
                let mut r = vec![0i32; self.size];
                self.comm().all_to_all_into(&counts[..], &mut r[..]);
                if !fits || r.iter().any(|&c| c < 0) {
                    return Err(too_big());
                }
                r
            }
        };
        let (sd, rd) = (displacements(&counts), displacements(&rcounts));
        // Never an empty buffer (MPI refuses some pointers of empty slices); the counts say
        // what is sent.
        let mut flat: Vec<T> = send.concat();
        flat.push(T::default());
        let mut rflat = vec![T::default(); rcounts.iter().map(|&c| c as usize).sum::<usize>() + 1];
        {
            let sp = Partition::new(&flat[..], &counts[..], &sd[..]);
            let mut rp = PartitionMut::new(&mut rflat[..], &rcounts[..], &rd[..]);
            self.comm().all_to_all_varcount_into(&sp, &mut rp);
        }
        Ok(rcounts.iter().zip(&rd).map(|(&c, &d)| rflat[d as usize..(d + c) as usize].to_vec()).collect())
    }

    /// Gathers each rank's bytes on rank 0 (in rank order; empty elsewhere): the lengths
    /// as u64, then each rank's bytes point to point in pieces of at most 1 GiB, so that no
    /// part nor the whole is bounded by MPI's 32-bit counts (a gathered state passes 2 GiB
    /// near 4 million particles), and no rank can fail alone on a size.
    fn gather_bytes(&self, bytes: Vec<u8>) -> Result<Vec<Vec<u8>>> {
        const PIECE: usize = 1 << 30;
        let root = self.comm().process_at_rank(0);
        let len = bytes.len() as u64;
        if self.rank != 0 {
            root.gather_into(&len);
            for piece in bytes.chunks(PIECE) {
                root.send(piece);
            }
            return Ok(Vec::new());
        }
        let mut lens = vec![0u64; self.size];
        root.gather_into_root(&len, &mut lens[..]);
        let mut parts = Vec::with_capacity(self.size);
        parts.push(bytes);
        for (q, &l) in lens.iter().enumerate().skip(1) {
            let mut part = vec![0u8; l as usize];
            let from = self.comm().process_at_rank(q as i32);
            for piece in part.chunks_mut(PIECE) {
                from.receive_into(piece);
            }
            parts.push(part);
        }
        Ok(parts)
    }

    /// The ranks (other than the layer's owner) that hold layer `l` as ghosts, for slabs
    /// `slabs`.
    fn needs_of_layers(&self, slabs: &[(usize, usize)]) -> Vec<Vec<u32>> {
        let mut needs = vec![Vec::new(); self.layers];
        if self.size == 1 {
            return needs;
        }
        let d = self.layers as i64;
        for (q, &(lo, hi)) in slabs.iter().enumerate() {
            for l in [lo as i64 - 1, hi as i64] {
                let l = if self.periodic { l.rem_euclid(d) } else { l };
                if (0..d).contains(&l) && !(lo..hi).contains(&(l as usize)) && !needs[l as usize].contains(&(q as u32))
                {
                    needs[l as usize].push(q as u32);
                }
            }
        }
        needs
    }

    fn owner_of_layers(&self, slabs: &[(usize, usize)]) -> Vec<u32> {
        let mut owner = vec![0u32; self.layers];
        for (q, &(lo, hi)) in slabs.iter().enumerate() {
            owner[lo..hi].iter_mut().for_each(|o| *o = q as u32);
        }
        owner
    }

    /// Slabs balanced by the particles whose cells are `cells` (this rank's share).
    fn balance(&self, cells: &[u32]) -> Vec<(usize, usize)> {
        let mut counts = vec![0u64; self.layers];
        for &c in cells {
            counts[(c as usize / self.per_layer).min(self.layers - 1)] += 1;
        }
        let mut total = vec![0u64; self.layers];
        self.comm().all_reduce_into(&counts[..], &mut total[..], SystemOperation::sum());
        split(&total, self.size)
    }

    /// Keeps this rank's part of the whole simulation in `sim` (every rank holds it all).
    fn scatter<L: ContactLaw, G: Geometry, I: Integrator>(&mut self, sim: &mut Simulation<L, G, I>) {
        let n = sim.particles.len();
        let builds = sim.engine.neighbours.builds();
        // Ownership: equal runs of one process's order (sorted by cell at the last build, so
        // each run is a slab); the next rebuild moves the boundaries to whole cell layers.
        let owner: Vec<u32> = (0..n).map(|i| (i as u128 * self.size as u128 / n.max(1) as u128) as u32).collect();
        let hint = sim.engine.neighbours.grid_hint();
        let at: Vec<Vec3> = sim.engine.neighbours.reference().map(<[Vec3]>::to_vec).unwrap_or_default();
        let me = self.rank as u32;
        // Ghosts of each rank: the list partners of its particles owned elsewhere.
        let mut ghosts_of: Vec<Vec<u32>> = vec![Vec::new(); self.size];
        if builds > 0 {
            for (i, j) in sim.engine.neighbours.pairs() {
                let (oi, oj) = (owner[i as usize], owner[j as usize]);
                if oi != oj {
                    ghosts_of[oj as usize].push(i);
                    ghosts_of[oi as usize].push(j);
                }
            }
            for g in &mut ghosts_of {
                g.sort_unstable();
                g.dedup();
            }
        }
        let mut local: Vec<u32> = (0..n as u32).filter(|&i| owner[i as usize] == me).collect();
        let owned_len = local.len();
        local.extend_from_slice(&ghosts_of[self.rank]);
        local.sort_unstable();
        let mut to_local = vec![NONE; n];
        for (l, &g) in local.iter().enumerate() {
            to_local[g as usize] = l as u32;
        }
        let lo = local.iter().position(|&g| owner[g as usize] == me).unwrap_or(0);
        self.owned = (lo, lo + owned_len);
        for q in 0..self.size {
            self.send[q] = if q == self.rank {
                Vec::new()
            } else {
                ghosts_of[q].iter().filter(|&&g| owner[g as usize] == me).map(|&g| to_local[g as usize]).collect()
            };
            self.recv[q] = if q == self.rank {
                Vec::new()
            } else {
                ghosts_of[self.rank]
                    .iter()
                    .filter(|&&g| owner[g as usize] == q as u32)
                    .map(|&g| to_local[g as usize])
                    .collect()
            };
        }
        // The local list: one process's pairs between local particles, in the same order.
        let slots = sim.engine.wall_slots();
        let k = sim.integrator.particle_state_len();
        let mut state = Vec::new();
        sim.integrator.particle_state(n, &mut state);
        let new_state: Vec<f64> = rows(&state, &local, k);
        let wall: Vec<L::History> = rows(&sim.engine.wall_history, &local, slots);
        if builds > 0 {
            let nl = &sim.engine.neighbours;
            let (mut row_start, mut first, mut second, mut hist) = (vec![0u32], Vec::new(), Vec::new(), Vec::new());
            for (l, &g) in local.iter().enumerate() {
                let (a, b) = (nl.row_start(g as usize), nl.row_start(g as usize + 1));
                for q in a..b {
                    let j = to_local[nl.second()[q] as usize];
                    if j != NONE {
                        first.push(l as u32);
                        second.push(j);
                        hist.push(sim.engine.pair_history[q]);
                    }
                }
                row_start.push(second.len() as u32);
            }
            let reference: Vec<Vec3> = local.iter().map(|&g| at[g as usize]).collect();
            let mut list = NeighbourList::from_parts(nl.skin(), builds, row_start, first, second, reference);
            if let Some((n, r)) = hint {
                list.set_grid_hint(n, r);
            }
            sim.engine.neighbours = list;
            sim.engine.pair_history = hist;
        }
        sim.particles = sim.particles.select(&local);
        sim.engine.wall_history = wall;
        sim.integrator.set_particle_state(&new_state, local.len());
        sim.engine.owned = Some(self.owned);
        self.gidx = local;
        sim.engine.invalidate();
        sim.replan();
        self.rebuild_due = if builds == 0 {
            true
        } else {
            let local_max = sim.engine.wrap_and_displacement(&mut sim.particles);
            let mut global = 0.0f64;
            self.comm().all_reduce_into(&local_max, &mut global, SystemOperation::max());
            sim.engine.neighbours.needs_rebuild(global)
        };
    }

    fn before_step<L: ContactLaw, G: Geometry, I: Integrator>(&mut self, sim: &mut Simulation<L, G, I>) -> Result<()> {
        if std::mem::take(&mut self.rebuild_due) {
            let t0 = Instant::now();
            self.redistribute(sim)?;
            self.stats.rebuild_seconds += t0.elapsed().as_secs_f64();
        }
        // The rebuild test was global: the step must not make its own.
        sim.engine.pending_displacement = Some(0.0);
        Ok(())
    }

    fn after_step<L: ContactLaw, G: Geometry, I: Integrator>(
        &mut self,
        sim: &mut Simulation<L, G, I>,
        r: Result<()>,
        view: Option<&mut Simulation<L, G, I>>,
    ) -> Result<()> {
        let t0 = Instant::now();
        self.stats.steps += 1;
        if self.size > 1 {
            self.refresh(sim)?;
        }
        let disp = sim.engine.pending_displacement.unwrap_or(f64::INFINITY);
        let local = [if r.is_ok() { disp } else { 0.0 }, if r.is_err() { 1.0 } else { 0.0 }];
        let mut global = [0.0f64; 2];
        self.comm().all_reduce_into(&local[..], &mut global[..], SystemOperation::max());
        self.stats.exchange_seconds += t0.elapsed().as_secs_f64();
        if global[1] > 0.0 {
            return r.and(Err(distributed(format!("step {} failed on another rank", sim.step + 1))));
        }
        self.rebuild_due = sim.engine.neighbours.needs_rebuild(global[0]);
        if self.intervals.iter().any(|&k| sim.step.is_multiple_of(k)) {
            self.gather_into_view(sim, view, true)?;
        }
        r
    }

    /// The particles gathered into the view on rank 0 (not the pair list), then, with
    /// `notify`, its observers.
    fn gather_into_view<L: ContactLaw, G: Geometry, I: Integrator>(
        &self,
        sim: &Simulation<L, G, I>,
        view: Option<&mut Simulation<L, G, I>>,
        notify: bool,
    ) -> Result<()> {
        let (lo, hi) = self.owned;
        let mut w = Writer::default();
        let idx: Vec<u32> = (lo as u32..hi as u32).collect();
        pack_particles(&mut w, &sim.particles.select(&idx));
        let parts = self.gather_bytes(w.finish())?;
        if let Some(view) = view {
            let mut all = sim.particles.select(&[]);
            for bytes in &parts {
                let mut r = Reader::open(bytes)?;
                all.append(&unpack_particles(&mut r, sim.particles.period)?);
            }
            view.particles = all;
            (view.step, view.time, view.phase) = (sim.step, sim.time, sim.phase);
            if notify {
                // A failed output on rank 0 ends its run; the job then ends with it.
                view.notify()?;
            }
        }
        Ok(())
    }

    /// Copies each owned particle's state to the ranks that hold it as a ghost.
    fn refresh<L: ContactLaw, G: Geometry, I: Integrator>(&mut self, sim: &mut Simulation<L, G, I>) -> Result<()> {
        const K: usize = 10;
        let p = &sim.particles;
        let send: Vec<Vec<f64>> = self
            .send
            .iter()
            .map(|list| {
                let mut b = Vec::with_capacity(K * list.len());
                for &i in list {
                    let i = i as usize;
                    b.extend_from_slice(p.positions[i].as_slice());
                    b.extend_from_slice(p.velocities[i].as_slice());
                    b.extend_from_slice(p.angular_velocities[i].as_slice());
                    b.push(p.images[i] as f64);
                }
                b
            })
            .collect();
        self.stats.halo_bytes_sent += 8 * send.iter().map(Vec::len).sum::<usize>() as u64;
        let expect: Vec<i32> = self.recv.iter().map(|l| (K * l.len()) as i32).collect();
        let got = self.exchange(&send, Some(&expect))?;
        let p = &mut sim.particles;
        for (list, b) in self.recv.iter().zip(&got) {
            for (&i, v) in list.iter().zip(b.chunks_exact(K)) {
                let i = i as usize;
                p.positions[i] = Vec3::new(v[0], v[1], v[2]);
                p.velocities[i] = Vec3::new(v[3], v[4], v[5]);
                p.angular_velocities[i] = Vec3::new(v[6], v[7], v[8]);
                p.images[i] = v[9] as i32;
            }
        }
        Ok(())
    }

    /// A rebuild: migration to the re-balanced slabs, the new halo, the sort and the pair
    /// list, with every spring where one process would have it.
    fn redistribute<L: ContactLaw, G: Geometry, I: Integrator>(&mut self, sim: &mut Simulation<L, G, I>) -> Result<()> {
        self.stats.rebuilds += 1;
        let hl = <L::History as HistoryData>::LEN;
        let slots = sim.engine.wall_slots();
        let k = sim.integrator.particle_state_len();
        let n_old = sim.particles.len();
        let (lo, hi) = self.owned;
        let me = self.rank;
        if sim.engine.neighbours.builds() == 0 {
            // One process wraps every position before its first build.
            sim.engine.wrap_and_displacement(&mut sim.particles);
        }
        // Cells of the owned particles, on the whole run's grid.
        let owned_idx: Vec<u32> = (lo as u32..hi as u32).collect();
        let own = sim.particles.select(&owned_idx);
        sim.engine.neighbours.cell_order(&sim.engine.geometry, &own.positions, &own.radii);
        let cells: Vec<u32> = sim.engine.neighbours.cells().to_vec();
        let layer = |c: u32| (c as usize / self.per_layer).min(self.layers - 1);
        let slabs = self.balance(&cells);
        let owner_of_layer = self.owner_of_layers(&slabs);
        let dest: Vec<usize> = cells.iter().map(|&c| owner_of_layer[layer(c)] as usize).collect();

        // Migrants, with their wall and integrator histories and their contacts' springs.
        let mut state = Vec::new();
        sim.integrator.particle_state(n_old, &mut state);
        let mut attach: Vec<(Vec<u32>, Vec<u32>, Vec<f64>)> = vec![Default::default(); self.size];
        let nl = &sim.engine.neighbours;
        if nl.builds() > 0 {
            let zero = L::History::default();
            for (q, (i, j)) in nl.pairs().enumerate() {
                let h = sim.engine.pair_history[q];
                if h == zero {
                    continue;
                }
                let (i, j) = (i as usize, j as usize);
                let mut sent = usize::MAX;
                for m in [i, j] {
                    if (lo..hi).contains(&m) && dest[m - lo] != me && dest[m - lo] != sent {
                        sent = dest[m - lo];
                        let a = &mut attach[sent];
                        a.0.push(sim.particles.ids[i]);
                        a.1.push(sim.particles.ids[j]);
                        h.store(&mut a.2);
                    }
                }
            }
        }
        let mut msgs = vec![Vec::new(); self.size];
        for (q, msg) in msgs.iter_mut().enumerate() {
            if q == me {
                continue;
            }
            let out: Vec<u32> = (lo..hi).filter(|&i| dest[i - lo] == q).map(|i| i as u32).collect();
            let mut w = Writer::default();
            pack_particles(&mut w, &sim.particles.select(&out));
            w.u32s(&out.iter().map(|&i| self.gidx[i as usize]).collect::<Vec<_>>());
            w.u32s(&out.iter().map(|&i| cells[i as usize - lo]).collect::<Vec<_>>());
            let mut v = Vec::new();
            for &i in &out {
                let i = i as usize;
                sim.engine.wall_history[i * slots..(i + 1) * slots].iter().for_each(|h| h.store(&mut v));
            }
            w.f64s(&v);
            w.f64s(&rows(&state, &out, k));
            w.u32s(&attach[q].0);
            w.u32s(&attach[q].1);
            w.f64s(&attach[q].2);
            *msg = w.finish();
        }
        let got = self.exchange(&msgs, None)?;

        // The new owned particles, sorted by (cell, previous global index): one process's
        // stable sort by cell.
        let stay: Vec<u32> = (lo..hi).filter(|&i| dest[i - lo] == me).map(|i| i as u32).collect();
        let mut own = sim.particles.select(&stay);
        let mut keys: Vec<(u32, u32)> = stay.iter().map(|&i| (cells[i as usize - lo], self.gidx[i as usize])).collect();
        let mut old_local: Vec<u32> = stay.clone();
        let mut wall: Vec<L::History> = rows(&sim.engine.wall_history, &stay, slots);
        let mut istate: Vec<f64> = rows(&state, &stay, k);
        // By the pair's ids (smaller first): the spring and the id of the particle it belongs
        // to (the old list's first particle of the pair).
        let mut springs: HashMap<(u32, u32), (L::History, u32)> = HashMap::new();
        // (id, old local index), sorted by id: the old index of a particle by its id.
        let mut by_id: Vec<(u32, u32)> = sim.particles.ids.iter().enumerate().map(|(i, &id)| (id, i as u32)).collect();
        by_id.sort_unstable();
        let old_index = |id: u32| by_id.binary_search_by_key(&id, |&(k, _)| k).map_or(NONE, |at| by_id[at].1);
        for (q, bytes) in got.iter().enumerate() {
            if q == me {
                continue;
            }
            let mut r = Reader::open(bytes)?;
            let p = unpack_particles(&mut r, sim.particles.period)?;
            let m = p.len();
            let g = r.u32s(Some(m), "global indices")?;
            let c = r.u32s(Some(m), "cells")?;
            let wh = r.f64s(Some(m * slots * hl), "wall history")?;
            if hl == 0 {
                wall.extend(vec![L::History::default(); m * slots]);
            } else {
                wall.extend(wh.chunks(hl).map(L::History::load));
            }
            istate.extend(r.f64s(Some(m * k), "integrator history")?);
            let (a, b) = (r.u32s(None, "spring ids")?, r.u32s(None, "spring ids")?);
            let h = r.f64s(Some(a.len() * hl), "springs")?;
            for (s, (&a, &b)) in a.iter().zip(&b).enumerate() {
                let spring = if hl == 0 { L::History::default() } else { L::History::load(&h[s * hl..(s + 1) * hl]) };
                springs.insert((a.min(b), a.max(b)), (spring, a));
            }
            r.done()?;
            self.stats.migrated_in += m as u64;
            keys.extend(c.iter().copied().zip(g.iter().copied()));
            // A migrant that was a ghost here keeps its old index: its pairs with particles
            // owned here carry their springs from this rank's list.
            old_local.extend(p.ids.iter().map(|&id| old_index(id)));
            own.append(&p);
        }
        let mut order: Vec<u32> = (0..keys.len() as u32).collect();
        order.sort_unstable_by_key(|&i| keys[i as usize]);
        own.permute(&order);
        let own_cells: Vec<u32> = order.iter().map(|&i| keys[i as usize].0).collect();
        let own_old: Vec<u32> = order.iter().map(|&i| old_local[i as usize]).collect();
        let own_wall: Vec<L::History> = rows(&wall, &order, slots);
        let own_state: Vec<f64> = rows(&istate, &order, k);
        let m = own.len();

        // Global indices: the owned runs follow each other in rank order.
        let mut all_counts = vec![0u64; self.size];
        self.comm().all_gather_into(&(m as u64), &mut all_counts[..]);
        let offset: u64 = all_counts[..me].iter().sum();
        // The halo: owned particles in a layer another rank holds as ghosts.
        let needs = self.needs_of_layers(&slabs);
        let mut ghost_out: Vec<Vec<u32>> = vec![Vec::new(); self.size];
        for (o, &c) in own_cells.iter().enumerate() {
            for &q in &needs[layer(c)] {
                ghost_out[q as usize].push(o as u32);
            }
        }
        let mut gmsgs = vec![Vec::new(); self.size];
        for (q, msg) in gmsgs.iter_mut().enumerate() {
            if ghost_out[q].is_empty() {
                continue;
            }
            let mut w = Writer::default();
            pack_particles(&mut w, &own.select(&ghost_out[q]));
            w.u32s(&ghost_out[q].iter().map(|&o| (offset + o as u64) as u32).collect::<Vec<_>>());
            *msg = w.finish();
        }
        let ggot = self.exchange(&gmsgs, None)?;
        // Every ghost received, in source order; then (global index, source, position in
        // its message, index in `gall`).
        let empty = sim.particles.select(&[]);
        let mut gall = empty.clone();
        let mut ghosts: Vec<(u32, usize, u32, u32)> = Vec::new();
        for (q, bytes) in ggot.iter().enumerate() {
            if bytes.is_empty() {
                continue;
            }
            let mut r = Reader::open(bytes)?;
            let p = unpack_particles(&mut r, sim.particles.period)?;
            let g = r.u32s(Some(p.len()), "global indices")?;
            r.done()?;
            let base = gall.len() as u32;
            ghosts.extend(g.iter().enumerate().map(|(s, &g)| (g, q, s as u32, base + s as u32)));
            gall.append(&p);
        }
        ghosts.sort_unstable();
        let lower = ghosts.partition_point(|&(g, ..)| (g as u64) < offset);

        // Assemble: ghosts below, owned, ghosts above, all in global order.
        let flat = |r: &[(u32, usize, u32, u32)]| r.iter().map(|x| x.3).collect::<Vec<u32>>();
        let mut p = gall.select(&flat(&ghosts[..lower]));
        let own_lo = p.len();
        p.append(&own);
        p.append(&gall.select(&flat(&ghosts[lower..])));
        let ghost_local = |t: usize| if t < lower { t } else { own_lo + m + (t - lower) };
        let mut previous = Vec::with_capacity(p.len());
        let mut gidx = Vec::with_capacity(p.len());
        let old_of = |t: usize| old_index(gall.ids[ghosts[t].3 as usize]);
        previous.extend((0..lower).map(old_of));
        previous.extend_from_slice(&own_old);
        previous.extend((lower..ghosts.len()).map(old_of));
        gidx.extend(ghosts[..lower].iter().map(|x| x.0));
        gidx.extend((0..m).map(|o| (offset + o as u64) as u32));
        gidx.extend(ghosts[lower..].iter().map(|x| x.0));
        let mut recv_at: Vec<Vec<(u32, u32)>> = vec![Vec::new(); self.size];
        for (t, &(_, q, s, _)) in ghosts.iter().enumerate() {
            recv_at[q].push((s, ghost_local(t) as u32));
        }
        for (q, at) in recv_at.iter_mut().enumerate() {
            at.sort_unstable();
            self.recv[q] = at.iter().map(|&(_, l)| l).collect();
        }
        for (q, out) in ghost_out.iter().enumerate() {
            self.send[q] = out.iter().map(|&o| own_lo as u32 + o).collect();
        }
        let n_new = p.len();
        let mut wall_new = vec![L::History::default(); n_new * slots];
        wall_new[own_lo * slots..(own_lo + m) * slots].copy_from_slice(&own_wall);
        let mut state_new = vec![0.0; n_new * k];
        state_new[own_lo * k..(own_lo + m) * k].copy_from_slice(&own_state);
        // Which new particles this rank owned before: their springs here are one process's.
        let was_owned: Vec<bool> = previous.iter().map(|&o| o != NONE && (lo..hi).contains(&(o as usize))).collect();

        sim.particles = p;
        sim.engine.wall_history = wall_new;
        sim.integrator.set_particle_state(&state_new, n_new);
        self.owned = (own_lo, own_lo + m);
        sim.engine.owned = Some(self.owned);
        self.gidx = gidx;
        sim.engine.rebuild(&sim.particles, Some(&previous))?;
        // Springs of pairs that no member owned here before: from the migrants' owners.
        let nl = &sim.engine.neighbours;
        let ids = &sim.particles.ids;
        for (q, (i, j)) in nl.pairs().enumerate() {
            if !(was_owned[i as usize] || was_owned[j as usize]) {
                let (a, b) = (ids[i as usize], ids[j as usize]);
                // The spring is its old first particle's: seen from i, reversed if that was j.
                sim.engine.pair_history[q] = match springs.get(&(a.min(b), a.max(b))) {
                    Some(&(h, first)) if first == a => h,
                    Some(&(h, _)) => h.reversed(),
                    None => L::History::default(),
                };
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::split;

    #[test]
    fn split_balances_and_keeps_a_layer_each() {
        assert_eq!(split(&[10, 10, 10, 10], 2), vec![(0, 2), (2, 4)]);
        // All in the last layer: the first ranks still get a layer each.
        assert_eq!(split(&[0, 0, 0, 40], 3), vec![(0, 2), (2, 3), (3, 4)]);
        assert_eq!(split(&[5; 7], 1), vec![(0, 7)]);
        // 31 particles in thirds: the running count first reaches 31/3 at layer 5 (14) and
        // 62/3 at layer 6 (23), by hand.
        assert_eq!(split(&[3, 1, 4, 1, 5, 9, 2, 6], 3), vec![(0, 5), (5, 6), (6, 8)]);
    }
}
