//! The builder: composes a geometry, a contact law and an integrator, validates every
//! setting, and builds a [`Simulation`].

use super::{MAX_THREADS, Simulation, TABLE1_GRAVITY};
use crate::contact::{ContactLaw, LinearSpringDashpot};
use crate::engine::{Engine, ForceModel};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::geometry::{FreeSpace, Geometry};
use crate::integrator::{AdamsBashforth3, Integrator};
use crate::limits::MAX_DENSITY;
use crate::math::Vec3;
use crate::neighbour::ContactState;
use crate::particles::{Fill, ParticleInit, Particles, SizeDistribution, Species, fill_particles};

mod rules;
pub use rules::{MAX_AXIAL_STEP_FRACTION, MAX_RIM_STEP_FRACTION};
pub(crate) use rules::{TimeStepRule, axial_speed_limit, axial_speed_range, check_rim_speed};

/// Composes and validates a [`Simulation`].
///
/// Defaults: free space, Table 1 contact law for pairs and walls, Adams–Bashforth 3,
/// density 2500 kg/m³, Table 1 sizes, gravity 9.81 m/s² along −y, dt = 1e-5 s, seed 0,
/// skin 0.3 mm, all available threads, dt ≤ t_col/30 enforced (collision time at an impact
/// speed of 1 m/s), overlaps above 0.5 r reported as errors.
///
/// ```
/// use drumdem::prelude::*;
///
/// // A capped drum at 30 rpm with the paper's law, a lattice fill and two explicit tracers;
/// // every setting is checked at build().
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.03, 0.04, rpm(30.0)))
///     .law(LinearSpringDashpot::table1())
///     .integrator(AdamsBashforth3::new())
///     .density(2500.0)
///     .fill(Fill::lattice(400))
///     .add_particle(ParticleInit::at_rest(vec3(0.0, 0.02, 0.01), 1.5e-3))
///     .add_particle(ParticleInit::at_rest(vec3(0.0, 0.02, 0.03), 1.5e-3))
///     .dt(1e-5)
///     .seed(9)
///     .threads(2)
///     .build()?;
/// sim.run_for(0.01)?;
/// assert_eq!(sim.particles().len(), 402);
///
/// // A bad setting names itself and its range.
/// let err = SimulationBuilder::new().geometry(Drum::capped(0.03, 0.04, 0.0)).fill(Fill::lattice(10)).dt(1e-3).build();
/// assert!(err.unwrap_err().to_string().contains("dt"));
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct SimulationBuilder<
    L: ContactLaw = LinearSpringDashpot,
    G: Geometry = FreeSpace,
    I: Integrator + Clone = AdamsBashforth3,
> {
    geometry: G,
    law: L,
    wall_law: Option<L>,
    integrator: I,
    /// Everything that is not a part: moved whole by the setters that change a part's type.
    settings: Settings,
}

/// The builder's settings apart from its parts (geometry, law, integrator).
#[derive(Debug, Clone)]
struct Settings {
    density: Option<f64>,
    sizes: Option<SizeDistribution>,
    species: Vec<Species>,
    shape: Option<crate::particles::clump::ClumpTemplate>,
    fill: Option<Fill>,
    explicit: Vec<ParticleInit>,
    gravity: Vec3,
    dt: f64,
    seed: u64,
    threads: usize,
    skin: f64,
    steps_per_collision: u32,
    allow_large_dt: bool,
    max_overlap_fraction: f64,
    spatial_sort: bool,
    impact_speed: f64,
    memory_limit: Option<u64>,
    /// `wall_law` was called before `law` (which drops it): refused at `build`.
    wall_law_dropped: bool,
}

impl Default for SimulationBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SimulationBuilder {
    /// A builder with the defaults listed on [`SimulationBuilder`].
    pub fn new() -> Self {
        SimulationBuilder {
            geometry: FreeSpace,
            law: LinearSpringDashpot::table1(),
            wall_law: None,
            integrator: AdamsBashforth3::new(),
            settings: Settings {
                density: None,
                sizes: None,
                species: Vec::new(),
                shape: None,
                fill: None,
                explicit: Vec::new(),
                gravity: TABLE1_GRAVITY,
                dt: 1e-5,
                seed: 0,
                threads: 0,
                skin: 0.3e-3,
                steps_per_collision: 30,
                allow_large_dt: false,
                max_overlap_fraction: 0.5,
                spatial_sort: true,
                impact_speed: 1.0,
                memory_limit: None,
                wall_law_dropped: false,
            },
        }
    }

