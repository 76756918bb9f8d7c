//! Particle storage (struct of arrays), size distributions and the initial state.
//!
//! Particles are solid spheres. Index `i` addresses every array; the stable id of the
//! particle at index `i` is `ids()[i]` and never changes during a run.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Uniform};

use crate::error::{Error, Result, check_finite, check_positive};
use crate::geometry::Geometry;
use crate::math::Vec3;

/// The per-particle columns, one line each, in the order a checkpoint stores them: the one
/// place to add per-particle data (a species, a temperature). A column declared here is
/// stored in [`Particles`], filled from each [`ParticleInit`] by its initialiser (a closure of
/// the init, its mass, its moment of inertia and its index), moved with its particle at every
/// spatial sort ([`Particles::permute`]), saved and restored by checkpoints
/// ([`Particles::save_columns`], [`Particles::load_columns`]) and, when it names a ParaView
/// array, written to every particle frame ([`Particles::vtk_columns`]). `since` is the
/// checkpoint format version that introduced the column: a new column goes last, bumps
/// `checkpoint::VERSION` and names it here, and reads as its type's default from older files.
macro_rules! particle_columns {
    ($(
        $(#[$doc:meta])*
        $name:ident: $ty:ty = $init:expr, vtk: $vtk:expr, since: $since:expr;
    )*) => {
        /// Struct-of-arrays storage of the particles' state.
        ///
        /// The axial coordinate of `positions` is wrapped into the periodic cell for periodic
        /// drums; `images` counts the crossings, so the unwrapped coordinate is
        /// `z + image · L` ([`Particles::unwrapped_position`]).
        #[derive(Debug, Clone, PartialEq)]
        pub struct Particles {
            $($(#[$doc])* pub(crate) $name: Vec<$ty>,)*
            pub(crate) period: Option<f64>,
        }

        impl Particles {
            /// No particles, room for `n`.
            fn with_capacity(n: usize, period: Option<f64>) -> Self {
                Particles { $($name: Vec::with_capacity(n),)* period }
            }

            /// Appends one particle: every column from its initialiser.
            fn push_init(&mut self, q: &ParticleInit, mass: f64, inertia: f64, index: usize) {
                $(
                    let init: fn(&ParticleInit, f64, f64, usize) -> $ty = $init;
                    self.$name.push(init(q, mass, inertia, index));
                )*
            }

            /// Reorders every column so that the particle at index `k` is the one that was
            /// at `order[k]`.
            pub(crate) fn permute(&mut self, order: &[u32]) {
                debug_assert_eq!(order.len(), self.len());
                $(permute_vec(&mut self.$name, order);)*
            }

            /// The particles at `idx`, in that order (every column).
            #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
            pub(crate) fn select(&self, idx: &[u32]) -> Self {
                Particles { $($name: idx.iter().map(|&i| self.$name[i as usize]).collect(),)* period: self.period }
            }

            /// Appends `other`'s particles (every column).
            #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
            pub(crate) fn append(&mut self, other: &Self) {
                $(self.$name.extend_from_slice(&other.$name);)*
            }

            /// Bytes per particle of every column together (the memory estimate's).
            pub(crate) const COLUMN_BYTES: usize = 0 $(+ std::mem::size_of::<$ty>())*;

            /// Writes every column, in declaration order.
            pub(crate) fn save_columns(&self, w: &mut crate::checkpoint::Writer) {
                $(Column::save(&self.$name, w);)*
            }

            /// Reads every column of `n` particles, in declaration order; a column newer
            /// than the file's format version reads as its type's default (species 0).
            pub(crate) fn load_columns(
                r: &mut crate::checkpoint::Reader<'_>,
                n: usize,
                period: Option<f64>,
            ) -> Result<Self> {
                $(
                    let $name = if r.version() >= $since {
                        Column::load(r, n, stringify!($name))?
                    } else {
                        vec![<$ty>::default(); n]
                    };
                )*
                Ok(Particles { $($name,)* period })
            }

            /// The columns written to ParaView frames, with their array names.
            pub(crate) fn vtk_columns(&self) -> Vec<(&'static str, VtkArray)> {
                let mut out = Vec::new();
                $(
                    let name: Option<&'static str> = $vtk;
                    if let Some(name) = name {
                        out.push((name, Column::vtk(&self.$name)));
                    }
                )*
                out
            }
        }
    };
}

particle_columns! {
    /// Stable ids, 0.. in the order the particles were given.
    ids: u32 = |_, _, _, k| k as u32, vtk: Some("id"), since: 1;
    /// Centres, m.
    positions: Vec3 = |q, _, _, _| q.position, vtk: None, since: 1;
    /// Velocities, m/s.
    velocities: Vec3 = |q, _, _, _| q.velocity, vtk: Some("velocity"), since: 1;
    /// Angular velocities, rad/s.
    angular_velocities: Vec3 = |q, _, _, _| q.angular_velocity, vtk: Some("angular_velocity"), since: 1;
    /// Radii, m.
    radii: f64 = |q, _, _, _| q.radius, vtk: Some("radius"), since: 1;
    /// Masses, kg.
    masses: f64 = |_, m, _, _| m, vtk: Some("mass"), since: 1;
    /// 1 / mass, 1/kg.
    inv_masses: f64 = |_, m, _, _| 1.0 / m, vtk: None, since: 1;
    /// 1 / moment of inertia, 1/(kg m²).
    inv_inertias: f64 = |_, _, i, _| 1.0 / i, vtk: None, since: 1;
    /// Periodic image counts.
    images: i32 = |_, _, _, _| 0, vtk: None, since: 1;
    /// Forces of the last evaluation, N.
    forces: Vec3 = |_, _, _, _| Vec3::zeros(), vtk: Some("force"), since: 1;
    /// Torques of the last evaluation, N m.
    torques: Vec3 = |_, _, _, _| Vec3::zeros(), vtk: Some("torque"), since: 1;
    /// Species, an index into the scene's species (0 in a one-species scene).
    species: u16 = |q, _, _, _| q.species, vtk: Some("species"), since: 3;
}

/// One column as a ParaView array.
pub(crate) enum VtkArray {
    /// Values, components per particle.
    F64(Vec<f64>, usize),
    /// Unsigned integers, one per particle.
    U32(Vec<u32>),
}

/// A value type a per-particle column holds: how it is checkpointed and written to ParaView.
pub(crate) trait Column: Copy + Send + Sync + Sized {
    fn save(v: &[Self], w: &mut crate::checkpoint::Writer);
    fn load(r: &mut crate::checkpoint::Reader<'_>, n: usize, what: &str) -> Result<Vec<Self>>;
    fn vtk(v: &[Self]) -> VtkArray;
}

impl Column for Vec3 {
    fn save(v: &[Self], w: &mut crate::checkpoint::Writer) {
        w.vecs(v)
    }
    fn load(r: &mut crate::checkpoint::Reader<'_>, n: usize, what: &str) -> Result<Vec<Self>> {
        r.vecs(Some(n), what)
    }
    fn vtk(v: &[Self]) -> VtkArray {
        VtkArray::F64(v.iter().flat_map(|x| [x.x, x.y, x.z]).collect(), 3)
    }
}

impl Column for f64 {
    fn save(v: &[Self], w: &mut crate::checkpoint::Writer) {
        w.f64s(v)
    }
    fn load(r: &mut crate::checkpoint::Reader<'_>, n: usize, what: &str) -> Result<Vec<Self>> {
        r.f64s(Some(n), what)
    }
    fn vtk(v: &[Self]) -> VtkArray {
        VtkArray::F64(v.to_vec(), 1)
    }
}

impl Column for u32 {
    fn save(v: &[Self], w: &mut crate::checkpoint::Writer) {
        w.u32s(v)
    }
    fn load(r: &mut crate::checkpoint::Reader<'_>, n: usize, what: &str) -> Result<Vec<Self>> {
        r.u32s(Some(n), what)
    }
    fn vtk(v: &[Self]) -> VtkArray {
        VtkArray::U32(v.to_vec())
    }
}

impl Column for u16 {
    fn save(v: &[Self], w: &mut crate::checkpoint::Writer) {
        w.u32s_from(v.len(), v.iter().map(|&x| u32::from(x)))
    }
    fn load(r: &mut crate::checkpoint::Reader<'_>, n: usize, what: &str) -> Result<Vec<Self>> {
        r.u32s(Some(n), what)?
            .into_iter()
            .map(|x| u16::try_from(x).map_err(|_| Error::checkpoint(format!("{what}: value {x} is above 65535"))))
            .collect()
    }
    fn vtk(v: &[Self]) -> VtkArray {
        VtkArray::U32(v.iter().map(|&x| u32::from(x)).collect())
    }
}

impl Column for i32 {
    fn save(v: &[Self], w: &mut crate::checkpoint::Writer) {
        w.i32s(v)
    }
    fn load(r: &mut crate::checkpoint::Reader<'_>, n: usize, what: &str) -> Result<Vec<Self>> {
        r.i32s(Some(n), what)
    }
    fn vtk(v: &[Self]) -> VtkArray {
        VtkArray::F64(v.iter().map(|&x| x as f64).collect(), 1)
    }
}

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
    fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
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
    /// Density, kg/m³, in (0, [`crate::scene::MAX_DENSITY`]].
    pub density: f64,
    /// Diameters of this species' particles in a fill.
    pub sizes: SizeDistribution,
    /// Share of the fill's particle volume (any non-negative weights; they are normalised
    /// over the species). Default 1.
    pub volume_fraction: f64,
}

impl Species {
    /// A species of density `density` (kg/m³) and sizes `sizes`, volume fraction 1.
    pub fn new(name: impl Into<String>, density: f64, sizes: SizeDistribution) -> Self {
        Species { name: name.into(), density, sizes, volume_fraction: 1.0 }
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
        if !(self.density.is_finite() && self.density > 0.0 && self.density <= crate::scene::MAX_DENSITY) {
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
fn species_cdf(species: &[Species]) -> Result<Vec<f64>> {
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

/// How a [`Fill`] places its particles.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Arrangement {
    /// The paper's regular lattice: the lowest sites of a cubic lattice of spacing
    /// [`Fill::spacing`].
    Lattice,
    /// A random loose fill (random sequential addition): centres drawn uniformly in `region`
    /// (m; `None` for the container's bounds), largest particles first, each kept only where
    /// it touches neither a wall nor a particle already placed. Such fills reach about 30 %
    /// solid fraction; the particles then fall and settle (a poured bed, see
    /// [`crate::Simulation::settle`]).
    Random {
        /// Where centres are drawn, m; must lie within the container's bounds.
        region: Option<crate::geometry::Aabb>,
    },
}

/// A fill of `count` particles: the paper's lattice in the lower part of the container
/// ([`Fill::lattice`]) or a random loose fill that falls and settles ([`Fill::poured`]);
/// sizes from the size distribution, random velocities with zero net momentum.
///
/// ```
/// use drumdem::prelude::*;
///
/// // 150 particles poured into a still drum, then left to settle.
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::periodic(0.03, 0.012, 0.0))
///     .fill(Fill::poured(150))
///     .threads(1)
///     .build()?;
/// let settling = sim.settle(2.0, 1e-5)?;
/// assert!(settling.settled, "{settling:?}");
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Fill {
    /// Number of particles.
    pub count: usize,
    /// Lattice spacing, m; `None` uses 1.05 × the largest diameter (3.3 mm for Table 1).
    /// Unused by a random fill.
    pub spacing: Option<f64>,
    /// Each velocity component is drawn uniformly in `[−speed, speed]` (m/s) before the
    /// mean momentum is removed.
    pub speed: f64,
    /// Lattice or random.
    pub arrangement: Arrangement,
}

impl Fill {
    /// `count` particles on the lattice, default spacing, random speeds up to 0.05 m/s per
    /// component.
    pub fn lattice(count: usize) -> Self {
        Fill { count, spacing: None, speed: 0.05, arrangement: Arrangement::Lattice }
    }
    /// Table 1: 11 220 particles.
    pub fn table1() -> Self {
        Self::lattice(11_220)
    }
    /// `count` particles at random, not overlapping, anywhere in the container, at rest:
    /// they fall and settle ([`Arrangement::Random`]).
    pub fn poured(count: usize) -> Self {
        Fill { count, spacing: None, speed: 0.0, arrangement: Arrangement::Random { region: None } }
    }
    /// The same fill with each velocity component drawn in `[−speed, speed]` (m/s).
    pub fn with_speed(mut self, speed: f64) -> Self {
        self.speed = speed;
        self
    }
    /// The same fill on a lattice of `spacing` (m) instead of 1.05 × the largest diameter.
    pub fn with_spacing(mut self, spacing: f64) -> Self {
        self.spacing = Some(spacing);
        self
    }
    /// The same random fill drawn in `region` (m) only, which must lie within the
    /// container's bounds (a region above the bed to pour from).
    pub fn in_region(mut self, region: crate::geometry::Aabb) -> Self {
        self.arrangement = Arrangement::Random { region: Some(region) };
        self
    }
}

/// Mass (kg) of a sphere of radius `r` (m) and density `rho` (kg/m³).
pub fn sphere_mass(rho: f64, r: f64) -> f64 {
    rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

impl Particles {
    /// Builds storage from explicit initial states; ids are `0..`. `densities[k]` is the
    /// density of species k (kg/m³); a particle with its own density may be of a species
    /// beyond them.
    pub(crate) fn from_inits(inits: &[ParticleInit], densities: &[f64], period: Option<f64>) -> Result<Self> {
        let n = inits.len();
        let mut p = Particles::with_capacity(n, period);
        for (k, q) in inits.iter().enumerate() {
            let id = k as u32;
            let bad = |field: &'static str, value: f64, range: &str| Error::InvalidParticle {
                id,
                field,
                value,
                range: range.to_string(),
            };
            if !(q.radius.is_finite() && q.radius > 0.0) {
                return Err(bad("radius", q.radius, "(0, inf) m"));
            }
            // u16::MAX marks a wall in a contact (Kinematics::WALL_SPECIES): a particle of
            // that species would meet others as a wall, and its checkpoint would not restore.
            if q.species == crate::contact::Kinematics::WALL_SPECIES {
                return Err(bad("species", f64::from(q.species), "[0, 65534] (65535 marks a wall)"));
            }
            let density = match (q.density, densities.get(usize::from(q.species))) {
                (Some(rho), _) => {
                    if !(rho.is_finite() && rho > 0.0 && rho <= crate::scene::MAX_DENSITY) {
                        return Err(bad("density (kg/m³)", rho, "(0, 1e6] kg/m³"));
                    }
                    rho
                }
                (None, Some(&rho)) => rho,
                (None, None) => {
                    return Err(Error::UnknownSpecies {
                        id,
                        species: q.species,
                        what: "defined in the builder, and the particle has no density of its own",
                        last: densities.len() as i64 - 1,
                    });
                }
            };
            // Radius and density must give a finite, positive mass and moment of inertia.
            let m = sphere_mass(density, q.radius);
            let inertia = 0.4 * m * q.radius * q.radius;
            for (name, v) in [("mass", m), ("moment of inertia", inertia)] {
                if !(v.is_finite() && v > 0.0 && (1.0 / v).is_finite()) {
                    return Err(bad(name, v, "(0, inf) with a finite inverse: change the radius or the density"));
                }
            }
            for (name, v) in
                [("position", &q.position), ("velocity", &q.velocity), ("angular velocity", &q.angular_velocity)]
            {
                if let Some(c) = v.iter().copied().find(|c| !c.is_finite()) {
                    return Err(bad(name, c, "finite numbers"));
                }
            }
            // The periodic image count is an i32: a centre a billion periods out is refused.
            if let Some(l) = period
                && (q.position.z / l).abs() >= 1e9
            {
                return Err(bad("axial position / period", q.position.z / l, "(-1e9, 1e9)"));
            }
            p.push_init(q, m, inertia, k);
        }
        Ok(p)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.ids.len()
    }
    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
    /// Stable ids, by index.
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }
    /// Centres, m (axial coordinate wrapped into the cell when periodic).
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }
    /// Velocities, m/s.
    pub fn velocities(&self) -> &[Vec3] {
        &self.velocities
    }
    /// Angular velocities, rad/s.
    pub fn angular_velocities(&self) -> &[Vec3] {
        &self.angular_velocities
    }
    /// Radii, m.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }
    /// Masses, kg.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }
    /// Species, by index (0 in a one-species scene).
    pub fn species(&self) -> &[u16] {
        &self.species
    }
    /// Moment of inertia of particle `i` (solid sphere, 2/5 m r²), kg m². Panics if `i` is
    /// not below [`Self::len`], as slice indexing does.
    pub fn inertia(&self, i: usize) -> f64 {
        1.0 / self.inv_inertias[i]
    }
    /// Axial image counts (periodic crossings; always 0 unless periodic).
    pub fn images(&self) -> &[i32] {
        &self.images
    }
    /// Total force (contacts + gravity) evaluated at the start of the last step, N.
    pub fn forces(&self) -> &[Vec3] {
        &self.forces
    }
    /// Total torque evaluated at the start of the last step, N m.
    pub fn torques(&self) -> &[Vec3] {
        &self.torques
    }
    /// Period along z, m, for periodic drums.
    pub fn period(&self) -> Option<f64> {
        self.period
    }
    /// Unwrapped axial coordinate of particle `i`, m. Panics if `i` is not below
    /// [`Self::len`]. Indices change when the particles are reordered at a rebuild: find a
    /// particle by id with [`Self::index_of`].
    pub fn unwrapped_z(&self, i: usize) -> f64 {
        match self.period {
            Some(l) => self.positions[i].z + self.images[i] as f64 * l,
            None => self.positions[i].z,
        }
    }
    /// Unwrapped position of particle `i`, m. Panics if `i` is not below [`Self::len`].
    pub fn unwrapped_position(&self, i: usize) -> Vec3 {
        let mut x = self.positions[i];
        x.z = self.unwrapped_z(i);
        x
    }
    /// Total kinetic energy, translational plus rotational, J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                0.5 * self.masses[i] * self.velocities[i].norm_squared()
                    + 0.5 * self.angular_velocities[i].norm_squared() / self.inv_inertias[i]
            })
            .sum()
    }
    /// Total linear momentum, kg m/s.
    pub fn momentum(&self) -> Vec3 {
        (0..self.len()).map(|i| self.velocities[i] * self.masses[i]).sum()
    }
    /// Total angular momentum about `origin` (unwrapped positions), kg m²/s.
    pub fn angular_momentum(&self, origin: &Vec3) -> Vec3 {
        (0..self.len())
            .map(|i| {
                (self.unwrapped_position(i) - origin).cross(&(self.velocities[i] * self.masses[i]))
                    + self.angular_velocities[i] / self.inv_inertias[i]
            })
            .sum()
    }
    /// Centre of mass (unwrapped positions), m.
    pub fn center_of_mass(&self) -> Vec3 {
        let m: f64 = self.masses.iter().sum();
        (0..self.len()).map(|i| self.unwrapped_position(i) * self.masses[i]).sum::<Vec3>() / m
    }
    /// Index of the particle with stable id `id`.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.ids.iter().position(|&x| x == id)
    }
}

