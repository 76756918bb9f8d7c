//! The builder, the simulation loop, and observers.
//!
//! [`SimulationBuilder`] composes a geometry, a contact law and an integrator, validates
//! every setting, and returns a [`Simulation`] that other crates drive step by step.
//! Composition is generic: `Simulation<L, G, I>` is monomorphised for the law, geometry
//! and integrator it holds, so the hot loop contains only what the scene needs. Observers
//! are the one coarse-grained `dyn` hook.

use std::any::Any;
use std::time::Instant;

use rayon::prelude::*;

use crate::contact::{ContactLaw, LinearSpringDashpot, pair_kernel, wall_kernel};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::geometry::{FreeSpace, Geometry, WallKind};
use crate::integrator::{AdamsBashforth3, ForceField, Integrator};
use crate::math::{Vec3, is_finite, vec3};
use crate::neighbour::NeighbourList;
use crate::particles::{Fill, ParticleInit, Particles, SizeDistribution, lattice_fill};

/// Gravity of Table 1: 9.81 m/s² along −y, perpendicular to the drum axis.
pub const TABLE1_GRAVITY: Vec3 = Vec3::new(0.0, -9.81, 0.0);

/// What an observer sees: the state after a step.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Steps taken so far.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Rotation angle of the drum shell, rad.
    pub phase: f64,
    /// The particles.
    pub particles: &'a Particles,
}

