//! Restart: checkpoints (everything a run needs to continue, bitwise), their restore, the
//! scene fingerprint a checkpoint must match, and the state hash of the golden tests.

use super::Simulation;
use super::fingerprint::{compare_scenes, scene_fields};
use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::integrator::Integrator;
use crate::neighbour::ContactState;

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// Everything the run needs to continue, as checkpoint bytes (see [`crate::checkpoint`]).
    pub fn checkpoint_bytes(&self) -> Vec<u8> {
        let mut w = crate::checkpoint::Writer::default();
        self.write_checkpoint(&mut w, &self.observer_states());
        w.finish()
    }

    /// Each attached observer's saved state ([`Observer::save`]), taken before a file is
    /// opened (an observer's code runs while no file is half-written).
    ///
    /// [`Observer::save`]: crate::Observer::save
    fn observer_states(&self) -> Vec<Option<Vec<u8>>> {
        self.observers.iter().map(|o| o.as_ref().and_then(|(_, o)| o.save())).collect()
    }

    /// The checkpoint's payload into `w` (in memory, or streamed into a file), with the
    /// observers' states `observers`.
    fn write_checkpoint(&self, w: &mut crate::checkpoint::Writer, observers: &[Option<Vec<u8>>]) {
        w.bytes(self.fingerprint().as_bytes());
        w.u64(self.step);
        w.f64(self.time);
        w.f64(self.phase);
        self.particles.save_columns(w);
        self.contacts.save(w);
        self.integrator.save(&mut crate::checkpoint::StateWriter(w));
        w.u64(observers.len() as u64);
        for o in observers {
            match o {
                Some(b) => {
                    w.u64(1);
                    w.bytes(b);
                }
                None => w.u64(0),
            }
        }
        // Version 4: the container's current angular velocity (state since set_drum_speed).
        w.f64(self.model.geometry.angular_velocity());
        // Version 5: the rigid clumps.
        super::clumps::Clumps::save(self.clumps.as_ref(), w);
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
        // A clump's own state (its members' follow from it); nothing for spheres.
        if let Some(c) = &self.clumps {
            for k in 0..c.bodies.len() {
                let b = &c.bodies;
                let q = c.rigid.orientations[k].quaternion();
                for v in [b.positions[k], b.velocities[k], c.rigid.momenta[k], b.forces[k], b.torques[k]] {
                    v.iter().for_each(|x| eat(x.to_bits()));
                }
                [q.w, q.i, q.j, q.k].iter().for_each(|x| eat(x.to_bits()));
                eat(b.images[k] as u32 as u64);
            }
        }
        let mut values = Vec::new();
        let history = |values: &mut Vec<f64>, ids: &[u32], eat: &mut dyn FnMut(u64)| {
            if values.iter().any(|&v| v != 0.0) {
                ids.iter().for_each(|&id| eat(id as u64));
                values.iter().for_each(|v| eat(v.to_bits()));
            }
            values.clear();
        };
        let (first, second) = (self.contacts.neighbours.first(), self.contacts.neighbours.second());
        for (k, x) in self.contacts.pair_history.iter().enumerate() {
            x.store(&mut values);
            history(&mut values, &[p.ids[first[k] as usize], p.ids[second[k] as usize]], &mut eat);
        }
        // With one slot per particle (every geometry of the crate) the slot is not hashed, so
        // the hash is the one recorded before walls had slots.
        let slots = self.contacts.wall_slots;
        for (k, x) in self.contacts.wall_history.iter().enumerate() {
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
        // The file is streamed (through a buffer of about a mebibyte): saving holds no copy
        // of it, so a large simulation's peak memory does not grow when it checkpoints.
        let observers = self.observer_states();
        crate::fs::write_atomic_with(path, |f| {
            let mut w = crate::checkpoint::Writer::spilling(f.get_ref().try_clone()?)?;
            self.write_checkpoint(&mut w, &observers);
            w.finish_file()
        })
    }

    /// Restores a checkpoint written by [`Self::save_checkpoint`] into this simulation,
    /// which must have been built from the same scene. Nothing is changed unless the whole
    /// checkpoint is valid (an observer that refuses its saved state is given back the state
    /// it had, through its own [`Observer::save`] and [`Observer::load`]; an observer whose
    /// `save` returns `None` cannot be given back its state, and keeps the checkpoint's if it
    /// loaded one).
    ///
    /// A file that cannot be read is [`Error::Io`]; a checkpoint of another scene is
    /// [`Error::CheckpointMismatch`], naming the first setting that differs (see
    /// [`Self::restore_state_from`] to continue under changed settings); an invalid value
    /// is [`Error::CheckpointValue`], naming the particle and the field (see
    /// [`Self::restore_bytes`] for what is checked).
    ///
    /// [`Observer::save`]: crate::Observer::save
    /// [`Observer::load`]: crate::Observer::load
    pub fn restore_checkpoint(&mut self, path: impl AsRef<std::path::Path>) -> Result<()> {
        // Streamed: the file is read twice through a small buffer (its hash checked first),
        // so restoring holds no copy of it.
        self.restore_from(crate::checkpoint::Reader::open_file(path.as_ref())?)
    }

    /// Restores checkpoint bytes (see [`Self::restore_checkpoint`]).
    ///
    /// Every value is checked as strictly as the builder checks its input, and nothing is
    /// changed if one fails: ids (each of `0..n` exactly once); radii (finite, > 0); masses,
    /// inverse masses and inverse moments of inertia (finite, > 0, consistent with the
    /// radius for a solid sphere, and a density of at most [`crate::limits::MAX_DENSITY`]);
    /// positions inside the geometry ([`Geometry::contains`], and within the periodic cell);
    /// finite velocities, angular velocities, forces, torques and contact histories; spins,
    /// stored forces and torques within [`super::MAX_SPIN_SURFACE_SPEED`],
    /// [`super::MAX_SPIN_STEP_ANGLE`] and [`super::MAX_STEP_SPEED_CHANGE`]; image counts
    /// within ±[`super::MAX_IMAGE_COUNT`] (0 unless periodic); a neighbour build count below
    /// [`super::MAX_BUILDS`]; an
    /// axial speed of at most [`super::MAX_AXIAL_STEP_FRACTION`] × period / dt; a finite time
    /// and shell angle; `time = step · dt` (to rounding); `step` below [`super::MAX_STEPS`];
    /// a finite integrator history; and, as the builder checks them, the restored sizes
    /// against the geometry (a drum larger than the largest diameter, a periodic cell of at
    /// least two search cutoffs) and the restored masses and radii against the time step
    /// (unless the simulation was built with `allow_large_dt`), refused as
    /// [`Error::Checkpoint`].
    pub fn restore_bytes(&mut self, bytes: &[u8]) -> Result<()> {
        self.restore_from(crate::checkpoint::Reader::open(bytes)?)
    }

    /// [`Self::restore_bytes`] from an opened (verified) checkpoint.
    fn restore_from(&mut self, r: crate::checkpoint::Reader<'_>) -> Result<()> {
        let c = self.read_checkpoint(r, false)?;
        // Everything read and checked. The observers check their own states as they load
        // them: if one refuses, those already loaded (and the one that refused) get back the
        // state they saved just before, and nothing else has been changed.
        let mut before: Vec<(usize, Option<Vec<u8>>)> = Vec::new();
        for (k, st) in c.observers.iter().enumerate() {
            let (Some((_, o)), Some(b)) = (self.observers[k].as_mut(), st) else { continue };
            before.push((k, o.save()));
            if let Err(e) = o.load(b) {
                for (k, old) in before {
                    if let (Some((_, o)), Some(old)) = (self.observers[k].as_mut(), old) {
                        // The state came from the observer itself a moment ago.
                        let _ = o.load(&old);
                    }
                }
                return Err(e);
            }
        }
        let (step, time, phase) = (c.step, c.time, c.phase);
        if let Some(omega) = c.speed
            && omega != self.model.geometry.angular_velocity()
        {
            // Checked in read_checkpoint: finite, and within the rim-speed rule.
            self.model.geometry.set_angular_velocity(omega)?;
        }
        self.install(c, step, time, phase);
        Ok(())
    }

    /// Continues a checkpoint's state in this simulation, which may have been built with
    /// changed settings: another drum speed, time step, gravity, contact law parameters
    /// (friction, stiffness, damping), wall law or overlap guard — the way LIGGGHTS reads a
    /// restart file and then changes `pair_coeff` or the time step.
    ///
    /// Taken from the checkpoint: every particle's id, position, velocity, angular velocity,
    /// periodic image count, radius, mass and inertia, force and torque, the pair list with
    /// its contact springs, the wall springs, the integrator's history, the step count, time
    /// and shell angle. Kept from this simulation: its settings (geometry, laws, dt,
    /// gravity, ...) and its observers, which keep their own state.
    ///
    /// * Time continues as the checkpoint's time. With the same dt the step count is the
    ///   checkpoint's; with another dt it becomes `round(time / dt)` and the time
    ///   `step · dt` (within dt/2 of the checkpoint's), and the integrator's history is
    ///   restarted with its bootstrap (Adams–Bashforth 3 takes an Euler step, then a
    ///   second-order one; velocity Verlet evaluates the forces anew), since a history
    ///   recorded at another step cannot be reused.
    /// * A spring longer than a changed friction coefficient allows is capped by the law at
    ///   its next evaluation, as for any sliding contact.
    /// * A changed drum radius or length is accepted when every particle still lies inside
    ///   (and, periodic, within the new cell); the image counts are kept, so unwrapped axial
    ///   coordinates then count whole periods of the new length.
    /// * Refused, with [`Error::CheckpointMismatch`] naming the setting: another particle
    ///   count, geometry kind (a drum's ends, or any change of the geometry other than in
    ///   its numbers), integrator, or Verlet skin (the pair list and its springs are stored
    ///   for one skin). Every value is checked as in [`Self::restore_bytes`], against this
    ///   simulation's geometry and dt. Nothing is changed when anything is refused.
    ///
    /// `source` is a file path or checkpoint bytes ([`CheckpointSource`]).
    ///
    /// Settle a bed at rest, save it, and continue at 10 rpm with more friction and a
    /// smaller time step:
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// let builder = || {
    ///     SimulationBuilder::new()
    ///         .geometry(Drum::periodic(0.02, 0.02, 0.0))
    ///         .fill(Fill::lattice(100))
    ///         .seed(1)
    ///         .threads(1)
    /// };
    /// let mut settle = builder().build()?;
    /// settle.run_steps(200)?;
    /// let dir = std::env::temp_dir().join(format!("drumdem-doc-{}", std::process::id()));
    /// std::fs::create_dir_all(&dir)?;
    /// let path = dir.join("settled.ckpt");
    /// settle.save_checkpoint(&path)?;
    ///
    /// let law = LinearSpringDashpot { mu: 0.8, ..LinearSpringDashpot::table1() };
    /// let mut spin = builder()
    ///     .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
    ///     .law(law)
    ///     .dt(5e-6)
    ///     .build()?;
    /// spin.restore_state_from(&path)?;
    /// assert_eq!(spin.particles().positions(), settle.particles().positions());
    /// assert_eq!(spin.steps(), 400); // the same 2 ms at half the time step
    /// spin.run_steps(100)?;
    /// # std::fs::remove_dir_all(&dir)?;
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn restore_state_from<'a>(&mut self, source: impl Into<CheckpointSource<'a>>) -> Result<()> {
        let r = match source.into() {
            CheckpointSource::Bytes(b) => crate::checkpoint::Reader::open(b)?,
            CheckpointSource::Path(path) => crate::checkpoint::Reader::open_file(path)?,
        };
        let mut c = self.read_checkpoint(r, true)?;
        let dt = self.dt;
        let (mut step, mut time) = (c.step, c.time);
        if c.dt != dt {
            c.integrator.reset();
            let n = (time / dt).round();
            if !(0.0..(super::MAX_STEPS as f64)).contains(&n) {
                return Err(Error::CheckpointValue {
                    id: None,
                    field: "step count at the new dt",
                    value: n,
                    range: format!("[0, 2^53) steps of dt = {dt} s"),
                });
            }
            step = n as u64;
            time = step as f64 * dt;
        }
        let phase = c.phase;
        let stale = c.geometry_changed;
        self.install(c, step, time, phase);
        // Pairs that touch across a moved seam or wall were never listed: rebuild (the
        // springs of the pairs that remain are carried over as at any rebuild).
        self.contacts.stale_list = stale;
        Ok(())
    }

    /// Replaces the state by a checkpoint that has been read and checked.
    fn install(&mut self, c: Loaded<L::History, I>, step: u64, time: f64, phase: f64) {
        self.integrator = c.integrator;
        self.particles = c.particles;
        self.clumps = c.clumps;
        self.contacts = c.contacts;
        self.step = step;
        self.time = time;
        self.phase = phase;
        self.engine.invalidate();
        self.replan();
    }

    /// Reads and checks a whole checkpoint without changing anything. `continuing`: the
    /// settings may differ (see [`Self::restore_state_from`]); otherwise they must match.
    fn read_checkpoint(&self, mut r: crate::checkpoint::Reader<'_>, continuing: bool) -> Result<Loaded<L::History, I>> {
        let fp = r.bytes()?;
        let fp = String::from_utf8_lossy(&fp);
        let ours = self.fingerprint();
        let dt_written = if fp == ours { self.dt } else { compare_scenes(&fp, &ours, continuing)? };
        let geometry_changed = fp != ours
            && match (scene_fields(&fp), scene_fields(&ours)) {
                (Some(a), Some(b)) => a.iter().zip(&b).any(|((f, x), (_, y))| *f == "geometry" && x != y),
                _ => true,
            };
        let n = self.particles.len();
        let step = r.u64()?;
        let time = r.f64()?;
        let phase = if r.version() >= 2 { r.f64()? } else { self.model.geometry.angular_velocity() * time };
        let mut p = crate::particles::Particles::load_columns(&mut r, n, self.particles.period)?;
        let contacts = self.contacts.read(&mut r, n)?;
        let mut integrator = self.integrator.clone();
        // A clump simulation integrates its bodies (their count is checked below).
        let n_integrated = self.clumps.as_ref().map_or(n, |c| c.bodies.len());
        integrator.load(&mut crate::checkpoint::StateReader(&mut r), n_integrated)?;
        let n_obs = r.u64()?;
        if !continuing && n_obs != self.observers.len() as u64 {
            return Err(Error::checkpoint(format!(
                "{n_obs} observers saved, {} attached: restore_checkpoint / restore_bytes give each observer its \
                 saved state, so attach the same observers, in the same order, before restoring; or continue without \
                 their states with restore_state_from (it keeps this simulation's observers as they are)",
                self.observers.len()
            )));
        }
        let mut observers = Vec::new();
        for _ in 0..n_obs {
            let st = match r.u64()? {
                0 => None,
                1 => Some(r.bytes()?),
                v => return Err(Error::checkpoint(format!("observer state flag {v}, expected 0 or 1"))),
            };
            if !continuing {
                observers.push(st);
            }
        }
        let saved_speed = if r.version() >= 4 { Some(r.f64()?) } else { None };
        let clumps =
            if r.version() >= 5 { super::clumps::Clumps::load(&mut r, &mut p, &self.model.geometry)? } else { None };
        if clumps.as_ref().map(|c| c.bodies.len()) != self.clumps.as_ref().map(|c| c.bodies.len()) {
            return Err(Error::checkpoint(format!(
                "{} clumps saved, this simulation has {}",
                clumps.as_ref().map_or(0, |c| c.bodies.len()),
                self.clumps.as_ref().map_or(0, |c| c.bodies.len())
            )));
        }
        r.done()?;
        // Continuing under changed settings keeps this simulation's speed.
        let speed = saved_speed.filter(|_| !continuing);
        self.check_clock(step, time, phase, dt_written)?;
        if let Some(omega) = speed {
            self.check_speed(omega, &p.radii)?;
        }
        self.check_particles(&p)?;
        self.check_wall_overlaps(&p, time, phase)?;
        contacts.check_finite()?;
        contacts.check_springs(&p.ids, &p.radii, |h| self.model.law.spring_length(h))?;
        Ok(Loaded {
            dt: dt_written,
            step,
            time,
            phase,
            particles: p,
            contacts,
            integrator,
            observers,
            geometry_changed,
            speed,
            clumps,
        })
    }
}

