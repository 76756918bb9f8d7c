//! Rigid clumps of spheres (multisphere grains): the bodies' state, the member spheres'
//! placement from it, the reduction of the members' forces to each body, and the step.
//!
//! A clump simulation advances **bodies**; the simulation's particles are the bodies' member
//! spheres, placed from their body before every force evaluation, so that the neighbour
//! search, the contact laws, the walls and every read-out of spheres work on them unchanged
//! (two spheres of one body are never listed: [`crate::neighbour::NO_BODY`]).
//!
//! * Translation: the simulation's integrator advances the bodies' table of centres of
//!   mass ([`Clumps::bodies`], a [`Particles`]) with the summed force; the spins it also
//!   advances are replaced by those of the rotation below.
//! * Rotation: orientation q (body → space) and space-frame angular momentum L per body,
//!   principal moments I; L += τ dt/2, a free rotation at constant L over dt
//!   ([`crate::rigid::free_rotation`], the symmetric splitting), L += τ dt/2. With an
//!   integrator that evaluates forces first (Adams–Bashforth, symplectic Euler) both half
//!   kicks use the step's torque after the evaluation; under velocity Verlet the first half
//!   kick and the rotation come before the drift and the second half kick after the new
//!   forces, as for the velocities.
//! * Forces: each member's force less its own weight, summed in ascending particle index
//!   (a fixed order: the same bits for any thread count), plus the body's weight; torques
//!   about the centre of mass, (R b) × f plus the member's own torque. A member's mass is
//!   its body's (the contact laws' effective mass and damping use the grain's mass, as
//!   LIGGGHTS's `fix multisphere` does).

use rayon::prelude::*;

use crate::error::Result;
use crate::geometry::Geometry;
use crate::integrator::ForceField;
use crate::math::{Quat, Vec3};
use crate::particles::Particles;

/// Bodies at or below this count are placed and reduced on one thread.
const MIN_LEN: usize = 256;

/// The clumps of a simulation: the bodies' translational state and the rest.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Clumps {
    /// The bodies' translational state: centre of mass (wrapped into a periodic cell, with
    /// image counts), velocity, space-frame angular velocity (derived from L each step),
    /// mass, bounding radius, species and ids. Forces and torques: the last evaluation's sums.
    pub(crate) bodies: Particles,
    /// Orientations, angular momenta, moments, the members' offsets.
    pub(crate) rigid: Rigid,
}

/// The clumps' rotational state and their members' offsets.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rigid {
    /// Orientation of each body: its principal frame → space.
    pub(crate) orientations: Vec<Quat>,
    /// Angular momentum of each body in the space frame, kg m²/s.
    pub(crate) momenta: Vec<Vec3>,
    /// Principal moments of inertia of each body, kg m².
    pub(crate) moments: Vec<Vec3>,
    /// Per member sphere (aligned with the simulation's particles): its centre in its body's
    /// principal frame, m.
    pub(crate) offsets: Vec<Vec3>,
    /// Per member: its offset turned into space, R b (m), as last placed.
    arms: Vec<Vec3>,
    /// Body → its spheres: `members[starts[b]..starts[b + 1]]`, ascending particle indices.
    starts: Vec<u32>,
    members: Vec<u32>,
}

impl Clumps {
    /// Clumps from their bodies' state and the members' body ids (`members.bodies`) and
    /// offsets; places the members.
    pub(crate) fn new<G: Geometry>(
        mut bodies: Particles,
        orientations: Vec<Quat>,
        momenta: Vec<Vec3>,
        moments: Vec<Vec3>,
        offsets: Vec<Vec3>,
        members: &mut Particles,
        geometry: &G,
    ) -> Self {
        let mut rigid = Rigid {
            orientations,
            momenta,
            moments,
            offsets,
            arms: Vec::new(),
            starts: Vec::new(),
            members: Vec::new(),
        };
        rigid.index(bodies.len(), members);
        rigid.place(geometry, &mut bodies, members);
        Clumps { bodies, rigid }
    }
}

impl Rigid {
    /// The body → members index for the particles' current order.
    fn index(&mut self, nb: usize, p: &Particles) {
        let mut starts = vec![0u32; nb + 1];
        for &b in &p.bodies {
            starts[b as usize + 1] += 1;
        }
        for b in 0..nb {
            starts[b + 1] += starts[b];
        }
        let mut fill = starts.clone();
        let mut members = vec![0u32; p.len()];
        for (i, &b) in p.bodies.iter().enumerate() {
            members[fill[b as usize] as usize] = i as u32;
            fill[b as usize] += 1;
        }
        self.starts = starts;
        self.members = members;
    }

