//! The contacts a step applied: recording them in the force pass, and reading them back as
//! force-chain lines ([`crate::network::AppliedContacts`]).

use super::Simulation;
use crate::contact::ContactLaw;
use crate::engine::ContactRecord;
use crate::geometry::Geometry;
use crate::integrator::Integrator;
use crate::network::AppliedContacts;

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// Records, from the next step on (`on`), the contacts of every force pass with the
    /// forces the pass applied, for force-chain pictures from the step's own forces
    /// ([`Self::applied_contacts`]); `false` stops and frees the record. Recording changes no
    /// bit of the run; it costs the record's memory (56 bytes per pair, about 150 per wall
    /// contact) and writing it at every pass (the `throughput` example's
    /// `--record-contacts` measures it: no cost resolved on the reference drum, 8 rounds at
    /// ±25 % machine noise). A pass without a record runs a separate instance of the
    /// force loop, compiled as if recording did not exist.
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// let mut sim = SimulationBuilder::new()
    ///     .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
    ///     .fill(Fill::lattice(200))
    ///     .threads(1)
    ///     .build()?;
    /// sim.run_steps(2000)?; // the bed settles onto the shell
    /// sim.record_contacts(true);
    /// sim.step()?;
    /// let net = sim.applied_contacts().expect("recorded");
    /// assert!(!net.pairs.is_empty() && net.walls.iter().any(|w| w.wall == "the shell"));
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn record_contacts(&mut self, on: bool) {
        match (on, self.recorded.is_some()) {
            (true, false) => self.recorded = Some(ContactRecord::new(&self.model.geometry)),
            (false, _) => self.recorded = None,
            _ => {}
        }
    }

    /// The contacts of the last force pass and the forces it applied, while
    /// [`Self::record_contacts`] is on (`None` otherwise, and before the first step
    /// recorded). Pairs carry the branch the pass saw and their indices at that pass (read
    /// them before the next step, which may reorder the particles); each force is split
    /// into its part along the contact normal and the rest. Summed per particle, with
    /// gravity, they give the particle's force ([`crate::Particles::forces`]) up to the
    /// order of the additions.
    pub fn applied_contacts(&self) -> Option<AppliedContacts> {
        self.recorded.as_ref()?.applied(&self.particles)
    }
}