/// Reorders `v` so that `v_new[k] = v_old[order[k]]` (in parallel; the result does not
/// depend on the thread count).
pub(crate) fn permute_vec<T: Copy + Send + Sync>(v: &mut [T], order: &[u32]) {
    permute_chunks(v, order, 1);
}

/// Reorders `v`, `chunk` values per particle, so that chunk `k` becomes the old chunk
/// `order[k]` (`order` a permutation of `0..v.len() / chunk`).
///
/// In place, following the permutation's cycles, with a bitmap of the chunks done: a spatial
/// sort at every neighbour rebuild reorders every column, and a new vector per column each
/// time leaves the allocator's heap fragmented, so that the resident memory grew to about
/// twice what the simulation holds (1195 B against 629 B per particle at 179 520
/// particles, `examples/throughput --scale 16`).
pub(crate) fn permute_chunks<T: Copy>(v: &mut [T], order: &[u32], chunk: usize) {
    let n = order.len();
    debug_assert_eq!(v.len(), n * chunk);
    let mut done = vec![0u64; n.div_ceil(64)];
    let mut held: Vec<T> = Vec::with_capacity(chunk);
    for start in 0..n {
        if done[start / 64] & (1 << (start % 64)) != 0 {
            continue;
        }
        // new[j] = old[order[j]] along the cycle through `start`; old[start] is held aside.
        held.clear();
        held.extend_from_slice(&v[start * chunk..(start + 1) * chunk]);
        let mut j = start;
        loop {
            done[j / 64] |= 1 << (j % 64);
            let from = order[j] as usize;
            if from == start {
                v[j * chunk..(j + 1) * chunk].copy_from_slice(&held);
                break;
            }
            v.copy_within(from * chunk..(from + 1) * chunk, j * chunk);
            j = from;
        }
    }
}