/// A hook called every `interval` steps with the current [`Frame`].
///
/// Any `FnMut(&Frame) + Send + 'static` closure is an observer.
pub trait Observer: Any + Send {
    /// Called after every `interval`-th step (and once at attach time, with the state then).
    fn observe(&mut self, frame: &Frame<'_>);
}

impl<F: FnMut(&Frame<'_>) + Send + 'static> Observer for F {
    fn observe(&mut self, frame: &Frame<'_>) {
        self(frame)
    }
}

/// Handle to an attached observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ObserverId(usize);

/// Result of one pair's force evaluation, kept aligned with the pair list.
#[derive(Debug, Clone, Copy, Default)]
struct PairResult {
    force: Vec3,
    torque_i: Vec3,
    torque_j: Vec3,
}

/// Worst overlap seen in one force evaluation: (δ / r, particle index, other).
#[derive(Debug, Clone, Copy)]
struct Worst {
    ratio: f64,
    i: usize,
    other: Other,
    overlap: f64,
    radius: f64,
}

#[derive(Debug, Clone, Copy)]
enum Other {
    None,
    Particle(usize),
    Wall(WallKind),
}

impl Worst {
    const NONE: Worst = Worst { ratio: 0.0, i: usize::MAX, other: Other::None, overlap: 0.0, radius: 0.0 };
    /// Deterministic maximum: larger ratio wins, ties go to the lower index.
    fn max(a: Worst, b: Worst) -> Worst {
        if b.ratio > a.ratio || (b.ratio == a.ratio && b.i < a.i) { b } else { a }
    }
}

/// Wall-clock time spent in each stage of the step since the simulation was built, s.
///
/// Measured with `std::time::Instant` around each stage (a few calls per step, negligible).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// Periodic wrap and the displacement check of the rebuild criterion.
    pub wrap: f64,
    /// Neighbour-list rebuilds, history carried over.
    pub rebuild: f64,
    /// Pair contact forces.
    pub pairs: f64,
    /// Per-particle gather of pair forces, wall contacts and gravity.
    pub gather: f64,
    /// Everything else in the step: the integrator's updates, the finite-state check,
    /// observers.
    pub other: f64,
}

impl StageTimes {
    /// Sum of all stages, s.
    pub fn total(&self) -> f64 {
        self.wrap + self.rebuild + self.pairs + self.gather + self.other
    }
}

/// Minimum items per parallel work item in the force loops.
const MIN_LEN: usize = 256;

/// Everything that evaluates forces: geometry, laws, neighbour list, contact history.
#[derive(Debug)]
struct Engine<L: ContactLaw, G: Geometry> {
    geometry: G,
    law: L,
    wall_law: L,
    gravity: Vec3,
    dt: f64,
    max_overlap_fraction: f64,
    neighbours: NeighbourList,
    pair_history: Vec<L::History>,
    wall_history: Vec<L::History>,
    results: Vec<PairResult>,
    unwrapped: Vec<Vec3>,
    step: u64,
    time: f64,
    times: StageTimes,
}

impl<L: ContactLaw, G: Geometry> Engine<L, G> {
    /// Wraps positions into the periodic cell and returns the largest squared displacement
    /// since the last neighbour build.
    fn wrap_and_displacement(&mut self, p: &mut Particles) -> f64 {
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

    fn rebuild(&mut self, p: &Particles) {
        self.unwrapped.clear();
        self.unwrapped.extend((0..p.len()).map(|i| p.unwrapped_position(i)));
        self.neighbours.rebuild(&self.geometry, &p.positions, &self.unwrapped, &p.radii, &mut self.pair_history);
        self.results.resize(self.neighbours.len(), PairResult::default());
    }

    fn pair_forces(&mut self, p: &Particles) -> Worst {
        let (geometry, law, dt) = (&self.geometry, &self.law, self.dt);
        let (first, second) = (self.neighbours.first(), self.neighbours.second());
        self.results
            .par_iter_mut()
            .zip(self.pair_history.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .map(|(k, (res, hist))| {
                let i = first[k] as usize;
                let j = second[k] as usize;
                let d = geometry.min_image(p.positions[i] - p.positions[j]);
                let (mi, mj) = (p.masses[i], p.masses[j]);
                let (ri, rj) = (p.radii[i], p.radii[j]);
                match pair_kernel(
                    law,
                    d,
                    ri,
                    rj,
                    &p.velocities[i],
                    &p.velocities[j],
                    &p.angular_velocities[i],
                    &p.angular_velocities[j],
                    mi * mj / (mi + mj),
                    hist,
                    dt,
                ) {
                    Some((force, torque_i, torque_j, overlap)) => {
                        *res = PairResult { force, torque_i, torque_j };
                        let radius = ri.min(rj);
                        Worst { ratio: overlap / radius, i, other: Other::Particle(j), overlap, radius }
                    }
                    None => {
                        *res = PairResult::default();
                        Worst::NONE
                    }
                }
            })
            .reduce(|| Worst::NONE, Worst::max)
    }

    fn gather(&mut self, p: &mut Particles) -> Worst {
        let (geometry, law, dt, g, t) = (&self.geometry, &self.wall_law, self.dt, self.gravity, self.time);
        let (results, nl) = (&self.results, &self.neighbours);
        let (positions, velocities, omegas, radii, masses) =
            (&p.positions, &p.velocities, &p.angular_velocities, &p.radii, &p.masses);
        p.forces
            .par_iter_mut()
            .zip(p.torques.par_iter_mut())
            .zip(self.wall_history.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .map(|(i, ((fo, to), wh))| {
                let mut f = Vec3::zeros();
                let mut t_ = Vec3::zeros();
                for &k in nl.column(i) {
                    let r = &results[k as usize];
                    f -= r.force;
                    t_ += r.torque_j;
                }
                for k in nl.row(i) {
                    let r = &results[k];
                    f += r.force;
                    t_ += r.torque_i;
                }
                let mut worst = Worst::NONE;
                let mut touched_shell = false;
                let (x, r, m) = (&positions[i], radii[i], masses[i]);
                geometry.wall_contacts(x, r, t, |c| {
                    if c.frictional {
                        touched_shell = true;
                    }
                    let (wf, wt) = wall_kernel(law, &c, r, &velocities[i], &omegas[i], m, wh, dt);
                    f += wf;
                    t_ += wt;
                    worst = Worst::max(
                        worst,
                        Worst { ratio: c.overlap / r, i, other: Other::Wall(c.kind), overlap: c.overlap, radius: r },
                    );
                });
                if !touched_shell {
                    *wh = L::History::default();
                }
                *fo = f + g * m;
                *to = t_;
                worst
            })
            .reduce(|| Worst::NONE, Worst::max)
    }
}

impl<L: ContactLaw, G: Geometry> ForceField for Engine<L, G> {
    fn compute(&mut self, p: &mut Particles) -> Result<()> {
        let t0 = Instant::now();
        let disp2 = self.wrap_and_displacement(p);
        let t1 = Instant::now();
        self.times.wrap += (t1 - t0).as_secs_f64();
        if self.neighbours.needs_rebuild(disp2) {
            self.rebuild(p);
        }
        let t2 = Instant::now();
        self.times.rebuild += (t2 - t1).as_secs_f64();
        let pairs = self.pair_forces(p);
        let t3 = Instant::now();
        self.times.pairs += (t3 - t2).as_secs_f64();
        let worst = Worst::max(pairs, self.gather(p));
        self.times.gather += t3.elapsed().as_secs_f64();
        if worst.ratio > self.max_overlap_fraction {
            let other = match worst.other {
                Other::Particle(j) => format!("particle {}", p.ids[j]),
                Other::Wall(WallKind::Shell) => "the shell".into(),
                Other::Wall(_) => "an end plate".into(),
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
        Ok(())
    }
}

/// One active contact, as reported by [`Simulation::contacts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactInfo {
    /// Stable id of the first particle.
    pub id_i: u32,
    /// Stable id of the second particle.
    pub id_j: u32,
    /// Force on the first particle at the last evaluation, N.
    pub force: Vec3,
}

/// A running simulation: particles, forces, integrator, clock and observers.
///
/// Build one with [`SimulationBuilder`]. Other crates drive it with [`Simulation::step`],
/// [`Simulation::run_steps`] or [`Simulation::run_for`], and read the state through
/// [`Simulation::particles`].
pub struct Simulation<L: ContactLaw = LinearSpringDashpot, G: Geometry = FreeSpace, I: Integrator = AdamsBashforth3> {
    particles: Particles,
    engine: Engine<L, G>,
    integrator: I,
    time: f64,
    step: u64,
    pool: std::sync::Arc<rayon::ThreadPool>,
    observers: Vec<Option<(u64, Box<dyn Observer>)>>,
}

impl<L: ContactLaw, G: Geometry, I: Integrator> std::fmt::Debug for Simulation<L, G, I> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("particles", &self.particles.len())
            .field("geometry", &self.engine.geometry)
            .field("law", &self.engine.law)
            .field("integrator", &self.integrator.name())
            .field("time", &self.time)
            .field("step", &self.step)
            .finish()
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// Advances the simulation by one time step.
    ///
    /// On error (non-finite state, excessive overlap) the state is left as it was when the
    /// problem was detected and the error names the particle and the step.
    pub fn step(&mut self) -> Result<()> {
        self.run_steps(1)
    }

    /// Advances by `n` steps (inside one entry into the thread pool, so prefer this to
    /// calling [`Self::step`] in a loop).
    pub fn run_steps(&mut self, n: u64) -> Result<()> {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            for _ in 0..n {
                self.step_in_pool()?;
            }
            Ok(())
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
        self.engine.step = self.step;
        self.engine.time = self.time;
        let dt = self.engine.dt;
        self.integrator.step(&mut self.particles, &mut self.engine, dt)?;
        check_state(&self.particles, self.step + 1)?;
        self.step += 1;
        self.time = self.step as f64 * dt;
        self.notify(false);
        Ok(())
    }

    /// Advances by `seconds` of simulated time (rounded to whole steps).
    pub fn run_for(&mut self, seconds: f64) -> Result<()> {
        let n = (check_finite("run duration", seconds)?.max(0.0) / self.engine.dt).round() as u64;
        self.run_steps(n)
    }

    fn notify(&mut self, all: bool) {
        if self.observers.is_empty() {
            return;
        }
        let frame = Frame {
            step: self.step,
            time: self.time,
            dt: self.engine.dt,
            phase: self.engine.geometry.phase(self.time),
            particles: &self.particles,
        };
        for (interval, obs) in self.observers.iter_mut().flatten() {
            if all || self.step % *interval == 0 {
                obs.observe(&frame);
            }
        }
    }

    /// Attaches an observer called every `interval` steps (≥ 1). It is called once right
    /// away with the current state.
    pub fn attach(&mut self, interval: u64, observer: impl Observer) -> ObserverId {
        let mut boxed: Box<dyn Observer> = Box::new(observer);
        let frame = Frame {
            step: self.step,
            time: self.time,
            dt: self.engine.dt,
            phase: self.engine.geometry.phase(self.time),
            particles: &self.particles,
        };
        boxed.observe(&frame);
        self.observers.push(Some((interval.max(1), boxed)));
        ObserverId(self.observers.len() - 1)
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
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.engine.dt
    }
    /// The geometry.
    pub fn geometry(&self) -> &G {
        &self.engine.geometry
    }
    /// The particle–particle law.
    pub fn law(&self) -> &L {
        &self.engine.law
    }
    /// The particle–wall law.
    pub fn wall_law(&self) -> &L {
        &self.engine.wall_law
    }
    /// The integrator.
    pub fn integrator(&self) -> &I {
        &self.integrator
    }
    /// Gravity, m/s².
    pub fn gravity(&self) -> Vec3 {
        self.engine.gravity
    }
    /// The neighbour list (pairs, rebuild count).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.engine.neighbours
    }
    /// Number of rayon threads the simulation runs on.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    /// Contact history of each pair in the neighbour list, in list order.
    pub fn pair_history(&self) -> &[L::History] {
        &self.engine.pair_history
    }
    /// Shell-contact history of each particle, by index.
    pub fn wall_history(&self) -> &[L::History] {
        &self.engine.wall_history
    }

    /// Particle–particle contacts that carried a force at the last evaluation.
    pub fn contacts(&self) -> Vec<ContactInfo> {
        let ids = &self.particles.ids;
        self.engine
            .neighbours
            .pairs()
            .zip(&self.engine.results)
            .filter(|(_, r)| r.force != Vec3::zeros() || r.torque_i != Vec3::zeros())
            .map(|((i, j), r)| ContactInfo { id_i: ids[i as usize], id_j: ids[j as usize], force: r.force })
            .collect()
    }

    /// Approximate heap memory of the particle state, neighbour list, contact history and
    /// integrator history, bytes.
    pub fn memory_bytes(&self) -> usize {
        let p = &self.particles;
        let per_particle = 4 + 8 * 24 + 3 * 8 + 4 + 4;
        let h = std::mem::size_of::<L::History>();
        p.len() * per_particle
            + self.engine.neighbours.memory_bytes()
            + self.engine.pair_history.capacity() * h
            + self.engine.wall_history.capacity() * h
            + self.engine.results.capacity() * std::mem::size_of::<PairResult>()
            + self.integrator.memory_bytes()
    }
}

/// Finds the first particle with a non-finite position, velocity or angular velocity.
fn check_state(p: &Particles, step: u64) -> Result<()> {
    let bad = (0..p.len()).into_par_iter().with_min_len(1024).find_first(|&i| {
        !(is_finite(&p.positions[i]) && is_finite(&p.velocities[i]) && is_finite(&p.angular_velocities[i]))
    });
    match bad {
        None => Ok(()),
        Some(i) => {
            let what = if !is_finite(&p.positions[i]) {
                "position"
            } else if !is_finite(&p.velocities[i]) {
                "velocity"
            } else {
                "angular velocity"
            };
            Err(Error::NonFiniteState { id: p.ids[i], what, step })
        }
    }
}

/// Composes and validates a [`Simulation`].
///
/// Defaults: free space, Table 1 contact law for pairs and walls, Adams–Bashforth 3,
/// density 2500 kg/m³, Table 1 sizes, gravity 9.81 m/s² along −y, dt = 1e-5 s, seed 0,
/// skin 0.3 mm, all available threads, dt ≤ t_col/30 enforced, overlaps above 0.5 r
/// reported as errors.
#[derive(Debug, Clone)]
pub struct SimulationBuilder<
    L: ContactLaw = LinearSpringDashpot,
    G: Geometry = FreeSpace,
    I: Integrator + Clone = AdamsBashforth3,
> {
    geometry: G,
    law: L,
    wall_law: Option<L>,
    integrator: I,
    density: f64,
    sizes: SizeDistribution,
    fill: Option<Fill>,
    explicit: Vec<ParticleInit>,
    gravity: Vec3,
    dt: f64,
    seed: u64,
    threads: usize,
    skin: f64,
    steps_per_collision: u32,
    allow_large_dt: bool,
    max_overlap_fraction: f64,
}

impl Default for SimulationBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SimulationBuilder {
    /// A builder with the defaults listed on [`SimulationBuilder`].
    pub fn new() -> Self {
        SimulationBuilder {
            geometry: FreeSpace,
            law: LinearSpringDashpot::table1(),
            wall_law: None,
            integrator: AdamsBashforth3::new(),
            density: 2500.0,
            sizes: SizeDistribution::table1(),
            fill: None,
            explicit: Vec::new(),
            gravity: TABLE1_GRAVITY,
            dt: 1e-5,
            seed: 0,
            threads: 0,
            skin: 0.3e-3,
            steps_per_collision: 30,
            allow_large_dt: false,
            max_overlap_fraction: 0.5,
        }
    }

    /// The paper's scene (Table 1) in `drum`: 11 220 particles on a lattice, 2500 kg/m³,
    /// ±5 % sizes, Table 1 law, gravity, dt = 1e-5 s.
    pub fn table1<G: Geometry>(drum: G) -> SimulationBuilder<LinearSpringDashpot, G, AdamsBashforth3> {
        Self::new().geometry(drum).fill(Fill::table1())
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator + Clone> SimulationBuilder<L, G, I> {
    /// Sets the container.
    pub fn geometry<G2: Geometry>(self, geometry: G2) -> SimulationBuilder<L, G2, I> {
        SimulationBuilder {
            geometry,
            law: self.law,
            wall_law: self.wall_law,
            integrator: self.integrator,
            density: self.density,
            sizes: self.sizes,
            fill: self.fill,
            explicit: self.explicit,
            gravity: self.gravity,
            dt: self.dt,
            seed: self.seed,
            threads: self.threads,
            skin: self.skin,
            steps_per_collision: self.steps_per_collision,
            allow_large_dt: self.allow_large_dt,
            max_overlap_fraction: self.max_overlap_fraction,
        }
    }

    /// Sets the contact law, for particle pairs and (unless [`Self::wall_law`] is called)
    /// for particle–wall contacts.
    pub fn law<L2: ContactLaw>(self, law: L2) -> SimulationBuilder<L2, G, I> {
        SimulationBuilder {
            geometry: self.geometry,
            law,
            wall_law: None,
            integrator: self.integrator,
            density: self.density,
            sizes: self.sizes,
            fill: self.fill,
            explicit: self.explicit,
            gravity: self.gravity,
            dt: self.dt,
            seed: self.seed,
            threads: self.threads,
            skin: self.skin,
            steps_per_collision: self.steps_per_collision,
            allow_large_dt: self.allow_large_dt,
            max_overlap_fraction: self.max_overlap_fraction,
        }
    }

    /// Sets the integrator.
    pub fn integrator<I2: Integrator + Clone>(self, integrator: I2) -> SimulationBuilder<L, G, I2> {
        SimulationBuilder {
            geometry: self.geometry,
            law: self.law,
            wall_law: self.wall_law,
            integrator,
            density: self.density,
            sizes: self.sizes,
            fill: self.fill,
            explicit: self.explicit,
            gravity: self.gravity,
            dt: self.dt,
            seed: self.seed,
            threads: self.threads,
            skin: self.skin,
            steps_per_collision: self.steps_per_collision,
            allow_large_dt: self.allow_large_dt,
            max_overlap_fraction: self.max_overlap_fraction,
        }
    }

    /// Sets a separate law for particle–wall contacts.
    pub fn wall_law(mut self, law: L) -> Self {
        self.wall_law = Some(law);
        self
    }
    /// Particle density, kg/m³ (> 0).
    pub fn density(mut self, rho: f64) -> Self {
        self.density = rho;
        self
    }
    /// Size distribution used by [`Self::fill`].
    pub fn sizes(mut self, sizes: SizeDistribution) -> Self {
        self.sizes = sizes;
        self
    }
    /// Fills the container with a lattice of particles (after any explicit particles).
    pub fn fill(mut self, fill: Fill) -> Self {
        self.fill = Some(fill);
        self
    }
    /// Adds one particle; explicit particles get ids 0, 1, … in the order added.
    pub fn add_particle(mut self, p: ParticleInit) -> Self {
        self.explicit.push(p);
        self
    }
    /// Gravity, m/s².
    pub fn gravity(mut self, g: Vec3) -> Self {
        self.gravity = g;
        self
    }
    /// Time step, s.
    pub fn dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }
    /// Seed of the initial state.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Number of rayon threads (0 = all available). Results do not depend on it.
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }
    /// Verlet skin, m (> 0): the list is rebuilt when a particle has moved half of it.
    pub fn skin(mut self, skin: f64) -> Self {
        self.skin = skin;
        self
    }
    /// Required steps per collision for the time-step check (default 30).
    pub fn steps_per_collision(mut self, n: u32) -> Self {
        self.steps_per_collision = n;
        self
    }
    /// Opts out of the time-step check, for studies of large time steps.
    pub fn allow_large_dt(mut self) -> Self {
        self.allow_large_dt = true;
        self
    }
    /// Largest overlap, as a fraction of the smaller radius, before a step fails
    /// (default 0.5, allowed (0, 1]).
    pub fn max_overlap_fraction(mut self, f: f64) -> Self {
        self.max_overlap_fraction = f;
        self
    }

    /// Validates everything and returns the simulation.
    pub fn build(self) -> Result<Simulation<L, G, I>> {
        self.law.validate()?;
        let wall_law = self.wall_law.clone().unwrap_or_else(|| self.law.clone());
        wall_law.validate()?;
        check_positive("density", self.density)?;
        check_positive("time step dt", self.dt)?;
        check_positive("skin", self.skin)?;
        for c in self.gravity.iter() {
            check_finite("gravity", *c)?;
        }
        check_finite("max overlap fraction", self.max_overlap_fraction)?;
        if !(self.max_overlap_fraction > 0.0 && self.max_overlap_fraction <= 1.0) {
            return Err(Error::OutOfRange {
                name: "max overlap fraction",
                value: self.max_overlap_fraction,
                range: "(0, 1]",
            });
        }
        if self.steps_per_collision == 0 {
            return Err(Error::NotPositive { name: "steps per collision", value: 0.0 });
        }
        if self.explicit.is_empty() && self.fill.is_none() {
            return Err(Error::NoParticles);
        }
        // Explicit particles are checked first, then the geometry for the largest size.
        let mut particles = Particles::from_inits(&self.explicit, self.density, self.geometry.period())?;
        let mut r_max = particles.radii.iter().copied().fold(0.0, f64::max);
        if self.fill.is_some() {
            self.sizes.validate()?;
            r_max = r_max.max(0.5 * self.sizes.max_diameter);
        }
        self.geometry.validate(r_max, 2.0 * r_max + self.skin)?;
        if let Some(fill) = &self.fill {
            let mut inits = self.explicit.clone();
            inits.extend(lattice_fill(&self.geometry, fill, &self.sizes, self.density, &self.gravity, self.seed)?);
            particles = Particles::from_inits(&inits, self.density, self.geometry.period())?;
        }
        for (k, q) in self.explicit.iter().enumerate() {
            if !self.geometry.contains(&q.position) {
                let x = q.position;
                return Err(Error::ParticleOutside { id: k as u32, x: x.x, y: x.y, z: x.z });
            }
        }
        // Time step against the shortest collision (the lightest pair).
        let m_min = particles.masses.iter().copied().fold(f64::INFINITY, f64::min);
        let t_col = self.law.collision_time(0.5 * m_min).min(wall_law.collision_time(m_min));
        let limit = t_col / self.steps_per_collision as f64;
        if !self.allow_large_dt && self.dt > limit {
            return Err(Error::TimeStepTooLarge {
                dt: self.dt,
                limit,
                t_col,
                steps_per_collision: self.steps_per_collision,
            });
        }
        for i in 0..particles.len() {
            let (z, im) = (particles.positions[i].z, &mut particles.images[i]);
            particles.positions[i].z = self.geometry.wrap(z, im);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .map_err(|e| Error::ThreadPool { threads: self.threads, reason: e.to_string() })?;
        let n = particles.len();
        Ok(Simulation {
            engine: Engine {
                geometry: self.geometry,
                law: self.law,
                wall_law,
                gravity: self.gravity,
                dt: self.dt,
                max_overlap_fraction: self.max_overlap_fraction,
                neighbours: NeighbourList::new(self.skin),
                pair_history: Vec::new(),
                wall_history: vec![L::History::default(); n],
                results: Vec::new(),
                unwrapped: Vec::with_capacity(n),
                step: 0,
                time: 0.0,
                times: StageTimes::default(),
            },
            particles,
            integrator: self.integrator,
            time: 0.0,
            step: 0,
            pool: std::sync::Arc::new(pool),
            observers: Vec::new(),
        })
    }
}
