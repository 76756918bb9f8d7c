//! Particle storage (struct of arrays), size distributions and the initial state: the
//! columns and `Particles` here, particles' initial states, sizes and species in
//! `species.rs`, fills (lattice, poured) in `fill.rs`.
//!
//! Particles are solid spheres. Index `i` addresses every array; the stable id of the
//! particle at index `i` is `ids()[i]` and never changes during a run.

pub mod clump;
mod fill;
mod species;

pub(crate) use fill::fill_particles;
pub use fill::{Arrangement, Fill, RANDOM_FILL_TRIES};
pub use species::{ParticleInit, SizeDistribution, Species};

use crate::error::{Error, Result};
use crate::math::Vec3;

/// The per-particle columns, one line each, in the order a checkpoint stores them: the one
/// place to add per-particle data (a species, a temperature). A column declared here is
/// stored in [`Particles`], filled from each [`ParticleInit`] by its initialiser (a closure of
/// the init, its mass, its moment of inertia and its index), moved with its particle at every
/// spatial sort ([`Particles::permute`]), saved and restored by checkpoints
/// ([`Particles::save_columns`], [`Particles::load_columns`]) and, when it names a ParaView
/// array, written to every particle frame ([`Particles::vtk_columns`]). `since` is the
/// checkpoint format version that introduced the column: a new column goes last, bumps
/// `checkpoint::VERSION` and names it here, and reads from older files as its `absent` value
/// (a sphere's clump id: no clump) or, without one, its type's default (species 0).
macro_rules! particle_columns {
    // A column's value in a file older than the column: its `absent` value, else its type's
    // default.
    (@absent $ty:ty, $absent:expr) => { $absent };
    (@absent $ty:ty) => { <$ty>::default() };
    ($(
        $(#[$doc:meta])*
        $name:ident: $ty:ty = $init:expr, vtk: $vtk:expr, since: $since:expr $(, absent: $absent:expr)?;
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
                        vec![particle_columns!(@absent $ty $(, $absent)?); n]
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
    /// The rigid clump each sphere belongs to (an index into the simulation's bodies), or
    /// `u32::MAX` (`neighbour::NO_BODY`) for a lone sphere.
    bodies: u32 = |_, _, _, _| u32::MAX, vtk: None, since: 5, absent: u32::MAX;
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

/// Mass (kg) of a sphere of radius `r` (m) and density `rho` (kg/m³).
pub fn sphere_mass(rho: f64, r: f64) -> f64 {
    rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

impl Particles {
    /// Particles from explicit states that did not come from a simulation (a LIGGGHTS or
    /// LAMMPS dump, [`crate::io::read_dump`]; an experiment's tracked particles), for the
    /// measures of `drumdem::measure`, `drumdem::mixing` and `drumdem::dispersion`. Ids are
    /// `0..` in the order given; `density` (kg/m³, in (0, 1e6]) is that of every particle
    /// without its own ([`ParticleInit::with_density`]); species as given. No periodic
    /// cell: positions are taken as unwrapped. Refused like the builder's particles: a
    /// radius or density that is not a finite number > 0, species 65535.
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// let p = Particles::new(
    ///     &[ParticleInit::at_rest(vec3(0.0, -0.04, 0.0), 1.5e-3), ParticleInit::at_rest(vec3(0.01, -0.04, 0.0), 1.5e-3).with_species(1)],
    ///     2500.0,
    /// )?;
    /// assert_eq!(p.len(), 2);
    /// assert_eq!(p.species(), &[0, 1]);
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn new(states: &[ParticleInit], density: f64) -> Result<Self> {
        if !(density.is_finite() && density > 0.0 && density <= crate::limits::MAX_DENSITY) {
            return Err(Error::OutOfRange { name: "density (kg/m³)", value: density, range: "(0, 1e6] kg/m³" });
        }
        let species = states.iter().map(|q| usize::from(q.species)).max().unwrap_or(0);
        Self::from_inits(states, &vec![density; species + 1], None)
    }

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
                    if !(rho.is_finite() && rho > 0.0 && rho <= crate::limits::MAX_DENSITY) {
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
    /// The rigid clump of each sphere (an index into [`crate::Simulation::grains`]), or
    /// [`crate::neighbour::NO_BODY`] for a lone sphere.
    pub fn bodies(&self) -> &[u32] {
        &self.bodies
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

pub(crate) use crate::math::permute_vec;

#[cfg(test)]
mod tests;
