//! The step's stage timings, measured by the engine and re-exported by `simulation`.

/// Wall-clock time spent in each stage of the step since the simulation was built, s.
///
/// Measured with `std::time::Instant` around each stage (a few calls per step, negligible).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[non_exhaustive]
pub struct StageTimes {
    /// Periodic wrap and the displacement check of the rebuild criterion, when they run as
    /// a pass of their own (with the crate's integrators they run inside `forces`).
    pub wrap: f64,
    /// Neighbour-list rebuilds, history carried over.
    pub rebuild: f64,
    /// Pair contact forces, wall contacts and gravity, and the integrator update, wrap and
    /// displacement check fused into the same pass (`ForceField::compute_and_update`).
    pub forces: f64,
    /// Everything else in the step: the integrator's updates, the finite-state check,
    /// observers.
    pub other: f64,
}

impl StageTimes {
    /// Sum of all stages, s.
    pub fn total(&self) -> f64 {
        self.wrap + self.rebuild + self.forces + self.other
    }
}
