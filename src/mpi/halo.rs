//! The halo: this rank's slab, its ghosts, and the exchanges with the other ranks (the
//! owned particles' state out, the ghosts' in, byte gathers, the slab balance, the first
//! scatter).

use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::traits::*;

use super::wire::*;
use super::{DomainStats, NONE, SimpleCommunicator, distributed};
use crate::contact::ContactLaw;
use crate::engine::raw::serialized::Serialized;
use crate::error::Result;
use crate::geometry::Geometry;
use crate::integrator::Integrator;
use crate::math::Vec3;
use crate::neighbour::NeighbourList;
use crate::simulation::Simulation;

/// Everything but the local simulation (so the step hooks can borrow both).
pub(super) struct Halo {
    pub(super) comm: Serialized<SimpleCommunicator>,
    pub(super) rank: usize,
    pub(super) size: usize,
    pub(super) n_global: usize,
    pub(super) layers: usize,
    pub(super) per_layer: usize,
    pub(super) periodic: bool,
    /// Global index (position in one process's order) of each local particle, ascending.
    pub(super) gidx: Vec<u32>,
    /// Local index range of the owned particles.
    pub(super) owned: (usize, usize),
    /// Per rank: local indices of owned particles whose state goes to it after each step.
    pub(super) send: Vec<Vec<u32>>,
    /// Per rank: local indices of the ghosts it sends, in its order.
    pub(super) recv: Vec<Vec<u32>>,
    /// Observer intervals (the same on every rank), steps.
    pub(super) intervals: Vec<u64>,
    pub(super) rebuild_due: bool,
    pub(super) stats: DomainStats,
}

impl Halo {
    pub(super) fn comm(&self) -> &SimpleCommunicator {
        self.comm.get()
    }

    /// Sends `send[q]` to rank `q` and returns what each rank sent here; `expect[q]`, when
    /// given, is the count rank `q` sends (no count exchange).
    pub(super) fn exchange<T: Equivalence + Copy + Default>(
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
    pub(super) fn gather_bytes(&self, bytes: Vec<u8>) -> Result<Vec<Vec<u8>>> {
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
    pub(super) fn needs_of_layers(&self, slabs: &[(usize, usize)]) -> Vec<Vec<u32>> {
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

    pub(super) fn owner_of_layers(&self, slabs: &[(usize, usize)]) -> Vec<u32> {
        let mut owner = vec![0u32; self.layers];
        for (q, &(lo, hi)) in slabs.iter().enumerate() {
            owner[lo..hi].iter_mut().for_each(|o| *o = q as u32);
        }
        owner
    }

    /// Slabs balanced by the particles whose cells are `cells` (this rank's share).
    pub(super) fn balance(&self, cells: &[u32]) -> Vec<(usize, usize)> {
        let mut counts = vec![0u64; self.layers];
        for &c in cells {
            counts[(c as usize / self.per_layer).min(self.layers - 1)] += 1;
        }
        let mut total = vec![0u64; self.layers];
        self.comm().all_reduce_into(&counts[..], &mut total[..], SystemOperation::sum());
        split(&total, self.size)
    }

    /// Keeps this rank's part of the whole simulation in `sim` (every rank holds it all).
    pub(super) fn scatter<L: ContactLaw, G: Geometry, I: Integrator>(&mut self, sim: &mut Simulation<L, G, I>) {
        let n = sim.particles.len();
        let builds = sim.contacts.neighbours.builds();
        // Ownership: equal runs of one process's order (sorted by cell at the last build, so
        // each run is a slab); the next rebuild moves the boundaries to whole cell layers.
        let owner: Vec<u32> = (0..n).map(|i| (i as u128 * self.size as u128 / n.max(1) as u128) as u32).collect();
        let hint = sim.contacts.neighbours.grid_hint();
        let at: Vec<Vec3> = sim.contacts.neighbours.reference().map(<[Vec3]>::to_vec).unwrap_or_default();
        let me = self.rank as u32;
        // Ghosts of each rank: the list partners of its particles owned elsewhere.
        let mut ghosts_of: Vec<Vec<u32>> = vec![Vec::new(); self.size];
        if builds > 0 {
            for (i, j) in sim.contacts.neighbours.pairs() {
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
        let slots = sim.contacts.wall_slots;
        let k = sim.integrator.particle_state_len();
        let mut state = Vec::new();
        sim.integrator.particle_state(n, &mut state);
        let new_state: Vec<f64> = rows(&state, &local, k);
        let wall: Vec<L::History> = rows(&sim.contacts.wall_history, &local, slots);
        if builds > 0 {
            let nl = &sim.contacts.neighbours;
            let (mut row_start, mut first, mut second, mut hist) = (vec![0u32], Vec::new(), Vec::new(), Vec::new());
            for (l, &g) in local.iter().enumerate() {
                let (a, b) = (nl.row_start(g as usize), nl.row_start(g as usize + 1));
                for q in a..b {
                    let j = to_local[nl.second()[q] as usize];
                    if j != NONE {
                        first.push(l as u32);
                        second.push(j);
                        hist.push(sim.contacts.pair_history[q]);
                    }
                }
                row_start.push(second.len() as u32);
            }
            let reference: Vec<Vec3> = local.iter().map(|&g| at[g as usize]).collect();
            let mut list = NeighbourList::from_parts(nl.skin(), builds, row_start, first, second, reference);
            if let Some((n, r)) = hint {
                list.set_grid_hint(n, r);
            }
            sim.contacts.neighbours = list;
            sim.contacts.pair_history = hist;
        }
        sim.particles = sim.particles.select(&local);
        sim.contacts.wall_history = wall;
        sim.integrator.set_particle_state(&new_state, local.len());
        sim.owned = Some(self.owned);
        self.gidx = local;
        sim.engine.invalidate();
        sim.replan();
        self.rebuild_due = if builds == 0 {
            true
        } else {
            let local_max = sim.wrap_and_displacement();
            let mut global = 0.0f64;
            self.comm().all_reduce_into(&local_max, &mut global, SystemOperation::max());
            sim.contacts.neighbours.needs_rebuild(global)
        };
    }
}
