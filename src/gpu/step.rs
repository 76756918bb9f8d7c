//! Steps of a drum on the device: AB3 at full order between two builds of the pair list,
//! in submissions of [`BATCH`] steps; the CPU takes the steps the device does not (AB3's
//! first two, each step that rebuilds the list, a step that trips the overlap guard or goes
//! non-finite, replayed so that the CPU names the culprit), so a run is the CPU's bit for
//! bit where the driver does not fuse multiply–add.

use super::GpuDevice;
use super::buffers;
use super::drum::{DeviceDrum, vec3s};
use super::law::GpuLaw;
use crate::error::Result;
use crate::geometry::{Drum, Ends};
use crate::integrator::AdamsBashforth3;
use crate::math::Vec3;
use crate::simulation::Simulation;

/// Steps per submission. After a step that finds a new list due, the rest of the submission's
/// dispatches return at once.
const BATCH: u64 = 32;

/// Which processor took the steps of a [`GpuDevice::run_steps`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct GpuRun {
    /// Steps the device took and kept.
    pub device_steps: u64,
    /// Steps the CPU took: AB3's first two, the rebuilds.
    pub cpu_steps: u64,
    /// Steps the CPU took again after the device found a contact past the overlap guard or a
    /// non-finite state (the device's results dropped).
    pub replayed_steps: u64,
    /// The most device memory the run's buffers held at once, bytes (a new list is a new
    /// upload).
    pub device_bytes: u64,
}

/// Submissions the CPU replayed, for the tests (an error drops the [`GpuRun`]).
#[cfg(test)]
pub(super) static REPLAYS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Where a submission stopped.
struct Control {
    rebuild_due: bool,
    trouble: bool,
    done: u64,
    newer: u8,
}

impl GpuDevice {
    /// Advances `sim` by `n` steps, on the device where it can (the CPU takes AB3's first two
    /// steps, each step that rebuilds the pair list, and replays a submission that tripped the
    /// overlap guard or went non-finite): the same state, bit for bit, as `sim.run_steps(n)`
    /// on a driver that does not fuse multiply–add (lavapipe; the unit tests in
    /// `src/gpu/tests.rs` compare state hashes). Between
    /// two builds of the pair list the state stays on the device; it is downloaded into `sim`
    /// for each rebuild, each step an observer is due (the observers then run as on the CPU)
    /// and at the end. Returns which processor took how many steps. On an error (that of the
    /// CPU's step, see below) `sim` stands where the CPU's run would.
    ///
    /// ```no_run
    /// use drumdem::prelude::*;
    /// use drumdem::gpu::GpuDevice;
    ///
    /// let mut sim = SimulationBuilder::new()
    ///     .geometry(Drum::periodic(0.03, 0.03, rpm(10.0)))
    ///     .fill(Fill::lattice(500))
    ///     .build()?;
    /// let gpu = GpuDevice::new()?;
    /// let run = gpu.run_steps(&mut sim, 10_000)?;
    /// println!("{} steps on the device, {} on the CPU", run.device_steps, run.cpu_steps);
    /// println!("t = {} s, state {:016x}", sim.time(), sim.state_hash());
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    ///
    /// # Errors
    /// The CPU step's errors ([`Error::ExcessiveOverlap`](crate::Error::ExcessiveOverlap),
    /// [`Error::NonFiniteState`](crate::Error::NonFiniteState), …, as `run_steps` gives them);
    /// [`Error::Gpu`](crate::Error::Gpu) for a device failure, or for clumps (spheres
    /// only on the device so far).
    pub fn run_steps<L: GpuLaw, E: Ends>(
        &self,
        sim: &mut Simulation<L, Drum<E>, AdamsBashforth3>,
        n: u64,
    ) -> Result<GpuRun> {
        if sim.clumps.is_some() {
            return Err(self.error("clumps do not run on the device yet: spheres only"));
        }
        if sim.owned.is_some() {
            return Err(self.error("a domain of the mpi feature does not run on the device"));
        }
        let mut left = n;
        let mut run = GpuRun::default();
        while left > 0 {
            if !self.device_may_step(sim) {
                sim.step()?;
                left -= 1;
                run.cpu_steps += 1;
                continue;
            }
            let ring = (sim.integrator.history.as_slice(), sim.integrator.newer);
            let d = self.upload_drum(sim, Some(ring))?;
            run.device_bytes = run.device_bytes.max(d.bytes);
            let mut done = 0;
            let outcome = loop {
                let batch = (left - done).min(BATCH).min(self.steps_to_observer(sim, done));
                let c = self.submit_steps(&d, batch)?;
                done += c.done;
                if c.trouble {
                    break None;
                }
                if c.rebuild_due || done == left || observer_due(sim, done) {
                    break Some(c.newer);
                }
            };
            match outcome.map(|newer| self.download(&d, sim, done, newer)).transpose()? {
                Some(true) => {
                    left -= done;
                    run.device_steps += done;
                    sim.notify()?;
                }
                // Trouble (or a state the download found not finite): the CPU takes the
                // same steps from the uploaded state, reporting what it finds.
                _ => {
                    let again = (done + 1).min(left);
                    run.replayed_steps += again;
                    #[cfg(test)]
                    REPLAYS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    sim.run_steps(again)?;
                    left -= again;
                }
            }
        }
        Ok(run)
    }

