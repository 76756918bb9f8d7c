//! Running a whole scene: its stages in order, its outputs attached, a checkpoint at an
//! interval, and a resume from that checkpoint when the run starts again.
//!
//! ```
//! use drumdem::scene::{Scene, SceneRun};
//!
//! let scene = Scene::from_toml(
//!     "[drum]\nradius_m = 0.02\nlength_m = 0.02\nends = \"capped\"\n[particles]\ncount = 100\n\
//!      [run]\nthreads = 1\n[[stages]]\nkind = \"settle\"\nseconds = 0.01\n\
//!      [[stages]]\nkind = \"rotate\"\nseconds = 0.01\nspeed_rpm = 20.0\n",
//! )?;
//! let mut run = SceneRun::new(&scene)?;
//! while !run.advance(500)?.done {}
//! assert!(run.simulation().time() >= 0.02 - 1e-9);
//! # Ok::<(), drumdem::Error>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use super::build::VtkRequest;
use super::{Scene, StageKind, StageSpec, TrackedKind};
use crate::checkpoint::{Reader, Writer};
use crate::dispersion::{AxialSampler, Tracked};
use crate::error::Result;
use crate::geometry::rpm;
use crate::mixing::{Lacey, MixingLog};
use crate::simulation::{AnySimulation, Frame, Observer, steps_in};
use crate::vtk::VtkOutput;

/// An observer shared between the simulation (which calls it) and the run (which reads it).
pub(crate) struct Shared<T>(Arc<Mutex<T>>);

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(Arc::clone(&self.0))
    }
}

impl<T: Observer> Shared<T> {
    pub(crate) fn new(value: T) -> Self {
        Shared(Arc::new(Mutex::new(value)))
    }
    /// The observer to attach.
    pub(crate) fn observer(&self) -> Forward<T> {
        Forward(Arc::clone(&self.0))
    }
    pub(crate) fn lock(&self) -> MutexGuard<'_, T> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The attached half of a [`Shared`].
pub(crate) struct Forward<T>(Arc<Mutex<T>>);

impl<T: Observer> Observer for Forward<T> {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).observe(frame)
    }
    fn save(&self) -> Option<Vec<u8>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).save()
    }
    fn load(&mut self, bytes: &[u8]) -> Result<()> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).load(bytes)
    }
}

/// An observer that sees only the frames from `start` (s) on.
struct Gated<T> {
    start: f64,
    inner: T,
}

impl<T: Observer> Observer for Gated<T> {
    fn observe(&mut self, frame: &Frame<'_>) {
        if frame.time >= self.start - 0.5 * frame.dt {
            self.inner.observe(frame)
        }
    }
    fn save(&self) -> Option<Vec<u8>> {
        self.inner.save()
    }
    fn load(&mut self, bytes: &[u8]) -> Result<()> {
        self.inner.load(bytes)
    }
}

/// Where the run stands in its stages; kept in every checkpoint (as an observer's state).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Position {
    /// The current stage.
    stage: u64,
    /// Whether it has started (its speed set), and at which step.
    started: bool,
    start_step: u64,
    /// The particles' total mass at the start of a settle stage, kg.
    mass: f64,
}

impl Observer for Position {
    fn observe(&mut self, _: &Frame<'_>) {}
    fn save(&self) -> Option<Vec<u8>> {
        let mut w = Writer::default();
        w.u64(self.stage);
        w.u64(u64::from(self.started));
        w.u64(self.start_step);
        w.f64(self.mass);
        Some(w.finish())
    }
    fn load(&mut self, bytes: &[u8]) -> Result<()> {
        let mut r = Reader::open(bytes)?;
        let (stage, started, start_step, mass) = (r.u64()?, r.u64()?, r.u64()?, r.f64()?);
        r.done()?;
        *self = Position { stage, started: started != 0, start_step, mass };
        Ok(())
    }
}

/// What [`SceneRun::advance`] reports.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SceneProgress {
    /// The stage now running (0-based; the number of stages once done).
    pub stage: usize,
    /// Number of stages.
    pub stages: usize,
    /// What the stage does (the last stage's once done).
    pub kind: StageKind,
    /// Simulated time, s.
    pub time: f64,
    /// The time the run ends at if every settle stage takes its longest, s.
    pub planned_end: f64,
    /// Whether the run is over.
    pub done: bool,
}