    /// The paper's scene (Table 1) in `drum`: 11 220 particles on a lattice, 2500 kg/m³,
    /// ±5 % sizes, Table 1 law, gravity, dt = 1e-5 s.
    pub fn table1<G: Geometry>(drum: G) -> SimulationBuilder<LinearSpringDashpot, G, AdamsBashforth3> {
        Self::new().geometry(drum).fill(Fill::table1())
    }
}

impl<L: ContactLaw, G: Geometry, I: Integrator + Clone> SimulationBuilder<L, G, I> {
    /// Sets the container.
    pub fn geometry<G2: Geometry>(self, geometry: G2) -> SimulationBuilder<L, G2, I> {
        SimulationBuilder {
            geometry,
            law: self.law,
            wall_law: self.wall_law,
            integrator: self.integrator,
            settings: self.settings,
        }
    }

    /// Sets the contact law, for particle pairs and (unless [`Self::wall_law`] is called
    /// afterwards) for particle–wall contacts. Call it before [`Self::wall_law`]: a wall
    /// law set earlier would be dropped, so [`Self::build`] then refuses with
    /// [`Error::WallLawDropped`].
    pub fn law<L2: ContactLaw>(mut self, law: L2) -> SimulationBuilder<L2, G, I> {
        self.settings.wall_law_dropped |= self.wall_law.is_some();
        SimulationBuilder {
            geometry: self.geometry,
            law,
            wall_law: None,
            integrator: self.integrator,
            settings: self.settings,
        }
    }

    /// Sets the integrator.
    pub fn integrator<I2: Integrator + Clone>(self, integrator: I2) -> SimulationBuilder<L, G, I2> {
        SimulationBuilder {
            geometry: self.geometry,
            law: self.law,
            wall_law: self.wall_law,
            integrator,
            settings: self.settings,
        }
    }