    /// Follows a sort of the particles (`order[k]`: the old index of new particle `k`).
    pub(crate) fn permute(&mut self, order: &[u32], p: &Particles) {
        crate::math::permute_vec(&mut self.offsets, order);
        crate::math::permute_vec(&mut self.arms, order);
        self.index(self.starts.len() - 1, p);
    }

    /// Wraps each body's centre, derives its angular velocity from L, and places its
    /// members: centre X + R b (wrapped, with the body's image count), velocity V + ω × R b,
    /// spin ω.
    pub(crate) fn place<G: Geometry>(&mut self, geometry: &G, b: &mut Particles, p: &mut Particles) {
        (&mut b.positions, &mut b.images, &mut b.angular_velocities, &self.orientations, &self.momenta, &self.moments)
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .for_each(|(x, im, w, q, l, i)| {
                x.z = geometry.wrap(x.z, im);
                *w = crate::rigid::angular_velocity(q, l, i);
            });
        self.arms.resize(p.len(), Vec3::zeros());
        let (bx, bv, bw, bim) = (&b.positions, &b.velocities, &b.angular_velocities, &b.images);
        let q = &self.orientations;
        (
            &mut p.positions,
            &mut p.velocities,
            &mut p.angular_velocities,
            &mut p.images,
            &mut self.arms,
            &p.bodies,
            &self.offsets,
        )
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .for_each(|(x, v, w, im, arm, &k, off)| {
                let k = k as usize;
                *arm = q[k] * off;
                let mut y = bx[k] + *arm;
                *im = bim[k];
                y.z = geometry.wrap(y.z, im);
                *x = y;
                *v = bv[k] + bw[k].cross(arm);
                *w = bw[k];
            });
    }

    /// Sums the members' forces and torques to their bodies (see the module documentation).
    pub(crate) fn reduce(&self, b: &mut Particles, p: &Particles, gravity: &Vec3) {
        let (starts, members, arms) = (&self.starts, &self.members, &self.arms);
        (&mut b.forces, &mut b.torques, &b.masses, starts.par_windows(2))
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .for_each(|(f, t, &m, w)| {
                let (mut sf, mut st) = (Vec3::zeros(), Vec3::zeros());
                for &i in &members[w[0] as usize..w[1] as usize] {
                    let i = i as usize;
                    let fi = p.forces[i] - gravity * p.masses[i];
                    sf += fi;
                    st += p.torques[i] + arms[i].cross(&fi);
                }
                *f = sf + gravity * m;
                *t = st;
            });
    }

    /// The rotation's half kick, L += τ h, for every body.
    pub(crate) fn kick(&mut self, b: &Particles, h: f64) {
        (&mut self.momenta, &b.torques).into_par_iter().with_min_len(MIN_LEN).for_each(|(l, t)| *l += t * h);
    }

    /// The rotation over a step `dt` at the torques `b.torques`, in one pass over the bodies:
    /// the half kick L += τ dt/2, a free rotation over `dt` at that L, and, with
    /// `second_kick`, the second half kick (the same operations as three passes, so the
    /// same bits).
    pub(crate) fn turn(&mut self, b: &Particles, dt: f64, second_kick: bool) {
        let h = 0.5 * dt;
        (
            self.orientations.par_chunks_mut(MIN_LEN),
            self.momenta.par_chunks_mut(MIN_LEN),
            self.moments.par_chunks(MIN_LEN),
            b.torques.par_chunks(MIN_LEN),
        )
            .into_par_iter()
            .for_each(|(q, l, i, t)| {
                l.iter_mut().zip(t).for_each(|(l, t)| *l += t * h);
                crate::rigid::free_rotations(q, l, i, dt);
                if second_kick {
                    l.iter_mut().zip(t).for_each(|(l, t)| *l += t * h);
                }
            });
    }

    /// The first clump whose orientation or angular momentum is not finite, as the
    /// integrators' check reports a non-finite particle.
    pub(crate) fn check_rotation(&self, bodies: &Particles) -> Result<()> {
        for (k, (q, l)) in self.orientations.iter().zip(&self.momenta).enumerate() {
            let c = q.coords;
            if !(c.iter().all(|v| v.is_finite()) && crate::math::is_finite(l)) {
                return Err(crate::error::Error::NonFiniteState {
                    id: bodies.ids[k],
                    what: "clump orientation or angular momentum",
                    step: 0,
                });
            }
        }
        Ok(())
    }
}