/// A scene with its stages, outputs and checkpoint ([`SceneRun::new`]).
#[non_exhaustive]
pub struct SceneRun {
    scene: Scene,
    plan: Vec<StageSpec>,
    sim: Box<dyn AnySimulation>,
    pos: Shared<Position>,
    end_step: Option<u64>,
    vtk: Option<Shared<VtkOutput>>,
    mixing: Option<Shared<MixingLog>>,
    dispersion: Option<Shared<Gated<AxialSampler>>>,
    checkpoint: Option<(PathBuf, u64)>,
    resumed: bool,
}

impl std::fmt::Debug for SceneRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneRun").field("simulation", &self.sim.describe()).field("stages", &self.plan).finish()
    }
}

impl SceneRun {
    /// Builds the scene ([`Scene::build`]), attaches its outputs (`[output]`, files in
    /// `output.dir`) and, when `output.checkpoint` names a file that exists, resumes from it
    /// (the stage it was in, its outputs' states).
    pub fn new(scene: &Scene) -> Result<SceneRun> {
        scene.validate()?;
        let dir = PathBuf::from(&scene.output.dir);
        let dt = scene.run.dt_s;
        let every = |s: f64| steps_in(s, dt).map(|n| n.max(1));
        let needs_dir = scene.output.vtk.is_some()
            || scene.output.checkpoint.is_some()
            || scene.output.mixing.is_some()
            || scene.output.dispersion.is_some();
        if needs_dir {
            std::fs::create_dir_all(&dir).map_err(|e| crate::error::Error::io(&dir, e))?;
        }
        let vtk = match &scene.output.vtk {
            Some(v) => Some(VtkRequest {
                dir: dir.join(&v.dir),
                every: every(v.every_s)?,
                surface: v.surface,
                chains: v.force_chains,
                on_failure: scene.output.on_failure.policy(),
            }),
            None => None,
        };
        let built = scene.build_with(vtk)?;
        let (mut sim, vtk) = (built.sim, built.vtk);
        let pos = Shared::new(Position::default());
        sim.attach_boxed(u64::MAX, Box::new(pos.observer()))?;
        let mixing = match &scene.output.mixing {
            Some(m) => {
                let species = match &m.species {
                    Some(name) => {
                        (0..scene.species.len().max(1)).position(|k| &scene.species_name(k) == name).unwrap_or(0)
                    }
                    None => 0,
                };
                let cell = Lacey::cell_for(sim.particles(), m.cell_particles);
                let lacey = Lacey::new(species as u16, cell)?.min_per_cell(m.min_per_cell);
                let count = scene.species.len().max(1) as u16;
                let log = MixingLog::new(lacey, count, m.bins, (0.0, scene.drum.length_m))?
                    .with_csv(&dir)?
                    .on_failure(scene.output.on_failure.policy());
                let shared = Shared::new(log);
                sim.attach_boxed(every(m.every_s)?, Box::new(shared.observer()))?;
                Some(shared)
            }
            None => None,
        };
        let dispersion = match &scene.output.dispersion {
            Some(d) => {
                let tracked = match (d.tracked, d.pulse_m) {
                    (TrackedKind::Pulse, Some([lo, hi])) => Tracked::Pulse { lo, hi },
                    _ => Tracked::All,
                };
                let sampler = AxialSampler::new(tracked, d.origin_every, d.max_origins);
                let shared = Shared::new(Gated { start: d.start_s, inner: sampler });
                sim.attach_boxed(every(d.every_s)?, Box::new(shared.observer()))?;
                Some(shared)
            }
            None => None,
        };
        let checkpoint = match &scene.output.checkpoint {
            Some(c) => Some((dir.join(&c.file), every(c.every_s)?)),
            None => None,
        };
        let plan = if scene.stages.is_empty() { vec![StageSpec::default()] } else { scene.stages.clone() };
        let mut run = SceneRun {
            scene: scene.clone(),
            plan,
            sim,
            pos,
            end_step: None,
            vtk,
            mixing,
            dispersion,
            checkpoint,
            resumed: false,
        };
        if let Some((path, _)) = &run.checkpoint
            && path.exists()
        {
            let path = path.clone();
            run.sim.restore_checkpoint(&path)?;
            run.resumed = true;
            let p = *run.pos.lock();
            if p.started && (p.stage as usize) < run.plan.len() {
                let omega = run.stage_speed(p.stage as usize);
                run.sim.set_drum_speed(omega)?;
            }
        }
        Ok(run)
    }