    /// Sets a separate law for particle–wall contacts (after [`Self::law`], which would
    /// drop it).
    pub fn wall_law(mut self, law: L) -> Self {
        self.wall_law = Some(law);
        self.settings.wall_law_dropped = false;
        self
    }
    /// Particle density of a one-species scene, kg/m³, in (0, [`crate::scene::MAX_DENSITY`]]
    /// (1e6 kg/m³, far above any material: larger densities give masses and forces that
    /// overflow). Default 2500 kg/m³. With [`Self::species`], each species has its own and
    /// [`Self::build`] refuses this one.
    pub fn density(mut self, rho: f64) -> Self {
        self.settings.density = Some(rho);
        self
    }
    /// Size distribution used by [`Self::fill`] in a one-species scene (default: Table 1's).
    /// With [`Self::species`], each species has its own and [`Self::build`] refuses this one.
    pub fn sizes(mut self, sizes: SizeDistribution) -> Self {
        self.settings.sizes = Some(sizes);
        self
    }
    /// The grains of the one species of [`Self::density`] and [`Self::sizes`] are rigid
    /// clumps of `template`'s shape, each scaled to the volume of the sphere of its drawn
    /// diameter (with [`Self::species`], give each species its shape with
    /// [`Species::with_shape`] instead).
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// use drumdem::particles::clump::ClumpTemplate;
    /// let sim = SimulationBuilder::new()
    ///     .geometry(Drum::capped(0.03, 0.02, rpm(10.0)))
    ///     .shape(ClumpTemplate::tetrahedron(1.0, 1.0)?)
    ///     .fill(Fill::lattice(40))
    ///     .build()?;
    /// assert_eq!(sim.particles().len(), 160);
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn shape(mut self, template: crate::particles::clump::ClumpTemplate) -> Self {
        self.settings.shape = Some(template);
        self
    }
    /// Adds a species (numbered 0, 1, … in the order added): its density, its sizes and its
    /// share of the fill by volume ([`Species`]). Without any, the scene has one species,
    /// of [`Self::density`] and [`Self::sizes`]. Particles added with
    /// [`Self::add_particle`] name their species ([`ParticleInit::with_species`]).
    pub fn species(mut self, species: Species) -> Self {
        self.settings.species.push(species);
        self
    }
    /// Fills the container with a lattice of particles (after any explicit particles). In a
    /// periodic geometry the fill's speed bound ([`Fill::speed`]) must not exceed
    /// [`MAX_AXIAL_STEP_FRACTION`] × period / dt.
    pub fn fill(mut self, fill: Fill) -> Self {
        self.settings.fill = Some(fill);
        self
    }
    /// Adds one particle; explicit particles get ids 0, 1, … in the order added.
    ///
    /// [`Self::build`] refuses a particle whose centre lies outside the geometry, two
    /// particles that overlap by more than [`Self::max_overlap_fraction`] of the smaller
    /// radius, and, in a periodic geometry, an axial speed above
    /// [`MAX_AXIAL_STEP_FRACTION`] × period / dt.
    pub fn add_particle(mut self, p: ParticleInit) -> Self {
        self.settings.explicit.push(p);
        self
    }
    /// Adds particles; ids continue from the particles added so far.
    pub fn add_particles(mut self, ps: impl IntoIterator<Item = ParticleInit>) -> Self {
        self.settings.explicit.extend(ps);
        self
    }
    /// Gravity, m/s².
    pub fn gravity(mut self, g: Vec3) -> Self {
        self.settings.gravity = g;
        self
    }
    /// Time step, s.
    pub fn dt(mut self, dt: f64) -> Self {
        self.settings.dt = dt;
        self
    }
    /// Seed of the initial state.
    pub fn seed(mut self, seed: u64) -> Self {
        self.settings.seed = seed;
        self
    }
    /// Number of rayon threads (0 = all available, at most 1024). Results do not depend on it.
    pub fn threads(mut self, threads: usize) -> Self {
        self.settings.threads = threads;
        self
    }
    /// Verlet skin, m (> 0): the list is rebuilt when a particle has moved half of it.
    pub fn skin(mut self, skin: f64) -> Self {
        self.settings.skin = skin;
        self
    }
    /// Required steps per collision for the time-step check (default 30).
    pub fn steps_per_collision(mut self, n: u32) -> Self {
        self.settings.steps_per_collision = n;
        self
    }
    /// Opts out of the time-step check, for studies of large time steps.
    pub fn allow_large_dt(mut self) -> Self {
        self.settings.allow_large_dt = true;
        self
    }
    /// Largest overlap, as a fraction of the smaller radius, before a step fails
    /// (default 0.5, allowed (0, 1]). [`Self::build`] applies it to the initial state too:
    /// two particles that overlap by more are refused there, naming both.
    pub fn max_overlap_fraction(mut self, f: f64) -> Self {
        self.settings.max_overlap_fraction = f;
        self
    }

    /// Whether to reorder particles by cell at each neighbour rebuild (default `true`).
    /// Sorting improves memory locality; indices then change at rebuilds while ids stay.
    pub fn spatial_sort(mut self, on: bool) -> Self {
        self.settings.spatial_sort = on;
        self
    }

    /// Impact speed (m/s, > 0, default 1 m/s) at which the time-step check asks the laws for
    /// their collision time ([`ContactLaw::collision_time`]). A linear law's collision time
    /// does not depend on it; a Hertz law's does (t_c ∝ v^(−1/5)): set the fastest impact
    /// the scene will see.
    pub fn impact_speed(mut self, v: f64) -> Self {
        self.settings.impact_speed = v;
        self
    }

    /// Largest memory the simulation may need, bytes (default: no limit of its own). Before
    /// the fill or anything else large is allocated, [`Self::build`] estimates what the
    /// scene needs (the fill's sites, the particles, the pair list and contact histories,
    /// the integrator's history, the initial overlap check) and refuses it with
    /// [`Error::OutOfMemory`], the estimate and its parts, when it exceeds the least of this
    /// limit and the memory the machine has available (`MemAvailable` in `/proc/meminfo`,
    /// and the cgroup's `memory.max` less `memory.current`, on Linux).
    pub fn memory_limit(mut self, bytes: u64) -> Self {
        self.settings.memory_limit = Some(bytes);
        self
    }

    /// The memory [`Self::build`] estimates the scene needs, bytes, from its settings (an
    /// estimate: a settled bed lists fewer pairs than it assumes).
    pub fn memory_estimate(&self) -> f64 {
        self.estimate_memory().total()
    }

