//! A particle's initial state, size distributions and species.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Uniform};

use crate::error::{Error, Result, check_positive};
use crate::math::{Quat, Vec3};
use crate::particles::clump::ClumpTemplate;

/// One particle's initial state, for scenes built particle by particle.
///
/// Built with [`ParticleInit::at_rest`] and the `with_*` methods (the struct grows, so it
/// cannot be written as a literal outside the crate).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ParticleInit {
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Species, an index into the builder's species ([`crate::SimulationBuilder::species`];
    /// 0, the default, in a one-species scene).
    pub species: u16,
    /// Density of this particle, kg/m³, in place of its species' density (`None`, the
    /// default: the species' density). What a LAMMPS data file's per-atom density gives.
    pub density: Option<f64>,
    /// For a grain of a shaped species ([`Species::with_shape`]): its orientation, the
    /// template's principal frame to space; `None` (the default): uniformly random, drawn
    /// from the builder's seed.
    pub orientation: Option<Quat>,
}

impl ParticleInit {
    /// A particle at rest at `position` (m) with radius `radius` (m), species 0.
    pub fn at_rest(position: Vec3, radius: f64) -> Self {
        ParticleInit {
            position,
            velocity: Vec3::zeros(),
            angular_velocity: Vec3::zeros(),
            radius,
            species: 0,
            density: None,
            orientation: None,
        }
    }
    /// The same particle of species `species`.
    pub fn with_species(mut self, species: u16) -> Self {
        self.species = species;
        self
    }
    /// The same particle with its own density `rho` (kg/m³), in place of its species'.
    pub fn with_density(mut self, rho: f64) -> Self {
        self.density = Some(rho);
        self
    }
    /// The orientation of a clump grain (see [`ParticleInit::orientation`]).
    pub fn with_orientation(mut self, orientation: Quat) -> Self {
        self.orientation = Some(orientation);
        self
    }
    /// The same particle moving at `velocity` (m/s).
    pub fn with_velocity(mut self, velocity: Vec3) -> Self {
        self.velocity = velocity;
        self
    }
    /// The same particle spinning at `angular_velocity` (rad/s).
    pub fn with_angular_velocity(mut self, angular_velocity: Vec3) -> Self {
        self.angular_velocity = angular_velocity;
        self
    }
}

/// Particle diameters: uniform in `[min, max]` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SizeDistribution {
    /// Smallest diameter, m.
    pub min_diameter: f64,
    /// Largest diameter, m.
    pub max_diameter: f64,
}

impl SizeDistribution {
    /// Table 1: 3 mm nominal, ±5 % (uniform in [2.85, 3.15] mm).
    pub fn table1() -> Self {
        Self::uniform_spread(3e-3, 0.05)
    }
    /// Uniform in `nominal · [1 − spread, 1 + spread]` (m).
    pub fn uniform_spread(nominal: f64, spread: f64) -> Self {
        SizeDistribution { min_diameter: nominal * (1.0 - spread), max_diameter: nominal * (1.0 + spread) }
    }
    /// All particles of one diameter (m).
    pub fn monodisperse(diameter: f64) -> Self {
        SizeDistribution { min_diameter: diameter, max_diameter: diameter }
    }
    pub(crate) fn validate(&self) -> Result<()> {
        check_positive("minimum diameter", self.min_diameter)?;
        check_positive("maximum diameter", self.max_diameter)?;
        if self.max_diameter < self.min_diameter {
            return Err(Error::OutOfLimit {
                name: "maximum diameter (m)",
                value: self.max_diameter,
                range: format!(
                    "[minimum diameter, inf) = [{}, inf) m: the diameters given are min {} m, max {} m",
                    self.min_diameter, self.min_diameter, self.max_diameter
                ),
            });
        }
        Ok(())
    }
    pub(super) fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        if self.max_diameter > self.min_diameter {
            Uniform::new_inclusive(self.min_diameter, self.max_diameter).expect("validated range").sample(rng)
        } else {
            self.min_diameter
        }
    }
}