    /// The same run ending at simulated time `seconds` (s; the `--seconds` of the runner):
    /// the stages are cut there; a scene without `[[stages]]` rotates until then.
    pub fn until(mut self, seconds: f64) -> Result<SceneRun> {
        let n = crate::simulation::steps_in(seconds, self.sim.dt()).map_err(|_| {
            super::key_err("--seconds", format!("must be a finite number of seconds >= 0, got {seconds}"))
        })?;
        if self.scene.stages.is_empty() {
            self.plan[0].seconds = seconds;
        }
        self.end_step = Some(n);
        Ok(self)
    }

    /// The simulation.
    pub fn simulation(&self) -> &dyn AnySimulation {
        &*self.sim
    }

    /// The simulation, to drive or observe it beyond the scene.
    pub fn simulation_mut(&mut self) -> &mut dyn AnySimulation {
        &mut *self.sim
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Number of ParaView frames written so far (0 without `[output.vtk]`).
    pub fn vtk_frames(&self) -> usize {
        self.vtk.as_ref().map_or(0, |v| v.lock().frames().len())
    }

    /// The checkpoint file, when `[output.checkpoint]` is given.
    pub fn checkpoint_path(&self) -> Option<&Path> {
        self.checkpoint.as_ref().map(|(p, _)| p.as_path())
    }

    /// Whether [`Self::new`] resumed from the scene's checkpoint.
    pub fn resumed(&self) -> bool {
        self.resumed
    }

    /// The drum speed stage `k` runs at, rad/s.
    fn stage_speed(&self, k: usize) -> f64 {
        let st = &self.plan[k];
        match st.kind {
            StageKind::Settle => 0.0,
            _ => rpm(st.speed_rpm.unwrap_or(self.scene.drum.speed_rpm)),
        }
    }

    /// Where the run stands.
    pub fn progress(&self) -> SceneProgress {
        let p = *self.pos.lock();
        let dt = self.sim.dt();
        let k = (p.stage as usize).min(self.plan.len());
        // The planned end: the current stage's start (or now) plus what is left of the plan.
        let start = if p.started { p.start_step as f64 * dt } else { self.sim.time() };
        let left: f64 = self.plan[k.min(self.plan.len())..].iter().map(|s| s.seconds).sum();
        let mut planned_end = if k < self.plan.len() { start + left } else { self.sim.time() };
        if let Some(e) = self.end_step {
            planned_end = planned_end.min(e as f64 * dt);
        }
        let done = k >= self.plan.len() || self.end_step.is_some_and(|e| self.sim.steps() >= e);
        let kind = self.plan[k.min(self.plan.len() - 1)].kind;
        SceneProgress { stage: k, stages: self.plan.len(), kind, time: self.sim.time(), planned_end, done }
    }

    /// Runs at most `max_steps` steps (≥ 1), within the current stage: a stage that ends
    /// starts the next one (its drum speed set) at the next call. Writes the checkpoint when
    /// its interval is reached, and the outputs' files once the run is over.
    pub fn advance(&mut self, max_steps: u64) -> Result<SceneProgress> {
        if self.progress().done {
            self.finish()?;
            return Ok(self.progress());
        }
        let dt = self.sim.dt();
        let mut p = *self.pos.lock();
        let k = p.stage as usize;
        if !p.started {
            let omega = self.stage_speed(k);
            self.sim.set_drum_speed(omega)?;
            p = Position { stage: p.stage, started: true, start_step: self.sim.steps(), mass: 0.0 };
            p.mass = self.sim.particles().masses().iter().sum();
        }
        let st = self.plan[k].clone();
        let total = steps_in(st.seconds, dt)?;
        let taken = self.sim.steps() - p.start_step;
        // A settle stage checks the bed every 5 ms of its own time, as `Simulation::settle`.
        let chunk = match st.kind {
            StageKind::Settle => ((0.005 / dt).round() as u64).max(1),
            _ => total.max(1),
        };
        let boundary = (taken / chunk + 1) * chunk;
        let mut n = boundary.min(total).saturating_sub(taken).min(max_steps.max(1));
        if let Some(e) = self.end_step {
            n = n.min(e.saturating_sub(self.sim.steps()));
        }
        if let Some((_, every)) = &self.checkpoint {
            n = n.min(every - self.sim.steps() % every);
        }
        self.sim.run_steps(n)?;
        let taken = taken + n;
        let ended = match st.kind {
            StageKind::Settle if taken == total || (taken.is_multiple_of(chunk) && n > 0) => {
                let e = self.sim.particles().kinetic_energy() / p.mass;
                e <= st.energy_j_per_kg || taken >= total
            }
            StageKind::Settle => false,
            _ => taken >= total,
        };
        if ended {
            p = Position { stage: p.stage + 1, ..Position::default() };
        }
        *self.pos.lock() = p;
        self.check_outputs()?;
        if let Some((path, every)) = &self.checkpoint
            && self.sim.steps().is_multiple_of(*every)
        {
            let path = path.clone();
            self.save_checkpoint(&path)?;
        }
        let progress = self.progress();
        if progress.done {
            self.finish()?;
        }
        Ok(progress)
    }

    /// Runs the whole scene (or until [`Self::until`]'s time).
    pub fn run(&mut self) -> Result<()> {
        while !self.advance(u64::MAX)?.done {}
        Ok(())
    }

    /// Saves the checkpoint. The stage's drum speed is state (checkpoint format 4), so a
    /// fresh build of the scene at its own speed restores it plainly.
    fn save_checkpoint(&mut self, path: &Path) -> Result<()> {
        self.sim.save_checkpoint(path)
    }

    /// A failed output write stops the run (unless `output.on_failure = "warn"`, under which
    /// the writer has warned and the run goes on).
    fn check_outputs(&self) -> Result<()> {
        if self.scene.output.on_failure == super::OnFailureKind::Warn {
            return Ok(());
        }
        let failed = |what: &str, e: Option<&str>| match e {
            Some(e) => {
                Err(crate::error::Error::io(&self.scene.output.dir, std::io::Error::other(format!("{what}: {e}"))))
            }
            None => Ok(()),
        };
        if let Some(v) = &self.vtk {
            failed("ParaView output", v.lock().error())?;
        }
        if let Some(m) = &self.mixing {
            failed("mixing CSV", m.lock().error())?;
        }
        Ok(())
    }

    /// Writes what is written at the end: the dispersion series and the checkpoint.
    fn finish(&mut self) -> Result<()> {
        self.check_outputs()?;
        if let Some(d) = &self.dispersion {
            let series = d.lock().inner.series();
            if !series.is_empty() {
                crate::dispersion::write_csv(Path::new(&self.scene.output.dir).join("dispersion.csv"), &series)?;
            }
        }
        if let Some((path, _)) = &self.checkpoint {
            let path = path.clone();
            self.save_checkpoint(&path)?;
        }
        Ok(())
    }
}