    fn estimate_memory(&self) -> super::memory::Estimate {
        let n = self.settings.explicit.len().saturating_add(self.settings.fill.as_ref().map_or(0, |f| f.count));
        let fill_d = if self.settings.species.is_empty() {
            self.settings.sizes.unwrap_or_else(SizeDistribution::table1).max_diameter
        } else {
            self.settings.species.iter().map(|s| s.sizes.max_diameter).fold(0.0, f64::max)
        };
        let explicit_r = self.settings.explicit.iter().map(|q| q.radius).fold(0.0, f64::max);
        let r_max = if self.settings.fill.is_some() { explicit_r.max(0.5 * fill_d) } else { explicit_r };
        // The lattice's sites in the bounding box, as the fill counts them (at most its own
        // limit of 1e8, beyond which it refuses).
        let lattice_sites = match (&self.settings.fill, self.geometry.bounds()) {
            (Some(f @ Fill { arrangement: crate::particles::Arrangement::Lattice, .. }), Some(b)) => {
                let spacing = f.spacing.unwrap_or(1.05 * fill_d);
                let e = b.max - b.min;
                (0..3).map(|a| (e[a] / spacing).floor() + 1.0).product::<f64>().min(1e8)
            }
            _ => 0.0,
        };
        let walls = self.geometry.walls();
        let mut groups: Vec<_> = walls.iter().filter(|w| w.frictional).filter_map(|w| w.history_group).collect();
        groups.sort_unstable();
        groups.dedup();
        let ungrouped = walls.iter().filter(|w| w.frictional && w.history_group.is_none()).count();
        super::memory::estimate(&super::memory::Scale {
            particles: n,
            r_max: if r_max.is_finite() && r_max > 0.0 { r_max } else { 1.0 },
            skin: if self.settings.skin.is_finite() && self.settings.skin > 0.0 { self.settings.skin } else { 0.0 },
            history_bytes: std::mem::size_of::<L::History>(),
            wall_slots: (ungrouped + groups.len()).max(1),
            integrator_values: self.integrator.particle_state_len(),
            lattice_sites: if lattice_sites.is_finite() { lattice_sites } else { 1e8 },
        })
    }

