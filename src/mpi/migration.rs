//! Migration: the step hooks of a domain (ghost refresh before a step, the owned state out
//! after it) and the redistribution of particles between slabs at a rebuild, with their
//! contact histories.

use std::collections::HashMap;
use std::time::Instant;

use mpi::collective::SystemOperation;
use mpi::traits::*;

use super::halo::Halo;
use super::wire::*;
use super::{NONE, distributed};
use crate::checkpoint::{HistoryData, Reader, Writer};
use crate::contact::ContactLaw;
use crate::error::Result;
use crate::geometry::Geometry;
use crate::integrator::Integrator;
use crate::math::Vec3;
use crate::simulation::Simulation;

impl Halo {
    pub(super) fn before_step<L: ContactLaw, G: Geometry, I: Integrator>(
        &mut self,
        sim: &mut Simulation<L, G, I>,
    ) -> Result<()> {
        if std::mem::take(&mut self.rebuild_due) {
            let t0 = Instant::now();
            self.redistribute(sim)?;
            self.stats.rebuild_seconds += t0.elapsed().as_secs_f64();
        }
        // The rebuild test was global: the step must not make its own.
        sim.engine.pending_displacement = Some(0.0);
        Ok(())
    }

    pub(super) fn after_step<L: ContactLaw, G: Geometry, I: Integrator>(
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
        self.rebuild_due = sim.contacts.neighbours.needs_rebuild(global[0]);
        if self.intervals.iter().any(|&k| sim.step.is_multiple_of(k)) {
            self.gather_into_view(sim, view, true)?;
        }
        r
    }

    /// The particles gathered into the view on rank 0 (not the pair list), then, with
    /// `notify`, its observers.
    pub(super) fn gather_into_view<L: ContactLaw, G: Geometry, I: Integrator>(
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
    pub(super) fn refresh<L: ContactLaw, G: Geometry, I: Integrator>(
        &mut self,
        sim: &mut Simulation<L, G, I>,
    ) -> Result<()> {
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
    pub(super) fn redistribute<L: ContactLaw, G: Geometry, I: Integrator>(
        &mut self,
        sim: &mut Simulation<L, G, I>,
    ) -> Result<()> {
        self.stats.rebuilds += 1;
        let hl = <L::History as HistoryData>::LEN;
        let slots = sim.contacts.wall_slots;
        let k = sim.integrator.particle_state_len();
        let n_old = sim.particles.len();
        let (lo, hi) = self.owned;
        let me = self.rank;
        if sim.contacts.neighbours.builds() == 0 {
            // One process wraps every position before its first build.
            sim.wrap_and_displacement();
        }
        // Cells of the owned particles, on the whole run's grid.
        let owned_idx: Vec<u32> = (lo as u32..hi as u32).collect();
        let own = sim.particles.select(&owned_idx);
        sim.contacts.neighbours.cell_order(&sim.model.geometry, &own.positions, &own.radii);
        let cells: Vec<u32> = sim.contacts.neighbours.cells().to_vec();
        let layer = |c: u32| (c as usize / self.per_layer).min(self.layers - 1);
        let slabs = self.balance(&cells);
        let owner_of_layer = self.owner_of_layers(&slabs);
        let dest: Vec<usize> = cells.iter().map(|&c| owner_of_layer[layer(c)] as usize).collect();

        // Migrants, with their wall and integrator histories and their contacts' springs.
        let mut state = Vec::new();
        sim.integrator.particle_state(n_old, &mut state);
        let mut attach: Vec<(Vec<u32>, Vec<u32>, Vec<f64>)> = vec![Default::default(); self.size];
        let nl = &sim.contacts.neighbours;
        if nl.builds() > 0 {
            let zero = L::History::default();
            for (q, (i, j)) in nl.pairs().enumerate() {
                let h = sim.contacts.pair_history[q];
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
            sim.contacts.migrate_out(&out).iter().for_each(|h| h.store(&mut v));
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
        let mut wall: Vec<L::History> = sim.contacts.migrate_out(&stay);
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
        sim.contacts.migrate_in(wall_new);
        sim.integrator.set_particle_state(&state_new, n_new);
        self.owned = (own_lo, own_lo + m);
        sim.owned = Some(self.owned);
        self.gidx = gidx;
        sim.rebuild_list(Some(&previous))?;
        // Springs of pairs that no member owned here before: from the migrants' owners.
        let nl = &sim.contacts.neighbours;
        let ids = &sim.particles.ids;
        for (q, (i, j)) in nl.pairs().enumerate() {
            if !(was_owned[i as usize] || was_owned[j as usize]) {
                let (a, b) = (ids[i as usize], ids[j as usize]);
                // The spring is its old first particle's: seen from i, reversed if that was j.
                sim.contacts.pair_history[q] = match springs.get(&(a.min(b), a.max(b))) {
                    Some(&(h, first)) if first == a => h,
                    Some(&(h, _)) => h.reversed(),
                    None => L::History::default(),
                };
            }
        }
        Ok(())
    }
}
