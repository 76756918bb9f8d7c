//! Contact laws: the force between two touching bodies, and its per-contact history.
//!
//! A [`ContactLaw`] turns the kinematics of one contact ([`Kinematics`]: normal, overlap,
//! relative velocity of the contact points, effective mass) into the force on body *i*,
//! updating the contact's history. It never searches for contacts: the neighbour list
//! ([`crate::neighbour`]) hands it candidate pairs and the kernels here reject those that do
//! not touch.
//!
//! # Conventions
//! * **n** = (x_i − x_j)/|x_i − x_j| points from j to i (from the wall into the particle).
//! * δ_n = r_i + r_j − |x_i − x_j| > 0 in contact.
//! * Lever arms run from each centre to the contact point, the middle of the overlap:
//!   a_i = r_i − δ_n/2, a_j = r_j − δ_n/2 (a_i + a_j = |x_i − x_j|). With these arms the
//!   torques conserve angular momentum exactly and the work of the tangential force equals
//!   **F**_t · **v**_t. (The paper writes r_i; the difference is δ_n/2.)
//! * **v** = (v_i − v_j) − (a_i ω_i + a_j ω_j) × **n** is the velocity of i's contact point
//!   relative to j's; v_n = **v**·**n** < 0 while approaching.
//! * Torques: τ_i = −a_i **n** × **F**, τ_j = −a_j **n** × **F**, with **F** the force on i.
//!
//! The paper's law is [`LinearSpringDashpot`] (Eqs. 1–2 of Third et al. 2010), in
//! `contact/linear.rs`: the **tangential spring** is [`LinearSpringDashpot`]'s
//! `ContactLaw::force` with [`project_spring`], advanced by the second-order midpoint update
//! or, selectable, by LAMMPS' explicit one ([`TangentialUpdate`]). A new law is a new file beside it that
//! implements [`ContactLaw`]; the engine calls it through the batched kernels, monomorphised
//! for the law, so it costs nothing when a scene does not use it.

pub mod adhesion;
mod bridge;
mod composed;
mod fixed;
mod hertz;
pub(crate) mod kernel;
mod linear;
pub mod normal;
mod rolling;
mod sjkr;
mod table;
pub mod tangential;

pub use adhesion::{LiquidBridge, Sjkr};
pub use composed::Contact;
pub use hertz::{FrictionLimit, HertzMindlin, Material};
pub use linear::{CoulombCap, LinearSpringDashpot, TangentialUpdate, cutoff_collision, project_spring};
pub use rolling::{Cdt, ConstantRollingTorque, ElasticPlasticRolling, Epsd, NoRolling, RollingModel, RollingStiffness};
pub use table::PairTable;

use crate::error::Result;
use crate::math::Vec3;
use kernel::{pair_kernel, wall_kernel};

/// What a contact law needs to know about one contact.
///
/// Body *i* is a particle; body *j* is another particle or a wall (infinite radius and
/// mass, no spin). Built by the engine; [`Kinematics::new`] and the `with_*` methods build
/// one by hand (for tests of a law).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Kinematics {
    /// Unit normal from j to i (from the wall into the particle).
    pub normal: Vec3,
    /// Overlap δ_n, m: > 0 in contact; ≤ 0 (minus the gap between the surfaces) only for a
    /// law that acts across a gap ([`ContactLaw::HAS_REACH`]).
    pub overlap: f64,
    /// Velocity of i's contact point relative to j's, m/s.
    pub velocity: Vec3,
    /// Effective mass m_ij (1/m_ij = 1/m_i + 1/m_j; m_i for a wall), kg.
    pub effective_mass: f64,
    /// Radii r_i and r_j (`f64::INFINITY` for a wall), m.
    pub radii: [f64; 2],
    /// Masses m_i and m_j (`f64::INFINITY` for a wall), kg.
    pub masses: [f64; 2],
    /// Angular velocities ω_i and ω_j, rad/s: what a rolling-resistance law needs. For a
    /// wall, ω_j is the wall's own ([`crate::geometry::WallContact::wall_angular_velocity`])
    /// for a law with [`ContactLaw::HAS_TORQUE`], and zero otherwise.
    pub angular_velocities: [Vec3; 2],
    /// Stable particle ids of i and j ([`Kinematics::NO_ID`] for a wall). The engine gathers
    /// them only for a law whose [`ContactLaw::NEEDS_IDS`] is true; otherwise both read
    /// `NO_ID`.
    pub ids: [u32; 2],
    /// Species of i and j ([`Kinematics::WALL_SPECIES`] for a wall). The engine gathers them
    /// only for a law whose [`ContactLaw::NEEDS_SPECIES`] is true; otherwise both read 0.
    pub species: [u16; 2],
    /// For a wall contact, the wall (an index into the geometry's
    /// [`crate::geometry::Geometry::walls`]); `None` for a pair.
    pub wall: Option<crate::geometry::WallId>,
}

