//! Observers: hooks called between steps with a read-only [`Frame`] of the state. The one
//! coarse-grained `dyn` of the crate (never inside the force loop).

use std::any::Any;

use crate::error::Result;
use crate::particles::Particles;

/// What an observer sees: the state after a step.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct Frame<'a> {
    /// Steps taken so far.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Rotation angle of the drum shell, rad.
    pub phase: f64,
    /// The particles (in a clump simulation, the clumps' member spheres).
    pub particles: &'a Particles,
    /// The grains: the particles, or in a clump simulation one entry per clump at its
    /// centre of mass ([`crate::Simulation::grains`]). Dispersion and mixing measures read
    /// these.
    pub grains: &'a Particles,
    /// Each clump's orientation (principal frame to space) in a clump simulation.
    pub orientations: Option<&'a [crate::math::Quat]>,
    /// The last force pass's contacts, while the simulation records them.
    pub(crate) contacts: Option<&'a crate::engine::ContactRecord>,
}

impl Frame<'_> {
    /// The contacts of the step's force pass with the forces it applied, while the
    /// simulation records them ([`crate::Simulation::record_contacts`]); `None` otherwise.
    /// See [`crate::Simulation::applied_contacts`].
    pub fn applied_contacts(&self) -> Option<crate::network::AppliedContacts> {
        self.contacts?.applied(self.particles)
    }

    /// Whether the simulation records its contacts ([`Self::applied_contacts`] is `None`
    /// before its first recorded step all the same).
    pub fn contacts_recorded(&self) -> bool {
        self.contacts.is_some()
    }
}

/// A hook called every `interval` steps with the current [`Frame`].
///
/// Any `FnMut(&Frame) + Send + 'static` closure is an observer. One with state that must
/// survive a restart implements [`Observer::save`] and [`Observer::load`]: a checkpoint then
/// carries it, and a restored run continues it bitwise.
///
/// ```
/// use drumdem::prelude::*;
///
/// /// The largest kinetic energy seen, kept across restarts.
/// #[derive(Default)]
/// struct PeakEnergy(f64);
///
/// impl Observer for PeakEnergy {
///     fn observe(&mut self, f: &Frame<'_>) {
///         self.0 = self.0.max(f.particles.kinetic_energy());
///     }
///     fn save(&self) -> Option<Vec<u8>> {
///         Some(self.0.to_le_bytes().to_vec())
///     }
///     fn load(&mut self, b: &[u8]) -> drumdem::Result<()> {
///         let bytes: [u8; 8] = b.try_into().map_err(|_| drumdem::Error::checkpoint("peak: 8 bytes"))?;
///         self.0 = f64::from_le_bytes(bytes);
///         Ok(())
///     }
/// }
///
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
///     .fill(Fill::lattice(200))
///     .threads(1)
///     .build()?;
/// let id = sim.attach(10, PeakEnergy::default())?;
/// sim.run_steps(100)?;
/// assert!(sim.observer::<PeakEnergy>(id).unwrap().0 > 0.0);
/// # Ok::<(), drumdem::Error>(())
/// ```
pub trait Observer: Any + Send {
    /// Called after every `interval`-th step (and once at attach time, with the state then).
    fn observe(&mut self, frame: &Frame<'_>);
    /// A failure that must stop the run (an output file that could not be written, under
    /// [`OutputFailure::Stop`]), taken by the simulation right after each call of
    /// [`Observer::observe`]: the step (or [`crate::Simulation::attach`]) then returns it,
    /// with the state after the step. Default: none.
    fn take_failure(&mut self) -> Option<crate::error::Error> {
        None
    }
    /// State to keep in a checkpoint (default: none, for stateless observers).
    fn save(&self) -> Option<Vec<u8>> {
        None
    }
    /// Restores what [`Observer::save`] returned.
    fn load(&mut self, bytes: &[u8]) -> Result<()> {
        let _ = bytes;
        Ok(())
    }
}

impl<F: FnMut(&Frame<'_>) + Send + 'static> Observer for F {
    fn observe(&mut self, frame: &Frame<'_>) {
        self(frame)
    }
}

/// Handle to an attached observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ObserverId(pub(crate) usize);

/// What an output observer ([`crate::vtk::VtkOutput`], [`crate::mixing::MixingLog`]) does
/// when a file cannot be written (a full disk, a folder removed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum OutputFailure {
    /// Stop the run: the step after which the write failed returns the error
    /// ([`crate::error::Error::Io`], naming the file and keeping the operating system's error
    /// kind). The default: no run ends with a silent gap in its output.
    #[default]
    Stop,
    /// Warn and go on: the first failure is printed to stderr (once) and kept for the
    /// observer's `error()`; the run continues, later frames are still attempted.
    Warn,
}

/// What an output observer does with a write that failed under `policy`: the first failure
/// is kept (as text) in `first`; under [`OutputFailure::Stop`] the error waits in `pending`
/// for [`Observer::take_failure`], under [`OutputFailure::Warn`] the first one is printed.
pub(crate) fn output_failed(
    e: crate::error::Error,
    policy: OutputFailure,
    first: &mut Option<String>,
    pending: &mut Option<crate::error::Error>,
    what: &str,
) {
    let is_first = first.is_none();
    if is_first {
        *first = Some(e.to_string());
    }
    match policy {
        OutputFailure::Warn => {
            if is_first {
                eprintln!("warning: {what} not written, going on (OutputFailure::Warn): {e}");
            }
        }
        _ => {
            pending.get_or_insert(e);
        }
    }
}