/// A checkpoint read and checked, not yet installed.
struct Loaded<H, I> {
    /// The time step the checkpoint was written with, s.
    dt: f64,
    step: u64,
    time: f64,
    phase: f64,
    particles: crate::particles::Particles,
    contacts: ContactState<H>,
    integrator: I,
    /// The observers' states (empty when continuing under changed settings).
    observers: Vec<Option<Vec<u8>>>,
    /// The checkpoint's geometry differs from this simulation's (in its numbers): its pair
    /// list was built for the other one.
    geometry_changed: bool,
    /// The container's angular velocity when saved, rad/s (format 4; `None` from older files
    /// and when continuing under changed settings, which keep this simulation's speed).
    speed: Option<f64>,
    /// The rigid clumps (format 5), placed.
    clumps: Option<super::clumps::Clumps>,
}

/// Where [`Simulation::restore_state_from`] reads a checkpoint: a file, or bytes from
/// [`Simulation::checkpoint_bytes`]. Made by `From` from a path (`&Path`, `&PathBuf`,
/// `&str`, `&String`) or a byte slice (`&[u8]`, `&Vec<u8>`).
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum CheckpointSource<'a> {
    /// A checkpoint file.
    Path(&'a std::path::Path),
    /// Checkpoint bytes.
    Bytes(&'a [u8]),
}

impl<'a> From<&'a std::path::Path> for CheckpointSource<'a> {
    fn from(p: &'a std::path::Path) -> Self {
        CheckpointSource::Path(p)
    }
}
impl<'a> From<&'a std::path::PathBuf> for CheckpointSource<'a> {
    fn from(p: &'a std::path::PathBuf) -> Self {
        CheckpointSource::Path(p)
    }
}
impl<'a> From<&'a str> for CheckpointSource<'a> {
    fn from(p: &'a str) -> Self {
        CheckpointSource::Path(std::path::Path::new(p))
    }
}
impl<'a> From<&'a String> for CheckpointSource<'a> {
    fn from(p: &'a String) -> Self {
        CheckpointSource::Path(std::path::Path::new(p))
    }
}
impl<'a> From<&'a [u8]> for CheckpointSource<'a> {
    fn from(b: &'a [u8]) -> Self {
        CheckpointSource::Bytes(b)
    }
}
impl<'a> From<&'a Vec<u8>> for CheckpointSource<'a> {
    fn from(b: &'a Vec<u8>) -> Self {
        CheckpointSource::Bytes(b)
    }
}

#[cfg(test)]
mod tests;