impl Kinematics {
    /// The id of a wall, or of a body whose id was not gathered.
    pub const NO_ID: u32 = u32::MAX;
    /// The species a wall reads as in [`Kinematics::species`].
    pub const WALL_SPECIES: u16 = u16::MAX;

    /// A contact with the given normal (unit, from j to i), overlap (m), relative velocity of
    /// the contact points (m/s) and effective mass (kg); radii, masses and spins of the two
    /// bodies unknown (NaN, zero spin), ids [`Self::NO_ID`], no wall.
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// let k = Kinematics::new(vec3(1.0, 0.0, 0.0), 1e-5, vec3(-0.1, 0.0, 0.0), 1.8e-5)
    ///     .with_radii(1.5e-3, 1.5e-3)
    ///     .with_masses(3.5e-5, 3.5e-5);
    /// assert!((k.effective_radius() - 0.75e-3).abs() < 1e-15);
    /// let f = LinearSpringDashpot::table1().force(&k, &mut Vec3::zeros(), 1e-5);
    /// assert!(f.x > 0.0); // repulsive along n
    /// ```
    pub fn new(normal: Vec3, overlap: f64, velocity: Vec3, effective_mass: f64) -> Self {
        Kinematics {
            normal,
            overlap,
            velocity,
            effective_mass,
            radii: [f64::NAN; 2],
            masses: [f64::NAN; 2],
            angular_velocities: [Vec3::zeros(); 2],
            ids: [Self::NO_ID; 2],
            species: [0; 2],
            wall: None,
        }
    }

    /// The same contact with radii r_i, r_j (m; `f64::INFINITY` for a wall).
    pub fn with_radii(mut self, ri: f64, rj: f64) -> Self {
        self.radii = [ri, rj];
        self
    }

    /// The same contact with masses m_i, m_j (kg; `f64::INFINITY` for a wall). The effective
    /// mass is left as given to [`Self::new`].
    pub fn with_masses(mut self, mi: f64, mj: f64) -> Self {
        self.masses = [mi, mj];
        self
    }

    /// The same contact with spins ω_i, ω_j (rad/s).
    pub fn with_angular_velocities(mut self, wi: Vec3, wj: Vec3) -> Self {
        self.angular_velocities = [wi, wj];
        self
    }

    /// The same contact between particles with ids `i` and `j`.
    pub fn with_ids(mut self, i: u32, j: u32) -> Self {
        self.ids = [i, j];
        self
    }

    /// The same contact between bodies of species `i` and `j` ([`Self::WALL_SPECIES`] for
    /// a wall).
    pub fn with_species(mut self, i: u16, j: u16) -> Self {
        self.species = [i, j];
        self
    }