/// A kind of particle: its density and size distribution, and its share of a lattice fill.
///
/// Species are numbered 0, 1, … in the order given to
/// [`crate::SimulationBuilder::species`]; a particle's species is stored with it (checkpoints,
/// ParaView frames) and is what a contact-law table reads ([`crate::contact::PairTable`]).
///
/// ```
/// use drumdem::prelude::*;
/// // A 50/50 mixture by volume of 2 mm and 4 mm glass beads.
/// let small = Species::new("small", 2500.0, SizeDistribution::monodisperse(2e-3)).volume_fraction(0.5);
/// let large = Species::new("large", 2500.0, SizeDistribution::monodisperse(4e-3)).volume_fraction(0.5);
/// let sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.04, 0.04, rpm(10.0)))
///     .species(small)
///     .species(large)
///     .fill(Fill::lattice(400))
///     .dt(5e-6) // the 2 mm beads' collision time is 2.3e-4 s
///     .threads(1)
///     .build()?;
/// let p = sim.particles();
/// let n_small = p.species().iter().filter(|&&s| s == 0).count();
/// assert!(n_small > 300); // 8 small beads per large one for equal volumes
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Species {
    /// Name, for messages and output.
    pub name: String,
    /// Density, kg/m³, in (0, [`crate::limits::MAX_DENSITY`]].
    pub density: f64,
    /// Diameters of this species' particles in a fill.
    pub sizes: SizeDistribution,
    /// Share of the fill's particle volume (any non-negative weights; they are normalised
    /// over the species). Default 1.
    pub volume_fraction: f64,
    /// The shape of this species' grains: `None` (the default) for spheres, or a rigid clump
    /// of spheres ([`ClumpTemplate`]), scaled for each grain so that its volume is that of
    /// the sphere of the drawn diameter (`sizes` are volume-equivalent diameters).
    pub shape: Option<ClumpTemplate>,
}

impl Species {
    /// A species of density `density` (kg/m³) and sizes `sizes`, volume fraction 1.
    pub fn new(name: impl Into<String>, density: f64, sizes: SizeDistribution) -> Self {
        Species { name: name.into(), density, sizes, volume_fraction: 1.0, shape: None }
    }

    /// Grains of this species are rigid clumps of `template`'s shape (see [`Species::shape`]).
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// use drumdem::particles::clump::ClumpTemplate;
    /// let rocks = Species::new("rock", 2500.0, SizeDistribution::monodisperse(3e-3))
    ///     .with_shape(ClumpTemplate::tetrahedron(1.0, 1.2)?);
    /// assert_eq!(rocks.shape.as_ref().map(|t| t.spheres().len()), Some(4));
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn with_shape(mut self, template: ClumpTemplate) -> Self {
        self.shape = Some(template);
        self
    }

    /// The radius of a grain's bounding sphere over its volume-equivalent radius (1 for a
    /// sphere): a fill places bounding spheres.
    pub(crate) fn bounding_factor(&self) -> f64 {
        self.shape.as_ref().map_or(1.0, |t| t.bounding_radius() / t.equivalent_radius())
    }
    /// The same species with volume-fraction weight `f` (≥ 0) in a fill.
    pub fn volume_fraction(mut self, f: f64) -> Self {
        self.volume_fraction = f;
        self
    }
    /// The mean of d³ over the size distribution, m³ (uniform in [a, b]: (b⁴ − a⁴) / 4(b − a)).
    fn mean_cube(&self) -> f64 {
        let (a, b) = (self.sizes.min_diameter, self.sizes.max_diameter);
        if b > a { (b.powi(4) - a.powi(4)) / (4.0 * (b - a)) } else { a * a * a }
    }
    /// Checks the species numbered `index`.
    pub(crate) fn validate(&self, index: usize) -> Result<()> {
        let who = format!("{index} \"{}\"", self.name);
        let bad = |field: &'static str, value: f64, range: &str| Error::InvalidSpecies {
            species: who.clone(),
            field,
            value,
            range: range.to_string(),
        };
        if !(self.density.is_finite() && self.density > 0.0 && self.density <= crate::limits::MAX_DENSITY) {
            return Err(bad("density (kg/m³)", self.density, "(0, 1e6] kg/m³"));
        }
        if !(self.volume_fraction.is_finite() && self.volume_fraction >= 0.0) {
            return Err(bad("volume fraction", self.volume_fraction, "[0, inf)"));
        }
        self.sizes.validate().map_err(|e| match e {
            Error::NotPositive { name, value } | Error::NotFinite { name, value } => bad(name, value, "(0, inf) m"),
            Error::OutOfLimit { name, value, range } => bad(name, value, &range),
            e => e,
        })
    }
}

/// Number probabilities of the species in a fill: the volume fractions divided by each
/// species' mean particle volume, normalised; cumulative.
pub(super) fn species_cdf(species: &[Species]) -> Result<Vec<f64>> {
    let w: Vec<f64> = species.iter().map(|s| s.volume_fraction / s.mean_cube()).collect();
    let total: f64 = w.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return Err(Error::OutOfRange {
            name: "sum of the species' volume fractions",
            value: species.iter().map(|s| s.volume_fraction).sum(),
            range: "(0, inf): at least one species must have a positive volume fraction",
        });
    }
    let mut acc = 0.0;
    Ok(w.iter()
        .map(|x| {
            acc += x / total;
            acc
        })
        .collect())
}
