//! The contact network: every pair of touching particles and the force between them, what
//! force-chain pictures draw ([`crate::vtk::write_contacts`],
//! [`crate::vtk::VtkOutput::with_contacts`]).
//!
//! Two sources. [`AppliedContacts`] are **the forces a step applied**: recorded by the force
//! pass itself while [`crate::Simulation::record_contacts`] is on, normal and tangential
//! parts, particle pairs and wall (shell, end plate, lifter) contacts alike; summed per
//! particle they are its contact force, to the bit. [`contact_network`] is found from the
//! particles alone (the crate's cell list with no skin, the periodic minimum
//! image across the seam), so it needs neither the engine's pair list nor its histories: the
//! normal force is the law's at the current overlap and normal approach speed, the force
//! that a contact with no tangential history yet would have along the normal. For a linear
//! or Hertzian law that is the simulated normal force exactly (the tangential spring does
//! not act along the normal).

use crate::contact::{Body, ContactLaw, evaluate_pair};
use crate::geometry::Geometry;
use crate::math::Vec3;
use crate::neighbour::NeighbourList;
use crate::particles::Particles;

/// One contact between two particles.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ContactLine {
    /// Index of the first particle (the lower index).
    pub i: u32,
    /// Index of the second particle.
    pub j: u32,
    /// From the first centre to the second (minimum image), m.
    pub branch: Vec3,
    /// Overlap, m (> 0).
    pub overlap: f64,
    /// Normal force, N: positive when the particles push apart (a cohesionless law's
    /// damping can make it pull, slightly, as they separate).
    pub normal_force: f64,
    /// The whole force on the first particle from the second, N (the second gets its
    /// negative): `normal_force` along the normal plus `tangential_force`.
    pub force: Vec3,
    /// The force's part perpendicular to the branch, N (friction and tangential damping).
    pub tangential_force: Vec3,
}

/// One contact of a particle with a wall of the geometry (the shell, an end plate, a lifter
/// face or edge).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct WallLine {
    /// Index of the particle.
    pub i: u32,
    /// The wall's name ([`crate::geometry::Wall`]'s, e.g. `shell`, `lifter 2 face`).
    pub wall: String,
    /// The contact point, m: from the particle's centre along the wall's normal by the
    /// radius less half the overlap (the middle of the overlap).
    pub point: Vec3,
    /// Unit normal from the wall into the particle.
    pub normal: Vec3,
    /// Overlap, m (> 0).
    pub overlap: f64,
    /// Normal force, N, positive when the wall pushes the particle away.
    pub normal_force: f64,
    /// The whole force on the particle from the wall, N.
    pub force: Vec3,
    /// The force's part along the wall, N.
    pub tangential_force: Vec3,
}

/// The contacts of one force evaluation, with the forces it applied
/// ([`crate::Simulation::applied_contacts`]). Pairs in ascending pair order, walls by
/// particle and then in the geometry's order, as the pass summed them.
#[derive(Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct AppliedContacts {
    /// Start time of the step whose force pass this was, s (where the walls stood: the
    /// lifters at that step's shell angle).
    pub time: f64,
    /// Particle pairs; `branch` is the one the force pass saw.
    pub pairs: Vec<ContactLine>,
    /// Wall contacts.
    pub walls: Vec<WallLine>,
}

/// A force split along unit normal `n`: (normal part as a number, tangential part).
pub(crate) fn split(force: Vec3, n: Vec3) -> (f64, Vec3) {
    let fn_ = force.dot(&n);
    (fn_, force - n * fn_)
}

/// Every pair of particles of `p` that overlap, in order of (i, j), with the normal force
/// `law` gives them; `geometry` supplies the minimum image.
///
/// ```
/// use drumdem::network::contact_network;
/// use drumdem::prelude::*;
///
/// let law = LinearSpringDashpot::table1();
/// let sim = SimulationBuilder::new()
///     .geometry(FreeSpace)
///     .gravity(Vec3::zeros())
///     .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0), 1.5e-3))
///     .add_particle(ParticleInit::at_rest(vec3(2.9e-3, 0.0, 0.0), 1.5e-3))
///     .add_particle(ParticleInit::at_rest(vec3(0.0, 5e-3, 0.0), 1.5e-3))
///     .threads(1)
///     .build()?;
/// let net = contact_network(sim.particles(), &law, &FreeSpace);
/// assert_eq!(net.len(), 1);
/// assert!((net[0].normal_force - law.kn * 1e-4).abs() < 1e-12);
/// # Ok::<(), drumdem::Error>(())
/// ```
pub fn contact_network<L: ContactLaw, G: Geometry>(p: &Particles, law: &L, geometry: &G) -> Vec<ContactLine> {
    // The simulation's own cell list with no skin: exactly the pairs closer than the sum of
    // their radii, in (i, j) order, the minimum image across a periodic seam.
    let mut list = NeighbourList::new(0.0);
    list.rebuild(geometry, p.positions(), p.positions(), p.radii(), &mut Vec::<()>::new());
    let body = |i: usize, position: Vec3| Body {
        position,
        velocity: p.velocities()[i],
        angular_velocity: p.angular_velocities()[i],
        radius: p.radii()[i],
        mass: p.masses()[i],
        species: p.species()[i],
    };
    list.pairs()
        .map(|(i, j)| {
            let (i, j) = (i as usize, j as usize);
            let x = p.positions();
            let d = geometry.min_image(x[i] - x[j]);
            let f = evaluate_pair(law, &body(i, x[i]), &body(j, x[i] - d), &mut L::History::default(), 0.0);
            let (normal_force, tangential_force) = split(f.force_i, d / d.norm());
            ContactLine {
                i: i as u32,
                j: j as u32,
                branch: -d,
                overlap: f.overlap,
                normal_force,
                force: f.force_i,
                tangential_force,
            }
        })
        .collect()
}
