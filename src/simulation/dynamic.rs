//! A simulation behind a trait object, for programs that choose the scene at run time (a
//! scene file names the drum's ends) and do not want to name `Simulation<L, G, I>`.
//!
//! The `dyn` sits at coarse grain: each call of [`AnySimulation`] runs whole steps of the
//! monomorphised engine, so the force loop stays as fast as with the concrete type.

use std::path::Path;

use super::{Frame, Observer, ObserverId, Simulation, StageTimes};
use crate::contact::ContactLaw;
use crate::error::Result;
use crate::geometry::{Geometry, SurfaceMesh};
use crate::integrator::Integrator;
use crate::particles::Particles;

/// The run-time interface of any [`Simulation`]: advance it, read its state, observe it,
/// checkpoint it. Every `Simulation<L, G, I>` implements it, so
/// `Box<dyn AnySimulation>` holds any scene (see [`crate::scene::Scene::build`]).
///
/// ```
/// use drumdem::scene::Scene;
///
/// let scene = Scene::from_toml(
///     "[drum]\nradius_m = 0.02\nlength_m = 0.03\nends = \"capped\"\n\
///      [particles]\ncount = 200\n[run]\nthreads = 1\n",
/// )?;
/// let mut sim = scene.build()?; // Box<dyn AnySimulation>, whatever the ends
/// sim.run_steps(100)?;
/// assert_eq!(sim.particles().len(), 200);
/// println!("{}: t = {} s, state hash {:016x}", sim.describe(), sim.time(), sim.state_hash());
/// # Ok::<(), drumdem::Error>(())
/// ```
pub trait AnySimulation: Send {
    /// Advances by one time step ([`Simulation::step`]).
    fn step(&mut self) -> Result<()>;
    /// Advances by `n` steps ([`Simulation::run_steps`]).
    fn run_steps(&mut self, n: u64) -> Result<()>;
    /// Advances by `seconds` of simulated time ([`Simulation::run_for`]).
    fn run_for(&mut self, seconds: f64) -> Result<()>;
    /// The particles.
    fn particles(&self) -> &Particles;
    /// Simulated time, s.
    fn time(&self) -> f64;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// Time step, s.
    fn dt(&self) -> f64;
    /// Rotation angle of the container since the start, rad.
    fn phase(&self) -> f64;
    /// Number of threads the simulation runs on.
    fn threads(&self) -> usize;
    /// Attaches an observer called every `interval` steps (≥ 1; [`Simulation::attach`]).
    fn attach_boxed(&mut self, interval: u64, observer: Box<dyn Observer>) -> Result<ObserverId>;
    /// Changes the container's angular velocity, rad/s ([`Simulation::set_drum_speed`]).
    fn set_drum_speed(&mut self, omega: f64) -> Result<()>;
    /// Writes a checkpoint ([`Simulation::save_checkpoint`]).
    fn save_checkpoint(&self, path: &Path) -> Result<()>;
    /// Restores a checkpoint of the same scene ([`Simulation::restore_checkpoint`]).
    fn restore_checkpoint(&mut self, path: &Path) -> Result<()>;
    /// The state hash ([`Simulation::state_hash`]).
    fn state_hash(&self) -> u64;
    /// Wall-clock time per stage ([`Simulation::stage_times`]).
    fn stage_times(&self) -> StageTimes;
    /// Approximate heap memory, bytes ([`Simulation::memory_bytes`]).
    fn memory_bytes(&self) -> usize;
    /// The container's surface at the current angle ([`Geometry::surface`] at
    /// [`Simulation::phase`]); `None` for a geometry with none to draw. `drumdem::vtk`'s
    /// `write_surface_mesh` writes it for ParaView.
    fn surface(&self) -> Option<SurfaceMesh>;
    /// One line naming the geometry, law and integrator.
    fn describe(&self) -> String;
}

/// An observer handed over as a trait object.
struct Boxed(Box<dyn Observer>);

impl Observer for Boxed {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.0.observe(frame)
    }
    fn take_failure(&mut self) -> Option<crate::error::Error> {
        self.0.take_failure()
    }
    fn save(&self) -> Option<Vec<u8>> {
        self.0.save()
    }
    fn load(&mut self, bytes: &[u8]) -> Result<()> {
        self.0.load(bytes)
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator> AnySimulation for Simulation<L, G, I> {
    fn step(&mut self) -> Result<()> {
        Simulation::step(self)
    }
    fn run_steps(&mut self, n: u64) -> Result<()> {
        Simulation::run_steps(self, n)
    }
    fn run_for(&mut self, seconds: f64) -> Result<()> {
        Simulation::run_for(self, seconds)
    }
    fn particles(&self) -> &Particles {
        Simulation::particles(self)
    }
    fn time(&self) -> f64 {
        Simulation::time(self)
    }
    fn steps(&self) -> u64 {
        Simulation::steps(self)
    }
    fn dt(&self) -> f64 {
        Simulation::dt(self)
    }
    fn phase(&self) -> f64 {
        Simulation::phase(self)
    }
    fn threads(&self) -> usize {
        Simulation::threads(self)
    }
    fn attach_boxed(&mut self, interval: u64, observer: Box<dyn Observer>) -> Result<ObserverId> {
        Simulation::attach(self, interval, Boxed(observer))
    }
    fn set_drum_speed(&mut self, omega: f64) -> Result<()> {
        Simulation::set_drum_speed(self, omega)
    }
    fn save_checkpoint(&self, path: &Path) -> Result<()> {
        Simulation::save_checkpoint(self, path)
    }
    fn restore_checkpoint(&mut self, path: &Path) -> Result<()> {
        Simulation::restore_checkpoint(self, path)
    }
    fn state_hash(&self) -> u64 {
        Simulation::state_hash(self)
    }
    fn stage_times(&self) -> StageTimes {
        Simulation::stage_times(self)
    }
    fn memory_bytes(&self) -> usize {
        Simulation::memory_bytes(self)
    }
    fn surface(&self) -> Option<SurfaceMesh> {
        self.geometry().surface(self.phase())
    }
    fn describe(&self) -> String {
        format!("{:?} with {:?}, {}", self.geometry(), self.law(), self.integrator().name())
    }
}