    /// The same contact against a wall: j has infinite radius and mass, no spin, species
    /// [`Self::WALL_SPECIES`], and is the wall `wall`.
    pub fn against_wall(mut self, wall: crate::geometry::WallId) -> Self {
        self.radii[1] = f64::INFINITY;
        self.masses[1] = f64::INFINITY;
        self.angular_velocities[1] = Vec3::zeros();
        self.ids[1] = Self::NO_ID;
        self.species[1] = Self::WALL_SPECIES;
        self.wall = Some(wall);
        self
    }

    /// Effective radius R* = r_i r_j / (r_i + r_j) (r_i for a wall), m.
    #[inline(always)]
    pub fn effective_radius(&self) -> f64 {
        1.0 / (1.0 / self.radii[0] + 1.0 / self.radii[1])
    }
}

/// The scale of the shortest collision a scene can have, as the time-step check asks a law
/// for its collision time ([`ContactLaw::collision_time`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct CollisionScale {
    /// Effective mass m* of the pair, kg (a particle against its twin: m/2; against a wall:
    /// m).
    pub effective_mass: f64,
    /// Effective radius R* of the pair, m (r/2 for twins; r against a wall).
    pub effective_radius: f64,
    /// Impact speed the check assumes, m/s ([`crate::SimulationBuilder::impact_speed`]);
    /// a Hertz contact is shorter the faster the impact (t_c ∝ v^(−1/5)), a linear one is not.
    pub impact_speed: f64,
    /// Whether the collision is against a wall (a particle of mass m* and radius R*) rather
    /// than between twins (each of mass 2 m* and radius 2 R*): what a law with a spring on
    /// the spins needs to know the moments of inertia (at the same m* and R*, an
    /// [`ElasticPlasticRolling`] spring turns one sphere against a wall twice as fast as two
    /// twins against each other).
    pub wall: bool,
}

impl CollisionScale {
    /// A collision of twins of effective mass `m` (kg) and radius `r` (m) at `v` (m/s).
    ///
    /// ```
    /// use drumdem::contact::{CollisionScale, ContactLaw, LinearSpringDashpot};
    /// let twins = CollisionScale::new(1.75e-5, 0.75e-3, 1.0);
    /// let wall = CollisionScale::new(3.5e-5, 1.5e-3, 1.0).against_wall();
    /// let law = LinearSpringDashpot::table1();
    /// assert!(law.collision_time(&twins) < law.collision_time(&wall));
    /// ```
    pub fn new(effective_mass: f64, effective_radius: f64, impact_speed: f64) -> Self {
        CollisionScale { effective_mass, effective_radius, impact_speed, wall: false }
    }

    /// The same scale for a particle (of mass m* and radius R*) against a wall.
    pub fn against_wall(mut self) -> Self {
        self.wall = true;
        self
    }
}