    /// Whether the device may take `sim`'s next step: AB3 at full order, a list built and not
    /// due for a rebuild (the CPU's own test on the same displacement).
    fn device_may_step<L: GpuLaw, E: Ends>(&self, sim: &mut Simulation<L, Drum<E>, AdamsBashforth3>) -> bool {
        if sim.integrator.level < 2 || sim.contacts.stale_list || sim.contacts.neighbours.reference().is_none() {
            return false;
        }
        if sim.integrator.history.len() != sim.particles.len() {
            return false;
        }
        let disp2 =
            crate::engine::wrap_and_displacement(&sim.model.geometry, &sim.contacts.neighbours, &mut sim.particles);
        !sim.contacts.neighbours.needs_rebuild(disp2)
    }

    /// Steps until an observer of `sim` is due, counting from `done` steps past its clock
    /// (u64::MAX without observers).
    fn steps_to_observer<L: GpuLaw, E: Ends>(&self, sim: &Simulation<L, Drum<E>, AdamsBashforth3>, done: u64) -> u64 {
        let now = sim.step + done;
        // An observer due right now was called when the clock reached this step: the next
        // is a whole interval away.
        sim.observers.iter().flatten().map(|(k, _)| k - now % k).min().unwrap_or(u64::MAX)
    }

    /// Submits `steps` steps and reads the control word back.
    fn submit_steps(&self, d: &DeviceDrum, steps: u64) -> Result<Control> {
        let scopes = self.scopes();
        self.queue.write_buffer(&d.control, 0, &buffers::u32_bytes(&[0, 0, 0]));
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("steps") });
        for _ in 0..steps {
            self.record(&mut encoder, &self.drum.pairs, &d.group, d.m);
            self.record(&mut encoder, &self.drum.gather_update, &d.group, d.n);
            self.record(&mut encoder, &self.drum.finish, &d.group, 1);
        }
        let out = self.finish(encoder, &[(&d.control, 16)], scopes)?;
        let c = buffers::u32s(&out[0]);
        Ok(Control { rebuild_due: c[0] != 0, trouble: c[1] != 0, done: u64::from(c[2]), newer: c[3] as u8 })
    }

    /// Downloads the state after `done` device steps into `sim` and advances its clock;
    /// `false` (and `sim` untouched) when the state is not finite.
    fn download<L: GpuLaw, E: Ends>(
        &self,
        d: &DeviceDrum,
        sim: &mut Simulation<L, Drum<E>, AdamsBashforth3>,
        done: u64,
        newer: u8,
    ) -> Result<bool> {
        let (n, m) = (d.n, d.m);
        let scopes = self.scopes();
        let encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("download") });
        let out = self.finish(
            encoder,
            &[
                (&d.particles, 88 * n),
                (&d.totals, 48 * n),
                (&d.pair_springs, 24 * m),
                (&d.wall_springs, 24 * n),
                (&d.history, 144 * n),
                (&d.images, 4 * n),
            ],
            scopes,
        )?;
        let state = buffers::f64s(&out[0]);
        if state.iter().any(|x| !x.is_finite()) {
            return Ok(false);
        }
        let p = &mut sim.particles;
        p.positions = vec3s(&state, 11, 0);
        p.velocities = vec3s(&state, 11, 3);
        p.angular_velocities = vec3s(&state, 11, 6);
        let totals = buffers::f64s(&out[1]);
        p.forces = vec3s(&totals, 6, 0);
        p.torques = vec3s(&totals, 6, 3);
        p.images = out[5].chunks_exact(4).map(|b| i32::from_le_bytes(b.try_into().expect("4 bytes"))).collect();
        let springs = vec3s(&buffers::f64s(&out[2]), 3, 0);
        for (h, s) in sim.contacts.pair_history.iter_mut().zip(springs) {
            *h = L::with_spring(s);
        }
        let (shell, slots) = d.shell;
        for (i, s) in vec3s(&buffers::f64s(&out[3]), 3, 0).into_iter().enumerate() {
            sim.contacts.wall_history[i * slots + shell] = L::with_spring(s);
        }
        let ring = buffers::f64s(&out[4]);
        for (h, values) in sim.integrator.history.iter_mut().zip(ring.chunks_exact(18)) {
            *h = std::array::from_fn(|k| Vec3::new(values[3 * k], values[3 * k + 1], values[3 * k + 2]));
        }
        sim.integrator.newer = newer;
        sim.engine.forget_touching();
        for _ in 0..done {
            sim.advance_clock();
        }
        Ok(true)
    }
}

/// Whether an observer of `sim` is due `done` steps past its clock.
fn observer_due<L: GpuLaw, E: Ends>(sim: &Simulation<L, Drum<E>, AdamsBashforth3>, done: u64) -> bool {
    let now = sim.step + done;
    sim.observers.iter().flatten().any(|(k, _)| now.is_multiple_of(*k))
}
