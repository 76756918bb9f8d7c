//! The simulation loop, its builder, observers and restart.
//!
//! [`SimulationBuilder`] composes a geometry, a contact law and an integrator, validates
//! every setting, and returns a [`Simulation`] that other crates drive step by step.
//! Composition is generic: `Simulation<L, G, I>` is monomorphised for the law, geometry
//! and integrator it holds, so the hot loop contains only what the scene needs. Observers
//! are the one coarse-grained `dyn` hook.
//!
//! | file | contents |
//! |---|---|
//! | `simulation/mod.rs` | [`Simulation`]: the step loop, accessors |
//! | `simulation/builder.rs` | [`SimulationBuilder`]: settings and their validation |
//! | `simulation/observer.rs` | [`Observer`], [`Frame`], [`ObserverId`] |
//! | `simulation/restart.rs` | checkpoints, restore, [`Simulation::state_hash`] |
//! | `simulation/limits.rs` | bounds on spins, stored forces, image counts and counters |
//! | `simulation/memory.rs` | the memory a scene needs, estimated before the build allocates |
//! | `simulation/overlaps.rs` | the initial overlap check, through a sorted cell list |
//! | `simulation/dynamic.rs` | [`AnySimulation`]: any simulation behind a trait object |
//!
//! The forces and the fused integrator update are the crate-internal `engine` module.

mod builder;
mod clumps;
mod contacts;
mod dynamic;
mod fingerprint;
pub(crate) mod limits;
mod memory;
mod observer;
mod overlaps;
mod progress;
mod restart;
mod restore_checks;

use std::any::Any;
use std::time::Instant;

pub use builder::{MAX_AXIAL_STEP_FRACTION, MAX_RIM_STEP_FRACTION, SimulationBuilder};
pub use dynamic::AnySimulation;
pub use limits::{MAX_BUILDS, MAX_IMAGE_COUNT, MAX_SPIN_STEP_ANGLE, MAX_SPIN_SURFACE_SPEED, MAX_STEP_SPEED_CHANGE};
pub(crate) use observer::output_failed;
pub use observer::{Frame, Observer, ObserverId, OutputFailure};
pub use progress::Progress;
pub use restart::CheckpointSource;

use crate::contact::{ContactLaw, LinearSpringDashpot};
pub use crate::engine::StageTimes;
use crate::engine::{Clock, Engine, ForceModel, Forces, Prepared};
use crate::error::{Error, Result, check_finite};
use crate::geometry::{FreeSpace, Geometry};
use crate::integrator::{AdamsBashforth3, Integrator};
use crate::math::Vec3;
use crate::neighbour::{ContactState, NeighbourList};
use crate::particles::Particles;

/// Most threads a simulation may ask for (far past any core count; a pool of tens of
/// thousands of threads takes minutes to start).
const MAX_THREADS: usize = 1024;

/// Largest step count a simulation may reach (2^53): up to it, the step count is exact as
/// an `f64` and the time `step · dt` is computed without loss; [`Simulation::run_for`] and a
/// restore refuse more.
pub const MAX_STEPS: u64 = 1 << 53;

/// The whole steps of `dt` (s) in a duration of `seconds` (s), rounded to the nearest, as
/// [`Simulation::run_for`] takes them: for code that advances in chunks (a progress bar,
/// output every so often) and must know the total first.
///
/// A negative, NaN or infinite duration, one of more than [`MAX_STEPS`] steps (a float
/// cast would saturate to `u64::MAX` steps: a loop that never ends) or a `dt` that is not
/// finite and > 0 is refused.
///
/// ```
/// use drumdem::simulation::steps_in;
/// assert_eq!(steps_in(0.5, 1e-5).unwrap(), 50_000);
/// assert!(steps_in(1e300, 1e-5).is_err());
/// assert!(steps_in(-1.0, 1e-5).is_err());
/// ```
pub fn steps_in(seconds: f64, dt: f64) -> Result<u64> {
    steps_named("duration (s)", seconds, dt)
}