/// The force field the integrator sees in a clump simulation: it places the members from
/// the bodies it is given, evaluates the members' forces with `inner`, and sums them to
/// the bodies.
pub(crate) struct ClumpField<'a, F, G> {
    pub(crate) inner: F,
    pub(crate) members: &'a mut Particles,
    pub(crate) rigid: &'a mut Rigid,
    pub(crate) geometry: &'a G,
    pub(crate) gravity: Vec3,
    /// The members are where the bodies are (placed at the end of the last step, and
    /// nothing has moved since): the first evaluation need not place them again.
    pub(crate) placed: bool,
}

impl<F: ForceField, G: Geometry> ForceField for ClumpField<'_, F, G> {
    fn compute(&mut self, bodies: &mut Particles, history_dt: f64) -> Result<()> {
        if !std::mem::take(&mut self.placed) {
            self.rigid.place(self.geometry, bodies, self.members);
        }
        let r = self.inner.compute(self.members, history_dt);
        self.rigid.reduce(bodies, self.members, &self.gravity);
        r
    }
}

impl<L: crate::contact::ContactLaw, G: Geometry, I: crate::integrator::Integrator> super::Simulation<L, G, I> {
    /// The grains: in a clump simulation one entry per clump (centre of mass, its velocity
    /// and angular velocity, mass, bounding radius as `radii`, species, summed force and
    /// torque about the centre of mass; the moment of inertia is the mean principal moment),
    /// otherwise the particles themselves. Dispersion and mixing measures read these.
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// use drumdem::particles::clump::ClumpTemplate;
    /// let dimers = Species::new("dimer", 2500.0, SizeDistribution::monodisperse(3e-3))
    ///     .with_shape(ClumpTemplate::dimer(1.0, 1.0)?);
    /// let sim = SimulationBuilder::new()
    ///     .geometry(Drum::capped(0.02, 0.02, rpm(10.0)))
    ///     .species(dimers)
    ///     .fill(Fill::lattice(50))
    ///     .build()?;
    /// assert_eq!(sim.grains().len(), 50);
    /// assert_eq!(sim.particles().len(), 100); // two spheres per dimer
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn grains(&self) -> &Particles {
        self.clumps.as_ref().map_or(&self.particles, |c| &c.bodies)
    }

    /// Each clump's orientation (its principal frame to space), in grain order; `None`
    /// without clumps.
    pub fn orientations(&self) -> Option<&[Quat]> {
        self.clumps.as_ref().map(|c| c.rigid.orientations.as_slice())
    }

    /// Each clump's angular momentum about its centre of mass, space frame, kg m²/s; `None`
    /// without clumps.
    pub fn clump_angular_momenta(&self) -> Option<&[Vec3]> {
        self.clumps.as_ref().map(|c| c.rigid.momenta.as_slice())
    }

    /// Each clump's principal moments of inertia, kg m²; `None` without clumps.
    pub fn principal_moments(&self) -> Option<&[Vec3]> {
        self.clumps.as_ref().map(|c| c.rigid.moments.as_slice())
    }

    /// Kinetic energy of the grains, translational plus rotational, J: for clumps
    /// Σ ½ M V² + ½ L · ω, for spheres [`Particles::kinetic_energy`].
    pub fn kinetic_energy(&self) -> f64 {
        match &self.clumps {
            None => self.particles.kinetic_energy(),
            Some(c) => {
                let b = &c.bodies;
                (0..b.len())
                    .map(|k| {
                        0.5 * b.masses[k] * b.velocities[k].norm_squared()
                            + 0.5 * c.rigid.momenta[k].dot(&b.angular_velocities[k])
                    })
                    .sum()
            }
        }
    }
}