/// A contact force law with per-contact history.
///
/// Implementations must return the force on body *i* and keep their history consistent:
/// the history of a new contact is `History::default()`, and the engine resets it to the
/// default when the contact ends. The engine calls the law through its batched kernels,
/// monomorphised for the law: a law pays only for what it reads (the two constants below
/// switch off what it does not need at compile time).
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::CollisionScale;
///
/// /// Frictionless Hooke spring scaled by the effective radius (no history).
/// #[derive(Debug, Clone, Copy)]
/// struct Spring { k_per_m: f64 }
///
/// impl ContactLaw for Spring {
///     type History = ();
///     fn force(&self, k: &Kinematics, _: &mut (), _: f64) -> Vec3 {
///         k.normal * self.normal_force(k)
///     }
///     fn normal_force(&self, k: &Kinematics) -> f64 {
///         self.k_per_m * k.effective_radius() * k.overlap
///     }
///     fn collision_time(&self, c: &CollisionScale) -> f64 {
///         std::f64::consts::PI * (c.effective_mass / (self.k_per_m * c.effective_radius)).sqrt()
///     }
///     fn validate(&self) -> drumdem::Result<()> {
///         Ok(())
///     }
/// }
///
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.02, 0.02, rpm(10.0)))
///     .law(Spring { k_per_m: 1e6 })
///     .fill(Fill::lattice(100))
///     .threads(1)
///     .build()?;
/// sim.run_steps(50)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
pub trait ContactLaw: Clone + Send + Sync + std::fmt::Debug + 'static {
    /// State carried by one contact from step to step (the tangential spring, or `()`).
    /// A pair's history is its first particle's (the law sees the contact from i, with
    /// `Kinematics::normal` pointing from j to i); a history of your own implements
    /// [`HistoryData`](crate::checkpoint::HistoryData), whose `reversed` gives the same
    /// contact seen from j (a neighbour rebuild that reorders the particles needs it).
    type History: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + crate::checkpoint::HistoryData + 'static;

    /// Whether the law reads [`Kinematics::ids`]. When false (the default) the engine does
    /// not gather ids, and they read [`Kinematics::NO_ID`].
    const NEEDS_IDS: bool = false;

    /// Whether the law reads [`Kinematics::species`] (a table of parameters per species
    /// pair, [`PairTable`]). When false (the default) the engine does not gather species, and
    /// they read 0.
    const NEEDS_SPECIES: bool = false;

    /// Whether the law returns a torque of its own ([`ContactLaw::force_and_torque`]), as a
    /// rolling-resistance law does. When false (the default) the engine calls
    /// [`ContactLaw::force`] and the only torques are those of the force at the contact point.
    const HAS_TORQUE: bool = false;

    /// Whether the law acts across a gap ([`ContactLaw::reach`]), as a liquid bridge does.
    /// When false (the default) the engine evaluates only touching contacts, with exactly
    /// the code it has without this constant, and never calls `reach`.
    const HAS_REACH: bool = false;

    /// The gap up to which the law acts beyond touching, m (≥ 0; only read when
    /// [`ContactLaw::HAS_REACH`] is true): the engine then evaluates every pair whose
    /// surfaces are closer than this (|x_i − x_j| < r_i + r_j + reach), and every wall a
    /// particle's surface is closer to, with a negative [`Kinematics::overlap`] (minus the
    /// gap). The Verlet skin must exceed it (refused at build), and the neighbour list is
    /// rebuilt once a particle has moved half of skin − reach. A law with a reach returns
    /// no force for a gap it does not act across, and resets nothing itself: a contact
    /// beyond the reach drops its history as a contact that ended does. The default is 0.
    fn reach(&self) -> f64 {
        0.0
    }

    /// Force on body i (N) for a frictional contact, advancing `history` by `dt` (s).
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3;

    /// Force on body i (N) and a torque on i (N m) beyond that of the force at the contact
    /// point; body j receives the opposite torque (so the pair conserves angular momentum).
    /// Called instead of [`ContactLaw::force`] only when [`ContactLaw::HAS_TORQUE`] is true.
    /// The default returns `force` and no torque.
    fn force_and_torque(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> (Vec3, Vec3) {
        (self.force(k, history, dt), Vec3::zeros())
    }

    /// Normal force magnitude (N) for a frictionless contact (end plates).
    fn normal_force(&self, k: &Kinematics) -> f64;

    /// The normal stiffness of the contact `k`, N/m: k_n of a linear law, 4/3 E* √(R* δ) of
    /// Hertz–Mindlin; what a rolling spring is scaled by
    /// ([`ElasticPlasticRolling`]). The default is the secant stiffness
    /// [`ContactLaw::normal_force`] / δ.
    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        self.normal_force(k) / k.overlap
    }

    /// The tangential stiffness of the contact `k`, N/m: k_t of a linear law, 8 G* √(R* δ)
    /// of Hertz–Mindlin; what LIGGGHTS' `epsd2` rolling spring is scaled by
    /// ([`RollingStiffness::Tangential`]). `None` (the default) for a law without a
    /// tangential spring: such a law cannot carry that rolling model (refused at build).
    fn tangential_stiffness(&self, _k: &Kinematics) -> Option<f64> {
        None
    }

    /// The law's tangential-spring update, for the builder's check against the integrator
    /// ([`crate::Integrator::positions_lead_springs`]): `Some(Midpoint)` when any of its
    /// springs uses the midpoint update; `None` (the default) for a law without one.
    fn tangential_update(&self) -> Option<TangentialUpdate> {
        None
    }

    /// The length of the tangential spring stored in `history`, m, or `None` (the default)
    /// for a history without one. A restore refuses a contact whose spring is longer than
    /// the pair's summed radii (a wall contact: the particle's diameter): Coulomb's cap
    /// keeps a spring at μ F_n / k_t ≤ μ (k_n / k_t) δ_n, a few overlaps, and the overlap
    /// guard keeps δ_n a fraction of the smaller radius, so no run stores a longer one.
    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        let _ = history;
        None
    }

    /// Duration of a binary collision at the scale `c` (effective mass and radius, impact
    /// speed), s: the time-step check compares dt with the shortest of these over every kind
    /// of particle (mass and radius), against its twin and against a wall. A law with a
    /// spring of its own that can be faster than the collision returns that spring's half
    /// period when it is shorter ([`ElasticPlasticRolling`] does), so that dt resolves it
    /// too. It must be finite and > 0 (a NaN is refused at build, not taken as no limit).
    fn collision_time(&self, c: &CollisionScale) -> f64;

    /// Checks the law's parameters.
    fn validate(&self) -> Result<()>;

    /// Calls `visitor` with this law, or with a law that gives bitwise the same forces and
    /// torques but holds the run-time choices that select code paths (the form of the
    /// Coulomb limit, say) as compile-time constants. Code generic over the law then
    /// compiles without a branch on them inside its loops: the engine's batched kernels
    /// evaluate eight contacts side by side in vector registers only when no such branch
    /// is left. The default calls `visitor.visit(self)`; a law with such a choice matches
    /// on it once here ([`HertzMindlin`] does, on its [`FrictionLimit`]).
    #[inline(always)]
    fn visit_fixed<V: LawVisitor<Self::History>>(&self, visitor: V) -> V::Output {
        visitor.visit(self)
    }

    /// [`ContactLaw::visit_fixed`] for a [`PairTable`] of this law: calls `visitor` with
    /// `table`, or with a table that gives bitwise the same forces and torques but holds the
    /// run-time choices its entries share as constants. The default calls
    /// `visitor.visit(table)`; [`HertzMindlin`] and the composed [`Contact`] fix the choice
    /// their [`visit_fixed`](ContactLaw::visit_fixed) fixes when every entry makes the same
    /// one, for tables of up to three species.
    #[inline(always)]
    fn visit_fixed_table<V: LawVisitor<Self::History>>(table: &PairTable<Self>, visitor: V) -> V::Output
    where
        Self: Sized,
    {
        visitor.visit(table)
    }

    /// Checks that the law covers every species of a scene with `count` species (0..count);
    /// the builder calls it. The default accepts any count (a law that does not read
    /// species).
    fn check_species(&self, count: usize) -> Result<()> {
        let _ = count;
        Ok(())
    }
}