/// [`steps_in`] with the name the error gives the duration (`run_for`, `settle` and the MPI
/// domain's `run_for` name theirs).
pub(crate) fn steps_named(name: &'static str, seconds: f64, dt: f64) -> Result<u64> {
    crate::error::check_positive("time step (s)", dt)?;
    check_finite(name, seconds)?;
    let n = (seconds / dt).round();
    if seconds < 0.0 || !(0.0..=MAX_STEPS as f64).contains(&n) {
        return Err(Error::OutOfLimit {
            name,
            value: seconds,
            range: format!("[0, {:.3e}] s (at most 2^53 steps of dt = {} s)", MAX_STEPS as f64 * dt, dt),
        });
    }
    Ok(n as u64)
}

/// Gravity of Table 1: 9.81 m/s² along −y, perpendicular to the drum axis.
pub const TABLE1_GRAVITY: Vec3 = Vec3::new(0.0, -9.81, 0.0);

/// One active contact, as reported by [`Simulation::contacts`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ContactInfo {
    /// Stable id of the first particle.
    pub id_i: u32,
    /// Stable id of the second particle.
    pub id_j: u32,
    /// Overlap, m.
    pub overlap: f64,
}

/// A running simulation: particles, forces, integrator, clock and observers.
///
/// Build one with [`SimulationBuilder`]. Other crates drive it with [`Simulation::step`],
/// [`Simulation::run_steps`] or [`Simulation::run_for`], and read the state through
/// [`Simulation::particles`].
pub struct Simulation<L: ContactLaw = LinearSpringDashpot, G: Geometry = FreeSpace, I: Integrator = AdamsBashforth3> {
    pub(crate) particles: Particles,
    /// The parameters of the force pass (geometry, laws, gravity, guard).
    pub(crate) model: ForceModel<L, G>,
    /// The pair list and the contact histories aligned with it.
    pub(crate) contacts: ContactState<L::History>,
    /// Scratch space of the force pass only (see [`Engine`]).
    pub(crate) engine: Engine<L>,
    pub(crate) integrator: I,
    /// The time step, s.
    pub(crate) dt: f64,
    pub(crate) time: f64,
    pub(crate) step: u64,
    /// The particles this process owns and moves, `[lo, hi)`; `None`: all of them (set only
    /// by the `mpi` domain, whose other particles are ghosts).
    pub(crate) owned: Option<(usize, usize)>,
    /// Rotation angle of the shell, rad (integrated, so speed changes keep it continuous).
    pub(crate) phase: f64,
    /// The container's angular velocity as built, rad/s: the scene's, in the checkpoint
    /// fingerprint. A change through [`Self::set_drum_speed`] since is state (saved with the
    /// checkpoint), so a staged run restores plainly.
    pub(crate) built_speed: f64,
    /// The last force pass's contacts and forces, while recorded ([`Self::record_contacts`]).
    pub(crate) recorded: Option<crate::engine::ContactRecord>,
    pool: std::sync::Arc<rayon::ThreadPool>,
    pub(crate) observers: Vec<Option<(u64, Box<dyn Observer>)>>,
    /// The builder's time-step rule, checked again when a restore brings other particles.
    pub(crate) dt_rule: Option<builder::TimeStepRule>,
    /// The rigid clumps whose member spheres `particles` are; `None` for spheres.
    pub(crate) clumps: Option<clumps::Clumps>,
}

