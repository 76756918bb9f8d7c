//! Physical and size limits that every way into a simulation (the builder, scene files, data
//! files, checkpoints) checks against: one place, the bottom floor, so that no input path has
//! a limit of its own.

/// Largest distance a particle may cross per time step at the initial speed, or the shell's
/// rim at its speed, as a fraction of the smallest diameter.
pub const MAX_STEP_FRACTION: f64 = 0.1;
/// Largest density accepted, kg/m³ (the densest element, osmium, is 22 590 kg/m³).
pub const MAX_DENSITY: f64 = 1e6;
/// Largest magnitude of gravity accepted, m/s² (about 1000 g).
pub const MAX_GRAVITY: f64 = 1e4;

/// Most spheres in one clump template ([`crate::particles::clump::ClumpTemplate`]): a rigid
/// grain of more spheres costs more contacts than it buys shape.
pub const MAX_CLUMP_SPHERES: usize = 64;

/// Bound on the neighbour-list build count: a restore accepts counts below it, and a build
/// that would reach it fails with [`crate::error::Error::CounterLimit`] (the increment is
/// checked, never wrapped). 2^53, the step count's limit (`simulation::MAX_STEPS`): a run
/// builds its list once in tens of steps, so no run reaches it.
pub const MAX_BUILDS: u64 = 1 << 53;