    /// Validates everything and returns the simulation.
    pub fn build(self) -> Result<Simulation<L, G, I>> {
        if self.settings.wall_law_dropped {
            return Err(Error::WallLawDropped);
        }
        self.law.validate()?;
        let wall_law = self.wall_law.clone().unwrap_or_else(|| self.law.clone());
        wall_law.validate()?;
        check_reach(&self.law, self.settings.skin)?;
        // The midpoint spring update is second order where positions and springs share a
        // time level (Adams–Bashforth); under an integrator whose positions lead the springs
        // by v_t dt it lags them half a step (a dashpot of −k_t dt/2).
        let midpoint = [self.law.tangential_update(), wall_law.tangential_update()]
            .contains(&Some(crate::contact::TangentialUpdate::Midpoint));
        if midpoint && self.integrator.positions_lead_springs() == Some(true) {
            return Err(Error::TangentialUpdateMismatch { integrator: self.integrator.name() });
        }
        // The species: those given, or one of `density` and `sizes`.
        let species = if self.settings.species.is_empty() {
            let density = self.settings.density.unwrap_or(2500.0);
            check_positive("density", density)?;
            if density > MAX_DENSITY {
                return Err(Error::OutOfRange {
                    name: "density (kg/m³)",
                    value: density,
                    range: "(0, 1e6] kg/m³ (scene::MAX_DENSITY; osmium, the densest element, is 22 590 kg/m³)",
                });
            }
            let mut one =
                Species::new("default", density, self.settings.sizes.unwrap_or_else(SizeDistribution::table1));
            one.shape = self.settings.shape.clone();
            vec![one]
        } else {
            if let Some(rho) = self.settings.density {
                return Err(Error::OutOfLimit {
                    name: "builder density (kg/m³)",
                    value: rho,
                    range: "none: with species() each species has its own density; drop density()".into(),
                });
            }
            if let Some(t) = &self.settings.shape {
                return Err(Error::OutOfLimit {
                    name: "builder shape's sphere count",
                    value: t.spheres().len() as f64,
                    range: "none: with species() each species has its own shape (Species::with_shape); drop shape()"
                        .into(),
                });
            }
            if let Some(d) = self.settings.sizes {
                return Err(Error::OutOfLimit {
                    name: "builder sizes' largest diameter (m)",
                    value: d.max_diameter,
                    range: "none: with species() each species has its own sizes; drop sizes()".into(),
                });
            }
            if self.settings.species.len() >= usize::from(crate::contact::Kinematics::WALL_SPECIES) {
                return Err(Error::OutOfRange {
                    name: "number of species",
                    value: self.settings.species.len() as f64,
                    range: "[1, 65534]",
                });
            }
            for (k, sp) in self.settings.species.iter().enumerate() {
                sp.validate(k)?;
            }
            self.settings.species.clone()
        };
        let densities: Vec<f64> = species.iter().map(|s| s.density).collect();
        check_positive("time step dt", self.settings.dt)?;
        // The geometry's own dimensions first (a drum of length ≤ 0 is named as such, not
        // through the axial speed limit it implies); the sizes it must hold are checked below.
        self.geometry.validate(0.0, 0.0)?;
        // In a periodic geometry, no particle may cross a set fraction of the period in one
        // step (the image counter and the minimum image assume far less).
        let axial_limit = axial_speed_limit(&self.geometry, self.settings.dt);
        let axial_range = |low: &str, l: f64, limit: f64| axial_speed_range(low, l, limit, self.settings.dt);
        if let (Some(fill), Some((l, limit))) = (&self.settings.fill, axial_limit)
            && fill.speed.abs() > limit
        {
            return Err(Error::OutOfLimit {
                name: "fill speed (m/s)",
                value: fill.speed,
                range: axial_range("0", l, limit),
            });
        }
        check_positive("skin", self.settings.skin)?;
        for c in self.settings.gravity.iter() {
            check_finite("gravity", *c)?;
        }
        check_finite("max overlap fraction", self.settings.max_overlap_fraction)?;
        if !(self.settings.max_overlap_fraction > 0.0 && self.settings.max_overlap_fraction <= 1.0) {
            return Err(Error::OutOfRange {
                name: "max overlap fraction",
                value: self.settings.max_overlap_fraction,
                range: "(0, 1]",
            });
        }
        if self.settings.steps_per_collision == 0 {
            return Err(Error::NotPositive { name: "steps per collision", value: 0.0 });
        }
        if self.settings.threads > MAX_THREADS {
            return Err(Error::OutOfRange { name: "threads", value: self.settings.threads as f64, range: "[0, 1024]" });
        }
        if self.settings.explicit.is_empty() && self.settings.fill.is_none() {
            return Err(Error::NoParticles);
        }
        // Nothing large is allocated before the memory the scene needs is known to fit (with
        // a fill, once the fill is known to fit the container).
        let memory =
            || super::memory::check(&self.estimate_memory(), self.settings.memory_limit, super::memory::available());
        if self.settings.fill.is_none() {
            memory()?;
        }
        // Explicit particles are checked first, then the geometry for the largest size.
        let mut inits = self.settings.explicit.clone();
        let mut particles = Particles::from_inits(&inits, &densities, self.geometry.period())?;
        let mut r_max = particles.radii.iter().copied().fold(0.0, f64::max);
        if self.settings.fill.is_some() {
            for sp in &species {
                if self.settings.species.is_empty() {
                    sp.sizes.validate()?;
                }
                r_max = r_max.max(0.5 * sp.sizes.max_diameter);
            }
        }
        self.geometry.validate(r_max, 2.0 * r_max + self.settings.skin)?;
        if let Some(fill) = &self.settings.fill {
            inits.extend(fill_particles(
                &self.geometry,
                fill,
                &species,
                &self.settings.gravity,
                self.settings.seed,
                memory,
            )?);
            particles = Particles::from_inits(&inits, &densities, self.geometry.period())?;
        }
        if particles.is_empty() {
            return Err(Error::NoParticles);
        }
        // Grains of a shaped species are rigid clumps: the simulation's particles become
        // their member spheres (a fill placed their bounding spheres).
        let clumps = if species.iter().any(|s| s.shape.is_some()) {
            let explicit = self.settings.explicit.len();
            for q in &mut inits[explicit..] {
                q.radius /= species.get(usize::from(q.species)).map_or(1.0, Species::bounding_factor);
            }
            let (members, clumps) =
                super::clumps::build(&inits, &species, &densities, &self.geometry, self.settings.seed)?;
            particles = members;
            Some(clumps)
        } else {
            None
        };
        // The laws must cover every species present (a table of parameters per pair).
        let species_count = particles.species.iter().map(|&s| usize::from(s) + 1).max().unwrap_or(1).max(species.len());
        self.law.check_species(species_count)?;
        wall_law.check_species(species_count)?;
        for (k, q) in self.settings.explicit.iter().enumerate() {
            if !self.geometry.contains(&q.position) {
                let x = q.position;
                return Err(Error::ParticleOutside { id: k as u32, x: x.x, y: x.y, z: x.z });
            }
        }
        if let Some((l, limit)) = axial_limit
            && let Some(i) = (0..particles.len()).find(|&i| particles.velocities[i].z.abs() > limit)
        {
            return Err(Error::InvalidParticle {
                id: particles.ids[i],
                field: "axial velocity (m/s)",
                value: particles.velocities[i].z,
                range: axial_range(&format!("-{limit:.3e}"), l, limit),
            });
        }
        // Spins: a surface speed far past any material's, or (with the time-step check) a
        // turn of more than MAX_SPIN_STEP_ANGLE per step.
        let spin_dt = (!self.settings.allow_large_dt).then_some(self.settings.dt);
        for i in 0..particles.len() {
            if let Some((value, range)) =
                super::limits::check_spin(&particles.angular_velocities[i], particles.radii[i], spin_dt)
            {
                return Err(Error::InvalidParticle {
                    id: particles.ids[i],
                    field: "angular velocity (rad/s)",
                    value,
                    range,
                });
            }
        }
        check_positive("impact speed", self.settings.impact_speed)?;
        let dt_rule = (!self.settings.allow_large_dt).then_some(TimeStepRule {
            steps_per_collision: self.settings.steps_per_collision,
            impact_speed: self.settings.impact_speed,
        });
        if let Some(rule) = &dt_rule {
            rule.check(&self.law, &wall_law, &particles, self.settings.dt)?;
            check_rim_speed(&self.geometry, self.geometry.angular_velocity(), self.settings.dt, &particles.radii)?;
        }
        for i in 0..particles.len() {
            let (z, im) = (particles.positions[i].z, &mut particles.images[i]);
            particles.positions[i].z = self.geometry.wrap(z, im);
        }
        super::overlaps::check_initial_overlaps(&self.geometry, &particles, self.settings.max_overlap_fraction)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.settings.threads)
            .build()
            .map_err(|e| Error::ThreadPool { threads: self.settings.threads, reason: e.to_string() })?;
        let n = particles.len();
        let contacts = ContactState::new(&self.geometry.walls(), self.settings.skin, n)?;
        let built_speed = self.geometry.angular_velocity();
        let model = ForceModel {
            geometry: {
                // The geometry's precomputation for the largest particle (a mesh's index).
                let mut g = self.geometry;
                g.prepare(particles.radii.iter().copied().fold(0.0, f64::max));
                g
            },
            law: self.law,
            wall_law,
            gravity: self.settings.gravity,
            max_overlap_fraction: self.settings.max_overlap_fraction,
            spatial_sort: self.settings.spatial_sort,
        };
        Ok(Simulation {
            model,
            contacts,
            engine: Engine::default(),
            particles,
            integrator: self.integrator,
            dt: self.settings.dt,
            time: 0.0,
            step: 0,
            owned: None,
            phase: 0.0,
            built_speed,
            recorded: None,
            pool: std::sync::Arc::new(pool),
            observers: Vec::new(),
            dt_rule,
            clumps,
        })
    }
}

/// A law that acts across gaps ([`ContactLaw::HAS_REACH`]) needs a Verlet skin wider than its
/// reach: the list must hold every pair closer than the reach until the next rebuild (which
/// comes after half of skin − reach). The wall law needs none (walls are found every step).
fn check_reach<L: ContactLaw>(law: &L, skin: f64) -> Result<()> {
    if !L::HAS_REACH {
        return Ok(());
    }
    let reach = law.reach();
    if !(reach.is_finite() && reach >= 0.0) {
        return Err(Error::OutOfRange { name: "contact law reach (m)", value: reach, range: "[0, inf)" });
    }
    if skin.is_nan() || skin <= reach {
        return Err(Error::OutOfLimit {
            name: "skin (m)",
            value: skin,
            range: format!(
                "({reach:e}, inf): the Verlet skin must exceed the contact law's reach {reach:e} m \
                 (a liquid bridge's rupture distance (1 + contact angle/2) * liquid bridge volume^(1/3))"
            ),
        });
    }
    Ok(())
}