/// Lattice sites a fill may always list (about 0.5 GB of positions) ...
const MAX_LATTICE_SITES: usize = 20_000_000;
/// ... and, for larger fills, per particle placed (the simulation holds about 50 times
/// more per particle than a site takes).
const SITES_PER_PARTICLE: f64 = 8.0;
/// Lattice sites no fill may list, whatever its count (about 2.4 GB of positions): a fill of
/// more than this many particles is refused before anything is allocated.
const MAX_ENUMERATED_SITES: f64 = 1e8;

/// Tries per particle before a random fill gives up.
pub const RANDOM_FILL_TRIES: usize = 20_000;
/// Overlap tests a random fill may make in all, per particle on average (plus one
/// particle's [`RANDOM_FILL_TRIES`]; draws outside the container or on a wall do not
/// count): a fill that jams late would otherwise spend up to [`RANDOM_FILL_TRIES`] on every
/// particle left before saying so. Loose fills to 30 % solid fraction take a few per
/// particle; 1 000 on average means under 0.1 % of the free space left.
const RANDOM_FILL_MEAN_TRIES: usize = 1_000;

/// Generates a fill's initial state: lattice sites or random places in `geometry`, sizes
/// from the species, velocities uniform per component with zero net momentum.
/// Deterministic in `seed`. `before_listing` runs once the fill is known to fit, before its
/// sites or particles are allocated (the builder's memory check).
pub(crate) fn fill_particles<G: Geometry>(
    geometry: &G,
    fill: &Fill,
    species: &[Species],
    gravity: &Vec3,
    seed: u64,
    before_listing: impl FnOnce() -> Result<()>,
) -> Result<Vec<ParticleInit>> {
    match fill.arrangement {
        Arrangement::Lattice => lattice_fill(geometry, fill, species, gravity, seed, before_listing),
        Arrangement::Random { region } => random_fill(geometry, fill, species, region, seed, before_listing),
    }
}