/// Code generic over a contact law with history `H`, run by [`ContactLaw::visit_fixed`]
/// with the law or with an equivalent whose run-time choices are constants.
///
/// ```
/// use drumdem::contact::{ContactLaw, HertzMindlin, LawVisitor};
///
/// struct Name;
/// impl LawVisitor<drumdem::math::Vec3> for Name {
///     type Output = &'static str;
///     fn visit<L: ContactLaw<History = drumdem::math::Vec3>>(self, _law: &L) -> &'static str {
///         std::any::type_name::<L>()
///     }
/// }
/// let law = HertzMindlin::new(1e7, 4e6, 0.6, 0.5);
/// assert!(!law.visit_fixed(Name).is_empty());
/// ```
pub trait LawVisitor<H> {
    /// What the visit returns.
    type Output;
    /// Runs with `law`.
    fn visit<L: ContactLaw<History = H>>(self, law: &L) -> Self::Output;
}

/// One rigid sphere's state, for evaluating a single contact outside a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Body {
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Species (0 in a one-species scene); what a [`PairTable`] reads.
    pub species: u16,
}

impl Body {
    /// A sphere of `radius` (m) and `mass` (kg) at `position` (m), moving at `velocity`
    /// (m/s) and spinning at `angular_velocity` (rad/s), of species 0.
    ///
    /// ```
    /// use drumdem::contact::{Body, evaluate_pair};
    /// use drumdem::prelude::*;
    /// let a = Body::new(vec3(0.0, 0.0, 0.0), vec3(0.1, 0.0, 0.0), Vec3::zeros(), 1.5e-3, 3.5e-5);
    /// let b = Body::new(vec3(2.9e-3, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), 1.5e-3, 3.5e-5).with_species(1);
    /// assert_eq!(b.species, 1);
    /// let mut spring = Vec3::zeros();
    /// let f = evaluate_pair(&LinearSpringDashpot::table1(), &a, &b, &mut spring, 1e-5);
    /// assert!(f.force_i.x < 0.0, "pushed back");
    /// ```
    pub fn new(position: Vec3, velocity: Vec3, angular_velocity: Vec3, radius: f64, mass: f64) -> Self {
        Body { position, velocity, angular_velocity, radius, mass, species: 0 }
    }
    /// The same sphere of species `species`.
    pub fn with_species(mut self, species: u16) -> Self {
        self.species = species;
        self
    }
}

