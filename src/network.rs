//! The contact network: every pair of touching particles and the normal force between them,
//! what force-chain pictures draw ([`crate::vtk::write_contacts`],
//! [`crate::vtk::VtkOutput::with_contacts`]).
//!
//! Found from the particles alone (a cell grid over the centres, the periodic minimum image
//! across the seam), so it needs neither the engine's pair list nor its histories: the
//! normal force is the law's at the current overlap and normal approach speed, the force
//! that a contact with no tangential history yet would have along the normal. For a linear
//! or Hertzian law that is the simulated normal force exactly (the tangential spring does
//! not act along the normal).

use std::collections::HashMap;

use crate::contact::{Body, ContactLaw, evaluate_pair};
use crate::geometry::Geometry;
use crate::math::Vec3;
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
    let n = p.len();
    let r_max = p.radii().iter().copied().fold(0.0, f64::max);
    if n < 2 || r_max.is_nan() || r_max <= 0.0 {
        return Vec::new();
    }
    let cell = 2.0 * r_max;
    let x = p.positions();
    // Along a periodic axis the cells close on themselves.
    let period = geometry.period().filter(|&l| l >= 3.0 * cell);
    let nz = period.map(|l| (l / cell).floor() as i64);
    let key = |v: &Vec3| -> [i64; 3] {
        let mut k = [(v.x / cell).floor() as i64, (v.y / cell).floor() as i64, (v.z / cell).floor() as i64];
        if let Some(nz) = nz {
            k[2] = k[2].rem_euclid(nz);
        }
        k
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, v) in x.iter().enumerate() {
        grid.entry(key(v)).or_default().push(i as u32);
    }
    let body = |i: usize, position: Vec3| Body {
        position,
        velocity: p.velocities()[i],
        angular_velocity: p.angular_velocities()[i],
        radius: p.radii()[i],
        mass: p.masses()[i],
        species: p.species()[i],
    };
    let mut out = Vec::new();
    let mut near: Vec<u32> = Vec::new();
    for i in 0..n {
        let k = key(&x[i]);
        near.clear();
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let mut c = [k[0] + dx, k[1] + dy, k[2] + dz];
                    if let Some(nz) = nz {
                        c[2] = c[2].rem_euclid(nz);
                    }
                    if let Some(list) = grid.get(&c) {
                        near.extend(list.iter().copied().filter(|&j| j as usize > i));
                    }
                }
            }
        }
        // A short period (fewer than 3 cells) is searched whole.
        if period.is_none() && geometry.period().is_some() {
            near.clear();
            near.extend((i + 1..n).map(|j| j as u32));
        }
        near.sort_unstable();
        near.dedup();
        for &j in &near {
            let j = j as usize;
            let d = geometry.min_image(x[i] - x[j]);
            let reach = p.radii()[i] + p.radii()[j];
            if d.norm_squared() >= reach * reach {
                continue;
            }
            let (a, b) = (body(i, x[i]), body(j, x[i] - d));
            let f = evaluate_pair(law, &a, &b, &mut L::History::default(), 0.0);
            let normal = d / d.norm();
            out.push(ContactLine {
                i: i as u32,
                j: j as u32,
                branch: -d,
                overlap: f.overlap,
                normal_force: f.force_i.dot(&normal),
            });
        }
    }
    out
}