impl Clumps {
    /// One step of the clumps (see the module documentation) with `forces` for their
    /// `members`, once the simulation's step has begun (the rebuild test, a sort); the
    /// members are placed where the bodies end up. The simulation advances its clock.
    pub(crate) fn step<L: crate::contact::ContactLaw, G: Geometry, I: crate::integrator::Integrator>(
        &mut self,
        forces: crate::engine::Forces<'_, L, G>,
        members: &mut Particles,
        integrator: &mut I,
        dt: f64,
    ) -> Result<()> {
        let Clumps { bodies, rigid } = self;
        let model = forces.model;
        if !I::FORCES_BEFORE_MOVING {
            // Velocity Verlet: the rotation's first half kick and drift with the drift.
            rigid.turn(bodies, dt, false);
        }
        // Members are placed at the end of every step (and at the build and a restore);
        // only velocity Verlet has moved the bodies since.
        let mut field = ClumpField {
            inner: forces,
            members: &mut *members,
            rigid: &mut *rigid,
            geometry: &model.geometry,
            gravity: model.gravity,
            placed: I::FORCES_BEFORE_MOVING,
        };
        let stepped = integrator.step(bodies, &mut field, dt);
        if I::FORCES_BEFORE_MOVING {
            // The whole kick-rotate-kick at the torques of the step's start.
            rigid.turn(bodies, dt, true);
        } else {
            rigid.kick(bodies, 0.5 * dt);
        }
        // The bodies' translation as the sphere step checks it: by the integrator itself
        // where it reports non-finite state, else here; then the rotation.
        stepped
            .and_then(|()| if I::CHECKS_FINITE { Ok(()) } else { crate::integrator::first_non_finite(bodies) })
            .and_then(|()| rigid.check_rotation(bodies))?;
        // The members where the bodies now are: the next step's rebuild test, the observers
        // and every read-out of the spheres see them.
        rigid.place(&model.geometry, bodies, members);
        Ok(())
    }
}

/// The members and clumps of `inits`: each init is one grain, a clump of its species' shape
/// (a lone sphere for a species without one) scaled to the volume of the sphere of its
/// radius, turned to a uniformly random orientation (drawn from `seed`, grain by grain),
/// with its velocity and angular velocity.
pub(crate) fn build<G: Geometry>(
    inits: &[crate::particles::ParticleInit],
    species: &[crate::particles::Species],
    densities: &[f64],
    geometry: &G,
    seed: u64,
) -> Result<(Particles, Clumps)> {
    use crate::particles::ParticleInit;
    use crate::particles::clump::ClumpTemplate;
    use rand::SeedableRng;
    let sphere = ClumpTemplate::sphere(1.0)?;
    let volume = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    // The orientations' own stream ("clumps"), apart from the fill's.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x636c_756d_7073);
    let n: usize = inits
        .iter()
        .map(|q| species.get(usize::from(q.species)).and_then(|s| s.shape.as_ref()).map_or(1, |t| t.spheres().len()))
        .sum();
    let (mut body_inits, mut member_inits) = (Vec::with_capacity(inits.len()), Vec::with_capacity(n));
    let (mut orientations, mut momenta, mut moments) = (Vec::new(), Vec::new(), Vec::new());
    let (mut offsets, mut owner) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for (b, q) in inits.iter().enumerate() {
        let s = usize::from(q.species);
        let t = species.get(s).and_then(|sp| sp.shape.as_ref()).unwrap_or(&sphere);
        let rho = q.density.unwrap_or(densities[s.min(densities.len() - 1)]);
        let scale = q.radius / t.equivalent_radius();
        let mass = t.mass(rho) * scale.powi(3);
        let inertia = t.principal_moments(rho) * scale.powi(5);
        // Drawn for every clump, given or not, so that one given orientation leaves the
        // others' draws alone.
        let drawn = if t.spheres().len() == 1 { Quat::identity() } else { random_orientation(&mut rng) };
        let orientation = q.orientation.unwrap_or(drawn);
        momenta.push(crate::rigid::angular_momentum(&orientation, &q.angular_velocity, &inertia));
        let rb = t.bounding_radius() * scale;
        body_inits.push(
            ParticleInit::at_rest(q.position, rb)
                .with_velocity(q.velocity)
                .with_angular_velocity(q.angular_velocity)
                .with_species(q.species)
                .with_density(mass / volume(rb)),
        );
        for m in t.spheres() {
            let (off, r) = (m.offset * scale, m.radius * scale);
            let arm = orientation * off;
            member_inits.push(
                ParticleInit::at_rest(q.position + arm, r)
                    .with_velocity(q.velocity + q.angular_velocity.cross(&arm))
                    .with_angular_velocity(q.angular_velocity)
                    .with_species(q.species)
                    .with_density(mass / volume(r)),
            );
            offsets.push(off);
            owner.push(b as u32);
        }
        orientations.push(orientation);
        moments.push(inertia);
    }
    let period = geometry.period();
    let mut bodies = Particles::from_inits(&body_inits, densities, period)?;
    // The table's moment of inertia: the mean principal moment (its spins are derived from
    // L, whatever the integrator does to them; read-outs of the table use it).
    for (w, i) in bodies.inv_inertias.iter_mut().zip(&moments) {
        *w = 3.0 / (i.x + i.y + i.z);
    }
    let mut members = Particles::from_inits(&member_inits, densities, period)?;
    members.bodies = owner;
    let clumps = Clumps::new(bodies, orientations, momenta, moments, offsets, &mut members, geometry);
    Ok((members, clumps))
}