impl<L: ContactLaw, G: Geometry, I: Integrator> std::fmt::Debug for Simulation<L, G, I> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("particles", &self.particles.len())
            .field("geometry", &self.model.geometry)
            .field("law", &self.model.law)
            .field("integrator", &self.integrator.name())
            .field("time", &self.time)
            .field("step", &self.step)
            .finish()
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// Advances the simulation by one time step.
    ///
    /// On error the error names the particle and the step. A non-finite state stops the step
    /// where it was detected. An excessive overlap is found while the forces are evaluated;
    /// with the integrators of this crate (which update each particle as soon as its forces
    /// are final) the step is then completed before the error is returned, so the state and
    /// [`Self::steps`] are those after the step named in the error. Observers are not called
    /// for a step that ends with an error.
    pub fn step(&mut self) -> Result<()> {
        self.run_steps(1)
    }

    /// Advances by `n` steps (inside one entry into the thread pool, so prefer this to
    /// calling [`Self::step`] in a loop).
    pub fn run_steps(&mut self, n: u64) -> Result<()> {
        self.run_steps_with(n, |_, r| r.unwrap_or(Ok(())))
    }

    /// [`Self::run_steps`] with `hook` called before each step (with `None`) and after it
    /// (with the step's result), inside the thread pool (on the team's calling thread), for
    /// the `mpi` domain's exchanges. A step's error is what the hook returns after it.
    pub(crate) fn run_steps_with(
        &mut self,
        n: u64,
        mut hook: impl FnMut(&mut Self, Option<Result<()>>) -> Result<()> + Send,
    ) -> Result<()> {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            if n > 1 && crate::engine::raw::team::Team::worthwhile() {
                self.engine.team = Some(crate::engine::raw::team::Team::start());
                self.engine.replan(&self.contacts.neighbours, self.particles.len());
            }
            // The team ends (its threads return to the pool) however the steps end, a panic
            // (in an observer, a user's law or integrator) included.
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                (0..n).try_for_each(|_| {
                    hook(self, None)?;
                    let r = self.step_in_pool();
                    hook(self, Some(r))
                })
            }));
            if self.engine.team.take().is_some() {
                self.engine.replan(&self.contacts.neighbours, self.particles.len());
            }
            r.unwrap_or_else(|payload| std::panic::resume_unwind(payload))
        })
    }

    fn step_in_pool(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let force_time = self.engine.times.total();
        let out = self.step_unmeasured();
        let elapsed = t0.elapsed().as_secs_f64();
        self.engine.times.other += elapsed - (self.engine.times.total() - force_time);
        out
    }

    fn step_unmeasured(&mut self) -> Result<()> {
        self.engine.completed_on_error = false;
        let dt = self.dt;
        let clock = Clock { step: self.step, time: self.time, angle: self.phase };
        let mut forces = Forces {
            engine: &mut self.engine,
            model: &self.model,
            contacts: &mut self.contacts,
            clock,
            owned: self.owned,
            record: self.recorded.as_mut(),
        };
        if let Prepared::Sort(order) = forces.prepare::<I>(&mut self.particles)? {
            // Every per-particle array follows the sort, then the list is rebuilt for it.
            let t0 = Instant::now();
            self.particles.permute(&order);
            match self.clumps.as_mut() {
                // The integrator moves the clumps' bodies, which keep their order.
                Some(c) => c.rigid.permute(&order, &self.particles),
                None => self.integrator.permute(&order),
            }
            forces.contacts.permute(&order);
            forces.engine.times.rebuild += t0.elapsed().as_secs_f64();
            forces.rebuild(&self.particles, Some(&order))?;
        }
        let stepped = match self.clumps.as_mut() {
            Some(c) => c.step(forces, &mut self.particles, &mut self.integrator, dt),
            None => self.integrator.step(&mut self.particles, &mut forces, dt).and_then(|()| {
                if I::CHECKS_FINITE { Ok(()) } else { crate::integrator::first_non_finite(&self.particles) }
            }),
        };
        if let Err(Error::NonFiniteState { id, what, .. }) = stepped {
            return Err(Error::NonFiniteState { id, what, step: self.step + 1 });
        }
        if stepped.is_err() && !std::mem::take(&mut self.engine.completed_on_error) {
            return stepped;
        }
        // Also after an overlap found by a fused force-and-update pass: the step is complete.
        self.advance_clock();
        stepped?;
        self.notify()
    }

    /// The clock after a step: the step count, t = step · dt, the shell's angle += Ω dt (also
    /// for the steps the GPU backend takes).
    pub(crate) fn advance_clock(&mut self) {
        self.step += 1;
        self.time = self.step as f64 * self.dt;
        self.phase += self.model.geometry.angular_velocity() * self.dt;
    }

    /// Advances by `seconds` of simulated time (s, finite and ≥ 0; rounded to whole steps).
    ///
    /// A negative, NaN or infinite duration, or one of more than [`MAX_STEPS`] steps, is
    /// refused before any step is taken.
    pub fn run_for(&mut self, seconds: f64) -> Result<()> {
        let n = self.steps_in("run duration (s)", seconds)?;
        self.run_steps(n)
    }

    fn steps_in(&self, name: &'static str, seconds: f64) -> Result<u64> {
        steps_named(name, seconds, self.dt)
    }

    /// Runs until the bed has settled: until the kinetic energy per unit mass (translational
    /// plus rotational, J/kg, the mean of ½v² for a bed without spin) falls to
    /// `energy_per_mass` or below, checked every 5 ms of simulated time (first after 5 ms,
    /// so a fill that starts at rest is seen falling), or until
    /// `max_seconds` have passed. Returns how long it took; a bed still moving after
    /// `max_seconds` is reported with `settled: false`, not as an error. For a poured fill
    /// ([`crate::Fill::poured`]) in a still drum: a turning drum's bed never settles.
    ///
    /// `energy_per_mass` must be finite and > 0 (1e-5 J/kg is an rms speed of 4.5 mm/s);
    /// `max_seconds` as for [`Self::run_for`].
    pub fn settle(&mut self, max_seconds: f64, energy_per_mass: f64) -> Result<Settling> {
        crate::error::check_positive("settled kinetic energy per unit mass (J/kg)", energy_per_mass)?;
        check_finite("settling time limit (s)", max_seconds)?;
        if max_seconds < 0.0 {
            return Err(Error::OutOfRange { name: "settling time limit (s)", value: max_seconds, range: "[0, inf)" });
        }
        // As `run_for`: a limit beyond 2^53 steps saturated to u64::MAX steps (a turning
        // drum never settles, so it never returned).
        let total = self.steps_in("settling time limit (s)", max_seconds)?;
        let start = self.time;
        let mass: f64 = self.grains().masses().iter().sum();
        let chunk = ((0.005 / self.dt).round() as u64).max(1);
        let mut taken = 0u64;
        loop {
            let n = chunk.min(total - taken);
            self.run_steps(n)?;
            taken += n;
            let e = self.kinetic_energy() / mass;
            if e <= energy_per_mass || taken >= total {
                return Ok(Settling { time: self.time - start, settled: e <= energy_per_mass, energy_per_mass: e });
            }
        }
    }

    /// Calls the observers due at this step; the first failure one of them reports
    /// ([`Observer::take_failure`]) is returned once all of them have been called.
    pub(crate) fn notify(&mut self) -> Result<()> {
        if self.observers.is_empty() {
            return Ok(());
        }
        let frame = Frame {
            step: self.step,
            time: self.time,
            dt: self.dt,
            phase: self.phase,
            particles: &self.particles,
            grains: self.clumps.as_ref().map_or(&self.particles, |c| &c.bodies),
            orientations: self.clumps.as_ref().map(|c| c.rigid.orientations.as_slice()),
            contacts: self.recorded.as_ref(),
        };
        let mut failure = None;
        for (interval, obs) in self.observers.iter_mut().flatten() {
            if self.step.is_multiple_of(*interval) {
                obs.observe(&frame);
                if let Some(e) = obs.take_failure() {
                    failure.get_or_insert(e);
                }
            }
        }
        failure.map_or(Ok(()), Err)
    }

    /// Attaches an observer called every `interval` steps (≥ 1). It is called once right
    /// away with the current state.
    ///
    /// An interval of 0 is refused ([`Error::OutOfRange`]) and the observer is dropped
    /// without being called. A failure the first call reports ([`Observer::take_failure`],
    /// an output folder that cannot be written) is returned; the observer stays attached.
    pub fn attach(&mut self, interval: u64, observer: impl Observer) -> Result<ObserverId> {
        if interval == 0 {
            return Err(Error::OutOfRange { name: "observer interval (steps)", value: 0.0, range: "[1, 2^64)" });
        }
        let mut boxed: Box<dyn Observer> = Box::new(observer);
        let frame = Frame {
            step: self.step,
            time: self.time,
            dt: self.dt,
            phase: self.phase,
            particles: &self.particles,
            grains: self.clumps.as_ref().map_or(&self.particles, |c| &c.bodies),
            orientations: self.clumps.as_ref().map(|c| c.rigid.orientations.as_slice()),
            contacts: self.recorded.as_ref(),
        };
        boxed.observe(&frame);
        let failure = boxed.take_failure();
        self.observers.push(Some((interval, boxed)));
        match failure {
            Some(e) => Err(e),
            None => Ok(ObserverId(self.observers.len() - 1)),
        }
    }

    /// A copy of this simulation's state and settings on the same thread pool, without its
    /// observers.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn twin(&self) -> Result<Self> {
        Ok(Simulation {
            particles: self.particles.clone(),
            model: self.model.clone(),
            contacts: self.contacts.clone(),
            engine: Engine::default(),
            integrator: self.integrator.clone(),
            dt: self.dt,
            time: self.time,
            step: self.step,
            owned: self.owned,
            phase: self.phase,
            built_speed: self.built_speed,
            recorded: None,
            pool: std::sync::Arc::clone(&self.pool),
            observers: Vec::new(),
            dt_rule: self.dt_rule,
            clumps: self.clumps.clone(),
        })
    }

    /// Wraps positions into the periodic cell and returns the largest squared displacement
    /// since the last neighbour build (the `mpi` domain's rebuild test).
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn wrap_and_displacement(&mut self) -> f64 {
        crate::engine::wrap_and_displacement(&self.model.geometry, &self.contacts.neighbours, &mut self.particles)
    }

    /// Rebuilds the pair list now (`previous`: the order the particles were just permuted
    /// by, for the histories to follow) and re-plans the blocks.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn rebuild_list(&mut self, previous: Option<&[u32]>) -> Result<()> {
        let clock = Clock { step: self.step, time: self.time, angle: self.phase };
        let mut forces = Forces {
            engine: &mut self.engine,
            model: &self.model,
            contacts: &mut self.contacts,
            clock,
            owned: self.owned,
            record: None,
        };
        forces.rebuild(&self.particles, previous)
    }

    /// Re-plans the force blocks on the simulation's pool (after its particles changed).
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn replan(&mut self) {
        let pool = std::sync::Arc::clone(&self.pool);
        let n = self.particles.len();
        pool.install(|| self.engine.replan(&self.contacts.neighbours, n));
    }

    /// The attached observer `id`, if it is of type `T`.
    pub fn observer<T: Observer>(&self, id: ObserverId) -> Option<&T> {
        let (_, o) = self.observers.get(id.0)?.as_ref()?;
        let any: &dyn Any = o.as_ref();
        any.downcast_ref::<T>()
    }

    /// Detaches observer `id` and gives it back.
    pub fn detach(&mut self, id: ObserverId) -> Option<Box<dyn Observer>> {
        self.observers.get_mut(id.0)?.take().map(|(_, o)| o)
    }

    /// Wall-clock time spent in each stage of the step so far.
    pub fn stage_times(&self) -> StageTimes {
        self.engine.times
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Rotation angle of the drum shell since the start, rad.
    pub fn phase(&self) -> f64 {
        self.phase
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The geometry.
    pub fn geometry(&self) -> &G {
        &self.model.geometry
    }
    /// The particle–particle law.
    pub fn law(&self) -> &L {
        &self.model.law
    }
    /// The particle–wall law.
    pub fn wall_law(&self) -> &L {
        &self.model.wall_law
    }
    /// The integrator.
    pub fn integrator(&self) -> &I {
        &self.integrator
    }
    /// Gravity, m/s².
    pub fn gravity(&self) -> Vec3 {
        self.model.gravity
    }
    /// The neighbour list (pairs, rebuild count).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.contacts.neighbours
    }
    /// Number of rayon threads the simulation runs on.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    /// Contact history of each pair in the neighbour list, in list order.
    pub fn pair_history(&self) -> &[L::History] {
        &self.contacts.pair_history
    }
    /// Wall-contact histories: [`Self::wall_slots`] per particle, particle by particle (slot
    /// `s` of the particle at index `i` is element `i * wall_slots + s`), one slot per
    /// frictional wall of the geometry in [`Geometry::walls`] order, walls of one history
    /// group ([`crate::geometry::Wall::in_history_group`]) sharing the slot of its first.
    pub fn wall_history(&self) -> &[L::History] {
        &self.contacts.wall_history
    }
    /// Wall-history slots per particle: the geometry's frictional walls outside a history
    /// group, plus its groups (at least one).
    pub fn wall_slots(&self) -> usize {
        self.contacts.wall_slots
    }

    /// Particle–particle pairs that overlap in the current state.
    pub fn contacts(&self) -> Vec<ContactInfo> {
        let p = &self.particles;
        self.contacts
            .neighbours
            .pairs()
            .filter_map(|(i, j)| {
                let (i, j) = (i as usize, j as usize);
                let d = self.model.geometry.min_image(p.positions[i] - p.positions[j]);
                let overlap = p.radii[i] + p.radii[j] - d.norm();
                (overlap > 0.0).then(|| ContactInfo { id_i: p.ids[i], id_j: p.ids[j], overlap })
            })
            .collect()
    }

    /// Approximate heap memory of the particle state, neighbour list, contact history and
    /// integrator history, bytes.
    pub fn memory_bytes(&self) -> usize {
        let p = &self.particles;
        // ids, 8 vectors (the 5 columns and 3 of the engine), 3 scalars, images, the sort key,
        // and the species (u16).
        let per_particle = 4 + 8 * 24 + 3 * 8 + 4 + 4 + 2;
        p.len() * per_particle
            + self.contacts.memory_bytes()
            + self.engine.memory_bytes()
            + self.integrator.memory_bytes()
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// Changes the container's angular velocity (rad/s) from the next step on, for staged
    /// runs (settle at rest, then rotate), through [`Geometry::set_angular_velocity`]: any
    /// geometry that turns supports it; one that does not refuses. The shell angle stays
    /// continuous (it is integrated step by step). A speed whose rim moves more than
    /// [`MAX_RIM_STEP_FRACTION`] × the smallest diameter per step is refused, as at
    /// build (unless the simulation was built with `allow_large_dt`).
    ///
    /// The speed is state, not scene: a checkpoint saved after the change stores it, and
    /// [`Self::restore_checkpoint`] into a simulation built as this one was (at its first
    /// speed) continues at the saved speed.
    pub fn set_drum_speed(&mut self, omega: f64) -> Result<()> {
        check_finite("drum angular velocity", omega)?;
        if self.dt_rule.is_some() {
            builder::check_rim_speed(&self.model.geometry, omega, self.dt(), &self.particles().radii)?;
        }
        self.model.geometry.set_angular_velocity(omega)
    }
}

/// How a bed settled ([`Simulation::settle`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Settling {
    /// Simulated time it took, s (the time limit when not settled).
    pub time: f64,
    /// Whether the kinetic energy per unit mass fell to the threshold.
    pub settled: bool,
    /// The kinetic energy per unit mass at the end, J/kg.
    pub energy_per_mass: f64,
}