/// The random loose fill ([`Arrangement::Random`]).
fn random_fill<G: Geometry>(
    geometry: &G,
    fill: &Fill,
    species: &[Species],
    region: Option<crate::geometry::Aabb>,
    seed: u64,
    before_listing: impl FnOnce() -> Result<()>,
) -> Result<Vec<ParticleInit>> {
    check_speed(fill)?;
    let bounds = geometry.bounds().ok_or_else(|| in_free_space(fill))?;
    let region = match region {
        None => bounds,
        Some(r) => {
            let finite = r.min.iter().chain(r.max.iter()).all(|c| c.is_finite());
            let ordered = (0..3).all(|a| r.min[a] < r.max[a]);
            let within = (0..3).all(|a| r.min[a] >= bounds.min[a] - 1e-12 && r.max[a] <= bounds.max[a] + 1e-12);
            if !(finite && ordered && within) {
                return Err(Error::OutOfLimit {
                    name: "fill region (its lowest corner's x)",
                    value: r.min.x,
                    range: format!(
                        "a box with min < max on every axis within the container's bounds, from ({}, {}, {}) to ({}, \
                         {}, {}) m; the region given runs from ({}, {}, {}) to ({}, {}, {}) m",
                        bounds.min.x,
                        bounds.min.y,
                        bounds.min.z,
                        bounds.max.x,
                        bounds.max.y,
                        bounds.max.z,
                        r.min.x,
                        r.min.y,
                        r.min.z,
                        r.max.x,
                        r.max.y,
                        r.max.z
                    ),
                });
            }
            r
        }
    };
    let d_max = max_diameter(species);
    // A fill far beyond what the region's volume can hold is refused before drawing: random
    // sequential addition jams near 38 % solid fraction.
    let extent = region.max - region.min;
    let volume = extent.x * extent.y * extent.z;
    // A container wider than f64 can span (a radius near f64::MAX) cannot be sampled.
    if !(extent.iter().all(|e| e.is_finite()) && volume.is_finite()) {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!(
                "at random: the fill region, {:e} × {:e} × {:e} m, is too large to draw places in",
                extent.x, extent.y, extent.z
            ),
        });
    }
    let cdf = if species.len() > 1 { species_cdf(species)? } else { Vec::new() };
    // Even spheres of the smallest diameter of any species could not fit: refused before
    // anything is drawn or allocated (a count of 1e12 would otherwise ask for terabytes).
    let d_min = species.iter().map(|s| s.sizes.min_diameter).fold(f64::INFINITY, f64::min);
    let least = fill.count as f64 * std::f64::consts::PI / 6.0 * d_min.powi(3);
    if least.is_nan() || least > 0.4 * volume {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!(
                "at random: even at the smallest diameter ({d_min:.3e} m) their volume {least:.3e} m³ is more than \
                 40 % of the fill region's {volume:.3e} m³ (random loose fills jam near 38 %)"
            ),
        });
    }
    // As for a lattice: no fill of more particles than any fill may list, however large
    // the container (the particles alone would take over 10 GB).
    if fill.count as f64 > MAX_ENUMERATED_SITES {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!("at random: more than {MAX_ENUMERATED_SITES:e} particles in one fill"),
        });
    }
    before_listing()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out: Vec<ParticleInit> = (0..fill.count)
        .map(|_| {
            let (k, d) = draw_species_and_size(&cdf, species, &mut rng);
            ParticleInit::at_rest(Vec3::zeros(), 0.5 * d).with_species(k)
        })
        .collect();
    let solid: f64 = out.iter().map(|q| 4.0 / 3.0 * std::f64::consts::PI * q.radius.powi(3)).sum();
    if solid.is_nan() || solid > 0.4 * volume {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!(
                "at random: their volume {solid:.3e} m³ is more than 40 % of the fill region's {volume:.3e} m³ (random \
                 loose fills jam near 38 %)"
            ),
        });
    }
    // Largest first: they are the hardest to place.
    let mut order: Vec<usize> = (0..out.len()).collect();
    order.sort_by(|&a, &b| out[b].radius.total_cmp(&out[a].radius).then(a.cmp(&b)));
    // A hash grid of cell d_max over the region, for the overlap test.
    let cell = d_max;
    let dims: [i64; 3] = std::array::from_fn(|a| ((extent[a] / cell).floor() as i64).max(1));
    let period = geometry.period();
    let key = |x: &Vec3| -> [i64; 3] {
        std::array::from_fn(|a| (((x[a] - region.min[a]) / cell).floor() as i64).clamp(0, dims[a] - 1))
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<u32>> = std::collections::HashMap::new();
    let clock = crate::geometry::WallClock::default();
    let mut placed = 0usize;
    let mut budget = RANDOM_FILL_MEAN_TRIES.saturating_mul(fill.count).saturating_add(RANDOM_FILL_TRIES);
    for &i in &order {
        let r = out[i].radius;
        let mut found = None;
        // Tries that land outside the container or on a wall cost the per-particle limit
        // only; those that reach the overlap test also count against the fill's budget.
        let mut used = 0;
        for _ in 0..RANDOM_FILL_TRIES {
            if used == budget {
                break;
            }
            let x = Vec3::from_fn(|a, _| rng.random_range(region.min[a]..region.max[a]));
            if !geometry.contains(&x) {
                continue;
            }
            let mut touches_wall = false;
            geometry.wall_contacts(&x, r, &clock, |_| touches_wall = true);
            if touches_wall {
                continue;
            }
            used += 1;
            let k = key(&x);
            let mut free = true;
            'cells: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let mut c = [k[0] + dx, k[1] + dy, k[2] + dz];
                        // Along a periodic axis the grid closes on itself (when the region
                        // spans the period).
                        if period.is_some() && (c[2] < 0 || c[2] >= dims[2]) {
                            c[2] = c[2].rem_euclid(dims[2]);
                        }
                        let Some(list) = grid.get(&c) else { continue };
                        for &j in list {
                            let q = &out[j as usize];
                            let d = geometry.min_image(x - q.position);
                            if d.norm_squared() < (r + q.radius) * (r + q.radius) {
                                free = false;
                                break 'cells;
                            }
                        }
                    }
                }
            }
            if free {
                found = Some(x);
                break;
            }
        }
        let spent = found.is_none() && used == budget;
        budget -= used;
        let Some(x) = found else {
            return Err(Error::FillImpossible {
                requested: fill.count,
                available: placed,
                reason: format!(
                    "at random in the fill region: no free place for particle {placed} (diameter {} m) in {} tries{}; \
                     enlarge the region or fill fewer particles",
                    2.0 * r,
                    RANDOM_FILL_TRIES,
                    if spent {
                        format!(" (the fill's {RANDOM_FILL_MEAN_TRIES} tries per particle are spent: it is jamming)")
                    } else {
                        String::new()
                    }
                ),
            });
        };
        out[i].position = x;
        grid.entry(key(&x)).or_default().push(i as u32);
        placed += 1;
    }
    for q in &mut out {
        q.velocity = draw_velocity(fill.speed, &mut rng);
    }
    remove_mean_momentum(&mut out, species);
    Ok(out)
}

