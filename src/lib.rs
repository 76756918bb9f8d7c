//! # drumdem
//!
//! Discrete element method (DEM) simulation of soft spheres in horizontal rotating drums,
//! built to reproduce Third, Scott, Scott & Müller (2010), *Effect of periodic boundary
//! conditions on granular motion in horizontal rotating cylinders modelled using the DEM*,
//! Granular Matter 12, 587–595.
//!
//! All quantities are SI (m, s, kg, N, rad). The drum axis is z; gravity defaults to
//! 9.81 m/s² along −y.
//!
//! ## Modules, one per concept
//! * [`particles`]: struct-of-arrays particle state, size distributions, species, the
//!   initial fills (the paper's lattice, or poured: [`Fill::poured`]).
//! * [`contact`]: the [`ContactLaw`] trait and the paper's [`LinearSpringDashpot`]
//!   (Eqs. 1–2: damping-ratio normal dashpot with no attraction, tangential spring with
//!   history and the Coulomb cap μ k_n δ_n); [`HertzMindlin`], [`PairTable`] (a law per
//!   species pair), rolling resistance ([`ConstantRollingTorque`],
//!   [`ElasticPlasticRolling`]); single-contact evaluation for tests.
//! * [`geometry`]: [`FreeSpace`], [`Drum`] with [`Periodic`] or [`Capped`] ends and
//!   [`LifterDrum`]; the periodic wrap and minimum image.
//! * [`neighbour`]: cell list + Verlet skin, half pair list in CSR form.
//! * [`integrator`]: [`AdamsBashforth3`] (the paper's scheme), [`VelocityVerlet`] and
//!   [`SymplecticEuler`].
//! * [`simulation`]: [`SimulationBuilder`] → [`Simulation`], observers.
//! * [`measure`]: bed angle, surface speed and other bulk read-outs.
//! * [`dispersion`]: axial MSD, drift-corrected variance and D_ax (Eqs. 3–4); the drift of a
//!   periodic bed read as a random walk.
//! * [`mixing`]: Lacey index, radial segregation and axial profiles of a species mix.
//! * [`network`]: the contact network (force chains), found from the particles alone.
//! * [`checkpoint`]: versioned checkpoints; a restart is bitwise identical.
//! * [`vtk`]: ParaView output. [`scene`]: TOML scene files. [`io`]: LAMMPS/LIGGGHTS data files.
//! * [`fs`]: atomic file writes (every file this crate writes is complete or absent).
//! * [`error`]: the one [`Error`] type. [`math`]: the nalgebra aliases (`Vec3`).
//! * `mpi` (with the `mpi` cargo feature): slabs along z over MPI ranks, the same bits as
//!   one process.
//!
//! ## Example
//! ```
//! use drumdem::prelude::*;
//!
//! // A small periodic drum at 10 rpm with the Table 1 law.
//! let mut sim = SimulationBuilder::new()
//!     .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
//!     .fill(Fill::lattice(200))
//!     .seed(7)
//!     .threads(1)
//!     .build()?;
//! sim.run_steps(100)?;
//! assert_eq!(sim.particles().len(), 200);
//! println!("KE = {:.3e} J", sim.particles().kinetic_energy());
//! # Ok::<(), drumdem::Error>(())
//! ```
#![warn(missing_docs)]
#![deny(unsafe_code)]

pub mod checkpoint;
pub mod contact;
pub mod dispersion;
mod engine;
pub mod error;
pub mod fs;
pub mod geometry;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod integrator;
pub mod io;
pub mod limits;
pub mod math;
pub mod measure;
pub mod mixing;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod neighbour;
pub mod network;
pub mod particles;
pub mod rigid;
pub mod scene;
pub mod simulation;
pub mod vtk;

pub use contact::{
    Body, CollisionScale, ConstantRollingTorque, ContactLaw, CoulombCap, ElasticPlasticRolling, HertzMindlin,
    Kinematics, LinearSpringDashpot, Material, PairForces, PairTable, TangentialUpdate,
};
pub use error::{Error, Result};
pub use geometry::{
    Capped, Drum, Ends, FreeSpace, Geometry, LifterDrum, Lifters, MinImage, Periodic, SurfaceMesh, Wall, WallClock,
    WallContact, WallId, rpm,
};
pub use integrator::{AdamsBashforth3, ForceField, Integrator, SymplecticEuler, VelocityVerlet};
pub use math::{Vec3, vec3};
pub use particles::{Arrangement, Fill, ParticleInit, Particles, SizeDistribution, Species};
pub use simulation::{
    AnySimulation, CheckpointSource, Frame, Observer, ObserverId, OutputFailure, Settling, Simulation,
    SimulationBuilder, StageTimes,
};

/// The engine's batched kernels, for the crate's own benchmarks (cargo feature `internals`).
/// Not a stable API: anything here may change in any release.
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod internals {
    pub use crate::engine::{BatchForces, ContactBatch, LANES, Lanes, WallBatch, contact_batch, touching, wall_batch};
}

/// The README's code, compiled as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// The user guide's code, compiled as a doctest.
#[doc = include_str!("../docs/user-guide.md")]
#[cfg(doctest)]
pub struct UserGuideDoctests;

/// Everything a typical user needs, in one import.
pub mod prelude {
    pub use crate::contact::{
        Body, CollisionScale, ConstantRollingTorque, ContactLaw, CoulombCap, ElasticPlasticRolling, HertzMindlin,
        Kinematics, LinearSpringDashpot, Material, PairTable, TangentialUpdate,
    };
    pub use crate::error::Error;
    pub use crate::geometry::{Capped, Drum, FreeSpace, Geometry, LifterDrum, Lifters, Periodic, rpm};
    pub use crate::integrator::{AdamsBashforth3, Integrator, SymplecticEuler, VelocityVerlet};
    pub use crate::math::{Vec3, vec3};
    pub use crate::measure::bed_angle_degrees;
    pub use crate::particles::{Fill, ParticleInit, Particles, SizeDistribution, Species};
    pub use crate::simulation::{AnySimulation, Frame, Observer, Simulation, SimulationBuilder};
}