/// Forces and torques of one pair contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct PairForces {
    /// Force on i, N.
    pub force_i: Vec3,
    /// Force on j (= −force_i), N.
    pub force_j: Vec3,
    /// Torque on i about its centre, N m.
    pub torque_i: Vec3,
    /// Torque on j about its centre, N m.
    pub torque_j: Vec3,
    /// Overlap δ_n (≤ 0 when apart), m.
    pub overlap: f64,
}

/// Evaluates one particle–particle contact: two bodies' states in, forces and torques out.
///
/// `history` is the contact's history (default for a new contact); it is advanced by `dt`
/// (s) and reset when the bodies are apart, in which case all forces are zero. No periodic
/// image is applied. The law sees no particle ids ([`Kinematics::NO_ID`]).
pub fn evaluate_pair<L: ContactLaw>(law: &L, a: &Body, b: &Body, history: &mut L::History, dt: f64) -> PairForces {
    let d = a.position - b.position;
    match pair_kernel(
        law,
        d,
        [a.radius, b.radius],
        [a.mass, b.mass],
        &a.velocity,
        &b.velocity,
        &a.angular_velocity,
        &b.angular_velocity,
        [a.species, b.species],
        history,
        dt,
    ) {
        Some((f, ti, tj, overlap)) => PairForces { force_i: f, force_j: -f, torque_i: ti, torque_j: tj, overlap },
        None => PairForces { overlap: a.radius + b.radius - d.norm(), ..Default::default() },
    }
}

/// Evaluates one particle–wall contact: the wall has infinite mass and radius and moves at
/// `wall.wall_velocity` at the contact point. Returns (force, torque) on the particle.
pub fn evaluate_wall<L: ContactLaw>(
    law: &L,
    body: &Body,
    wall: &crate::geometry::WallContact,
    history: &mut L::History,
    dt: f64,
) -> (Vec3, Vec3) {
    wall_kernel(
        law,
        wall,
        body.radius,
        &body.velocity,
        &body.angular_velocity,
        body.mass,
        Kinematics::NO_ID,
        body.species,
        history,
        dt,
    )
}