/// The largest diameter any species draws, m.
fn max_diameter(species: &[Species]) -> f64 {
    species.iter().map(|s| s.sizes.max_diameter).fold(0.0, f64::max)
}

/// A fill refused for want of a container.
fn in_free_space(fill: &Fill) -> Error {
    Error::FillImpossible { requested: fill.count, available: 0, reason: "in free space (no container to fill)".into() }
}

/// One particle's species and diameter (m): the species from `cdf` (empty for one species,
/// which draws nothing, so a one-species fill's stream is that of drumdem before species),
/// then the diameter from its size distribution.
fn draw_species_and_size(cdf: &[f64], species: &[Species], rng: &mut ChaCha8Rng) -> (u16, f64) {
    let k = if cdf.is_empty() {
        0
    } else {
        let u: f64 = rng.random();
        cdf.iter().position(|&c| u < c).unwrap_or(cdf.len() - 1)
    };
    (k as u16, species[k].sizes.sample(rng))
}

/// A velocity with each component uniform in `[−speed, speed]` (m/s); zero, drawing nothing,
/// for `speed` 0.
fn draw_velocity(speed: f64, rng: &mut ChaCha8Rng) -> Vec3 {
    let mut v = Vec3::zeros();
    if speed > 0.0 {
        for c in v.iter_mut() {
            *c = rng.random_range(-speed..=speed);
        }
    }
    v
}

