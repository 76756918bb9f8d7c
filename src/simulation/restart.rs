//! Restart: checkpoints (everything a run needs to continue, bitwise), their restore, the
//! scene fingerprint a checkpoint must match, and the state hash of the golden tests.

use super::Simulation;
use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::integrator::Integrator;
use crate::neighbour::NeighbourList;

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// Everything the run needs to continue, as checkpoint bytes (see [`crate::checkpoint`]).
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        use crate::checkpoint::HistoryData;
        let mut w = crate::checkpoint::Writer::default();
        w.bytes(self.fingerprint().as_bytes());
        w.u64(self.step);
        w.f64(self.time);
        w.f64(self.phase);
        self.particles.save_columns(&mut w);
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
        // With one slot per particle (every geometry of the crate) the slot is not hashed, so
        // the hash is the one recorded before walls had slots.
        let slots = self.engine.wall_slots();
        for (k, x) in self.engine.wall_history.iter().enumerate() {
            x.store(&mut values);
            if slots == 1 {
                history(&mut values, &[p.ids[k]], &mut eat);
            } else {
                history(&mut values, &[p.ids[k / slots], (k % slots) as u32], &mut eat);
            }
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
    /// it had, through its own [`crate::Observer::save`] and [`crate::Observer::load`]; an observer whose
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
        let p = crate::particles::Particles::load_columns(&mut r, n, self.particles.period)?;
        let mut nl = NeighbourList::new(self.engine.neighbours.skin());
        nl.load(&mut r, n)?;
        let hl = <L::History as HistoryData>::LEN;
        let ph = r.f64s(Some(nl.len() * hl), "pair history")?;
        let wh = r.f64s(Some(n * self.engine.wall_slots() * hl), "wall history")?;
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
        self.engine.wall_history = unpack(&wh, n * self.engine.wall_slots());
        self.step = step;
        self.time = time;
        self.phase = phase;
        self.engine.invalidate();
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
}

#[cfg(test)]
mod tests {
    use crate::geometry::{Drum, rpm};
    use crate::particles::Fill;
    use crate::simulation::SimulationBuilder;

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