/// A uniformly random rotation (Shoemake's method: three uniform numbers).
fn random_orientation(rng: &mut rand_chacha::ChaCha8Rng) -> Quat {
    use rand::RngExt;
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    Quat::new_normalize(crate::math::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

impl Clumps {
    /// The clumps' section of a checkpoint (format 5): the body count, the bodies' columns,
    /// then per body its orientation (w, i, j, k), angular momentum and principal moments,
    /// then per member sphere its offset.
    pub(crate) fn save(clumps: Option<&Clumps>, w: &mut crate::checkpoint::Writer) {
        let Some(c) = clumps else {
            w.u64(0);
            return;
        };
        w.u64(c.bodies.len() as u64);
        c.bodies.save_columns(w);
        for q in &c.rigid.orientations {
            let q = q.quaternion();
            w.f64s(&[q.w, q.i, q.j, q.k]);
        }
        for v in c.rigid.momenta.iter().chain(&c.rigid.moments).chain(&c.rigid.offsets) {
            w.f64s(v.as_slice());
        }
    }

    /// Reads the section [`Clumps::save`] writes for `members` (already read), checks it,
    /// and places the members from it (the same bits as saved, which were placed so).
    pub(crate) fn load<G: Geometry>(
        r: &mut crate::checkpoint::Reader<'_>,
        members: &mut Particles,
        geometry: &G,
    ) -> Result<Option<Clumps>> {
        use crate::error::Error;
        let nb = r.u64()? as usize;
        if nb == 0 {
            if let Some(i) = members.bodies.iter().position(|&b| b != crate::neighbour::NO_BODY) {
                return Err(Error::checkpoint(format!(
                    "particle {} belongs to a clump, but no clumps saved",
                    members.ids[i]
                )));
            }
            return Ok(None);
        }
        if nb > members.len() {
            return Err(Error::checkpoint(format!("{nb} clumps for {} spheres", members.len())));
        }
        let bodies = Particles::load_columns(r, nb, members.period)?;
        let read3 = |r: &mut crate::checkpoint::Reader<'_>, what: &str, n: usize| -> Result<Vec<Vec3>> {
            let mut out = Vec::with_capacity(n);
            for _ in 0..n {
                let v = r.f64s(Some(3), what)?;
                out.push(Vec3::new(v[0], v[1], v[2]));
            }
            Ok(out)
        };
        let mut orientations = Vec::with_capacity(nb);
        for k in 0..nb {
            let v = r.f64s(Some(4), "clump orientation")?;
            let norm = v.iter().map(|c| c * c).sum::<f64>().sqrt();
            if !(v.iter().all(|c| c.is_finite()) && (norm - 1.0).abs() < 1e-9) {
                return Err(Error::checkpoint(format!("clump {k}: orientation {v:?} is not a unit quaternion")));
            }
            orientations.push(Quat::new_unchecked(crate::math::Quaternion::new(v[0], v[1], v[2], v[3])));
        }
        let momenta = read3(r, "clump angular momentum", nb)?;
        let moments = read3(r, "clump principal moments", nb)?;
        let offsets = read3(r, "clump member offset", members.len())?;
        for (k, (l, i)) in momenta.iter().zip(&moments).enumerate() {
            if !(crate::math::is_finite(l) && i.iter().all(|m| m.is_finite() && *m > 0.0)) {
                return Err(Error::checkpoint(format!(
                    "clump {k}: angular momentum {l:?} or moments {i:?} out of range"
                )));
            }
        }
        if let Some(i) = members.bodies.iter().position(|&b| b as usize >= nb) {
            return Err(Error::checkpoint(format!("particle {}: clump {} of {nb}", members.ids[i], members.bodies[i])));
        }
        if let Some(i) = offsets.iter().position(|o| !crate::math::is_finite(o)) {
            return Err(Error::checkpoint(format!("particle {}: clump offset {:?}", members.ids[i], offsets[i])));
        }
        if let Some(k) = (0..nb)
            .find(|&k| !crate::math::is_finite(&bodies.positions[k]) || !crate::math::is_finite(&bodies.velocities[k]))
        {
            return Err(Error::checkpoint(format!("clump {k}: position or velocity not finite")));
        }
        Ok(Some(Clumps::new(bodies, orientations, momenta, moments, offsets, members, geometry)))
    }
}