/// Refuses a fill speed bound that is not finite or too large to sample.
fn check_speed(fill: &Fill) -> Result<()> {
    check_finite("fill speed", fill.speed)?;
    // Above a quarter of f64::MAX the width of the sampling range (2 × speed) overflows.
    if !(0.0..=f64::MAX / 4.0).contains(&fill.speed) {
        return Err(Error::OutOfRange { name: "fill speed", value: fill.speed, range: "[0, f64::MAX / 4]" });
    }
    Ok(())
}

/// Removes the mean momentum exactly (mass-weighted mean velocity).
fn remove_mean_momentum(out: &mut [ParticleInit], species: &[Species]) {
    let (mut p, mut m) = (Vec3::zeros(), 0.0);
    for q in out.iter() {
        let mi = sphere_mass(species[usize::from(q.species)].density, q.radius);
        p += q.velocity * mi;
        m += mi;
    }
    let vmean = p / m;
    for q in out.iter_mut() {
        q.velocity -= vmean;
    }
}

/// Generates the paper's initial state: lattice sites in `geometry`, sizes from `sizes`,
/// velocities uniform per component with zero net momentum. Deterministic in `seed`.
fn lattice_fill<G: Geometry>(
    geometry: &G,
    fill: &Fill,
    species: &[Species],
    gravity: &Vec3,
    seed: u64,
    before_listing: impl FnOnce() -> Result<()>,
) -> Result<Vec<ParticleInit>> {
    let d_max = max_diameter(species);
    let r_max = 0.5 * d_max;
    let spacing = fill.spacing.unwrap_or(1.05 * d_max);
    check_positive("fill spacing", spacing)?;
    check_speed(fill)?;
    if spacing < d_max {
        return Err(Error::OutOfRange { name: "fill spacing", value: spacing, range: "[largest diameter, inf)" });
    }
    // The geometry lists every site before the lowest are taken. Decide from the container's
    // extent and the spacing, before anything is listed or allocated, (1) that the fill cannot
    // fit: a lattice of this spacing has at most `box_sites` sites in the bounding box; (2)
    // that listing the sites would take too much memory: a lattice far larger than the fill
    // (tiny particles in a large container), or more than MAX_ENUMERATED_SITES sites in all.
    // The count is of the bounding box's sites, about 1.3× a drum's.
    if let Some(b) = geometry.bounds() {
        let extent = b.max - b.min;
        let box_sites: f64 = (0..3).map(|a| (extent[a] / spacing).floor() + 1.0).product();
        if fill.count as f64 > box_sites {
            return Err(Error::FillImpossible {
                requested: fill.count,
                available: if box_sites < usize::MAX as f64 { box_sites as usize } else { usize::MAX },
                reason: format!("at most, in the container's bounding box at spacing {spacing} m"),
            });
        }
        let limit = (MAX_LATTICE_SITES as f64).max(SITES_PER_PARTICLE * fill.count as f64).min(MAX_ENUMERATED_SITES);
        if box_sites > limit {
            return Err(Error::OutOfRange {
                name: "lattice sites of the fill (container extent / fill spacing, per axis, multiplied)",
                value: box_sites,
                range: "[0, min(1e8, max(2e7, 8 × count))]: choose a larger fill spacing or diameter, or place the \
                        particles yourself",
            });
        }
    }
    before_listing()?;
    let sites = geometry.lattice_sites(spacing, r_max, gravity).ok_or_else(|| in_free_space(fill))?;
    if sites.len() < fill.count {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: sites.len(),
            reason: format!("in the container at spacing {spacing} m"),
        });
    }
    // One species draws nothing (the stream, and so the fill, of a one-species scene is that
    // of drumdem before species); several draw the species of each site first.
    let cdf = if species.len() > 1 { species_cdf(species)? } else { Vec::new() };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out: Vec<ParticleInit> = sites[..fill.count]
        .iter()
        .map(|&x| {
            let (k, d) = draw_species_and_size(&cdf, species, &mut rng);
            let v = draw_velocity(fill.speed, &mut rng);
            ParticleInit::at_rest(x, 0.5 * d).with_velocity(v).with_species(k)
        })
        .collect();
    remove_mean_momentum(&mut out, species);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::permute_chunks;
    use rand::SeedableRng;
    use rand::seq::SliceRandom;

    /// The in-place permutation equals the gather `new[k] = old[order[k]]`, for single
    /// values and for chunks, on random permutations (and the identity, and one cycle).
    #[test]
    fn in_place_permutation_is_the_gather() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for n in [0usize, 1, 2, 3, 64, 65, 1000] {
            for chunk in [1usize, 3] {
                let mut orders: Vec<Vec<u32>> =
                    vec![(0..n as u32).collect(), (0..n as u32).map(|k| (k + 1) % n.max(1) as u32).collect()];
                let mut r: Vec<u32> = (0..n as u32).collect();
                r.shuffle(&mut rng);
                orders.push(r);
                for order in orders {
                    let old: Vec<u64> = (0..(n * chunk) as u64).map(|x| x * 7 + 1).collect();
                    let want: Vec<u64> = order
                        .iter()
                        .flat_map(|&o| old[o as usize * chunk..(o as usize + 1) * chunk].to_vec())
                        .collect();
                    let mut v = old.clone();
                    permute_chunks(&mut v, &order, chunk);
                    assert_eq!(v, want, "n {n}, chunk {chunk}");
                }
            }
        }
    }
}
