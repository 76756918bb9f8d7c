//! Rolling resistance: a torque against the relative rolling of two bodies, composed with any
//! contact law (which still gives the force).
//!
//! The relative rolling velocity is **ω**_r = (**ω**_i − **ω**_j) with its component along
//! the normal (twisting) removed; against a wall **ω**_j is the wall's own angular velocity
//! (the drum shell's Ω ẑ), so a particle carried round with the shell feels none. Both
//! models return a torque on i and the opposite on j (a wall takes its share), so the pair
//! conserves angular momentum, and both bound the torque by μ_r R* F_n, with R* the effective
//! radius and F_n the wrapped law's normal force.

use super::{CollisionScale, ContactLaw, Kinematics, LawVisitor, project_spring};
use crate::error::{Error, Result};
use crate::geometry::WallId;
use crate::math::Vec3;

/// The rolling part of ω_i − ω_j, rad/s.
#[inline(always)]
fn rolling_velocity(k: &Kinematics) -> Vec3 {
    let w = k.angular_velocities[0] - k.angular_velocities[1];
    w - k.normal * w.dot(&k.normal)
}

/// 1/I_i + 1/I_j of two solid spheres (I = 2/5 m r²; a wall adds nothing), 1/(kg m²).
#[inline(always)]
fn inverse_inertia(k: &Kinematics) -> f64 {
    let inv = |m: f64, r: f64| if m.is_finite() { 1.0 / (0.4 * m * r * r) } else { 0.0 };
    inv(k.masses[0], k.radii[0]) + inv(k.masses[1], k.radii[1])
}

/// 1/I_r of the rolling dashpot: each sphere's moment of inertia about the contact point,
/// I + m r² = 7/5 m r² (Ai et al. 2011; LIGGGHTS' `epsd`), a wall adding nothing,
/// 1/(kg m²).
#[inline(always)]
fn inverse_rolling_inertia(k: &Kinematics) -> f64 {
    let inv = |m: f64, r: f64| if m.is_finite() { 1.0 / (1.4 * m * r * r) } else { 0.0 };
    inv(k.masses[0], k.radii[0]) + inv(k.masses[1], k.radii[1])
}

/// μ_r in [0, 1]: μ_r R* is the lever arm of the resisting torque, the offset of the normal
/// force's line of action, which cannot leave the contact (measured coefficients lie far
/// below 1). With the default `epsd` stiffness (2.25 k_n μ_r² R*²) it also keeps the rolling
/// spring from outgrowing the normal one: μ_r = 1e300 ended in an overlap error. (A large
/// coefficient c of `RollingStiffness::Normal` can still stiffen it; the time-step check
/// then resolves the spring's period, [`ElasticPlasticRolling`]'s `collision_time`.)
fn check_mu_r(mu_r: f64) -> Result<()> {
    if !(mu_r.is_finite() && (0.0..=1.0).contains(&mu_r)) {
        return Err(Error::OutOfRange {
            name: "rolling friction coefficient mu_r",
            value: mu_r,
            range: "[0, 1] (mu_r R* is the torque's lever arm, inside the contact)",
        });
    }
    Ok(())
}

/// A rolling part of a contact law ([`super::Contact`]): a torque on body i (body j takes
/// the opposite) from the rolling of the two bodies, given the contact's normal force.
pub trait RollingModel: Clone + Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    /// What the part keeps per contact (`()` for none).
    type History: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + crate::checkpoint::HistoryData + 'static;
    /// Whether the part gives a torque at all (false: the law has no torque of its own).
    const TORQUE: bool;
    /// The torque on i (N m) of the contact `k` with normal force `fn_mag` (N) under `law`
    /// (whose stiffnesses a rolling spring reads), advancing `history` by `dt` (s).
    fn torque<L: ContactLaw>(&self, law: &L, k: &Kinematics, fn_mag: f64, history: &mut Self::History, dt: f64)
    -> Vec3;
    /// The shortest of `t_col` (the law's collision time, s) and the part's own spring's
    /// half period at the scale `c`, under `law`.
    fn collision_time<L: ContactLaw>(&self, law: &L, c: &CollisionScale, t_col: f64) -> f64 {
        let _ = (law, c);
        t_col
    }
    /// Checks the parameters under `law`.
    fn validate<L: ContactLaw>(&self, law: &L) -> Result<()>;
}

/// No rolling resistance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoRolling;

impl RollingModel for NoRolling {
    type History = ();
    const TORQUE: bool = false;
    #[inline(always)]
    fn torque<L: ContactLaw>(&self, _: &L, _: &Kinematics, _: f64, _: &mut (), _: f64) -> Vec3 {
        Vec3::zeros()
    }
    fn validate<L: ContactLaw>(&self, _: &L) -> Result<()> {
        Ok(())
    }
}

/// LIGGGHTS' `cdt` as a part: a torque μ_r R* F_n against the rolling velocity, limited to a
/// quarter of what stops the rolling in one step (see [`ConstantRollingTorque`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Cdt {
    /// Rolling friction coefficient μ_r, in [0, 1].
    pub mu_r: f64,
}

impl Cdt {
    /// Rolling friction coefficient `mu_r`.
    pub fn new(mu_r: f64) -> Self {
        Cdt { mu_r }
    }
}

impl RollingModel for Cdt {
    type History = ();
    const TORQUE: bool = true;
    #[inline(always)]
    fn torque<L: ContactLaw>(&self, _: &L, k: &Kinematics, fn_mag: f64, _: &mut (), dt: f64) -> Vec3 {
        let wr = rolling_velocity(k);
        let w = wr.norm();
        let mut tau = self.mu_r * k.effective_radius() * fn_mag;
        if dt > 0.0 {
            tau = tau.min(0.25 * w / (dt * inverse_inertia(k)));
        }
        if w > 0.0 { wr * (-tau / w) } else { Vec3::zeros() }
    }
    fn validate<L: ContactLaw>(&self, _: &L) -> Result<()> {
        check_mu_r(self.mu_r)
    }
}

/// LIGGGHTS' `epsd`, `epsd2` and `epsd3` as a part: the elastic–plastic rolling spring of
/// [`ElasticPlasticRolling`], kept per contact.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Epsd {
    /// Rolling friction coefficient μ_r, in [0, 1].
    pub mu_r: f64,
    /// Rolling damping ratio η_r, in [0, 1).
    pub damping_ratio: f64,
    /// The spring's stiffness.
    pub stiffness: RollingStiffness,
}

impl Epsd {
    /// `epsd`: k_r = 2.25 k_n μ_r² R*², no dashpot.
    pub fn new(mu_r: f64) -> Self {
        Epsd { mu_r, damping_ratio: 0.0, stiffness: RollingStiffness::Normal(2.25) }
    }
    /// `epsd2`: k_r = k_t R*², no dashpot.
    pub fn epsd2(mu_r: f64) -> Self {
        Epsd { mu_r, damping_ratio: 0.0, stiffness: RollingStiffness::Tangential }
    }
}

impl RollingModel for Epsd {
    /// The rolling spring **M**_r, N m.
    type History = Vec3;
    const TORQUE: bool = true;
    #[inline(always)]
    fn torque<L: ContactLaw>(&self, law: &L, k: &Kinematics, fn_mag: f64, history: &mut Vec3, dt: f64) -> Vec3 {
        let r = k.effective_radius();
        let wr = rolling_velocity(k);
        // Without a branch (every candidate computed, one chosen), so that a batch of
        // contacts runs side by side in vector registers: a branch on the cap kept the
        // `epsd2` law at 0.47 of the bare Hertz law's speed (`option_cost`, 2026-12-24).
        // Each choice's arithmetic is the one of the branch it replaces.
        let (c, tangential) = match self.stiffness {
            RollingStiffness::Normal(c) => (c, false),
            RollingStiffness::Tangential => (0.0, true),
        };
        let by_normal = c * law.normal_stiffness(k) * self.mu_r * self.mu_r * r * r;
        // Refused at build for a law without one; 0 (no spring) if reached all the same.
        let by_tangential = law.tangential_stiffness(k).unwrap_or(0.0) * r * r;
        let kr = if tangential { by_tangential } else { by_normal };
        let spring = project_spring(*history, &k.normal) - wr * (kr * dt);
        let limit = self.mu_r * r * fn_mag;
        let m2 = spring.norm_squared();
        let sliding = m2 > limit * limit;
        let capped = spring * (limit / m2.sqrt());
        *history = if sliding { capped } else { spring };
        let cr = 2.0 * self.damping_ratio * (kr / inverse_rolling_inertia(k)).sqrt();
        let damped = spring - wr * cr;
        let held = if self.damping_ratio > 0.0 { damped } else { spring };
        if sliding { capped } else { held }
    }
    fn collision_time<L: ContactLaw>(&self, law: &L, c: &CollisionScale, t_col: f64) -> f64 {
        ElasticPlasticRolling {
            law: law.clone(),
            mu_r: self.mu_r,
            damping_ratio: self.damping_ratio,
            stiffness: self.stiffness,
        }
        .rolling_collision_time(c, t_col)
    }
    fn validate<L: ContactLaw>(&self, law: &L) -> Result<()> {
        ElasticPlasticRolling {
            law: law.clone(),
            mu_r: self.mu_r,
            damping_ratio: self.damping_ratio,
            stiffness: self.stiffness,
        }
        .validate_rolling()
    }
}

/// Constant directional torque (LIGGGHTS `rolling_friction cdt`): a torque of magnitude
/// μ_r R* F_n against the relative rolling velocity, added to the law `L`. F_n is the law's
/// whole normal force, damping included (LIGGGHTS takes its elastic part k_n δ: the two
/// differ only while the overlap changes, by the normal dashpot's share).
///
/// A constant torque reverses with the rolling velocity, so near rest a plain implementation
/// chatters (the torque flips sign every step) and creeps. Here the torque is also limited to
/// a quarter of what would stop the relative rolling within one step,
/// |τ| ≤ |**ω**_r| / (4 dt (1/I_i + 1/I_j)): near rest the torque acts as a viscous one that
/// damps ω_r by at most a quarter per step, inside the stability limit of every integrator
/// here (Adams–Bashforth 3 is stable for decay rates λ dt > −6/11; a limit of a whole stop per
/// step, λ dt = −1, chatters under it and creeps). A rolling sphere then decelerates at
/// (5/7) μ_r g on a flat wall and stays at rest (`tests/suite/rolling.rs`).
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::ConstantRollingTorque;
/// let law = ConstantRollingTorque::new(LinearSpringDashpot::table1(), 0.1);
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.03, 0.03, rpm(10.0)))
///     .law(law)
///     .fill(Fill::lattice(200))
///     .threads(1)
///     .build()?;
/// sim.run_steps(100)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ConstantRollingTorque<L> {
    /// The law that gives the force.
    pub law: L,
    /// Rolling friction coefficient μ_r (dimensionless, in [0, 1]).
    pub mu_r: f64,
}

impl<L: ContactLaw> ConstantRollingTorque<L> {
    /// `law` with rolling friction coefficient `mu_r`.
    pub fn new(law: L, mu_r: f64) -> Self {
        ConstantRollingTorque { law, mu_r }
    }
}

impl<L: ContactLaw> ContactLaw for ConstantRollingTorque<L> {
    type History = L::History;
    const NEEDS_IDS: bool = L::NEEDS_IDS;
    const NEEDS_SPECIES: bool = L::NEEDS_SPECIES;
    const HAS_TORQUE: bool = true;
    const HAS_REACH: bool = L::HAS_REACH;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3 {
        self.force_and_torque(k, history, dt).0
    }

    #[inline(always)]
    fn force_and_torque(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> (Vec3, Vec3) {
        let (f, t) = self.law.force_and_torque(k, history, dt);
        let fn_mag = f.dot(&k.normal).max(0.0);
        (f, t + Cdt { mu_r: self.mu_r }.torque(&self.law, k, fn_mag, &mut (), dt))
    }

    /// Visits the wrapped law with its choices fixed ([`ContactLaw::visit_fixed`]).
    #[inline(always)]
    fn visit_fixed<V: LawVisitor<Self::History>>(&self, visitor: V) -> V::Output {
        self.law.visit_fixed(super::fixed::ConstantOver { outer: self, visitor })
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.law.normal_force(k)
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        self.law.normal_stiffness(k)
    }

    fn reach(&self) -> f64 {
        self.law.reach()
    }

    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        self.law.tangential_stiffness(k)
    }

    fn tangential_update(&self) -> Option<super::TangentialUpdate> {
        self.law.tangential_update()
    }

    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        self.law.spring_length(history)
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.law.collision_time(c)
    }

    fn validate(&self) -> Result<()> {
        self.law.validate()?;
        check_mu_r(self.mu_r)
    }

    fn check_species(&self, count: usize) -> Result<()> {
        self.law.check_species(count)
    }
}

/// The stiffness k_r of an [`ElasticPlasticRolling`] spring, N m/rad.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum RollingStiffness {
    /// k_r = c k_n μ_r² R*², k_n the law's normal stiffness
    /// ([`ContactLaw::normal_stiffness`]): LIGGGHTS' `epsd` with c = 2.25 (Ai et al. 2011,
    /// for 3D), its `epsd3` with c its `coeffRollingStiffness`.
    Normal(f64),
    /// k_r = k_t R*², k_t the law's tangential stiffness
    /// ([`ContactLaw::tangential_stiffness`]): LIGGGHTS' `epsd2` (Iwashita and Oda 1998).
    Tangential,
}

/// Elastic–plastic spring–dashpot rolling resistance (LIGGGHTS `rolling_friction epsd`,
/// `epsd2` and `epsd3`; Ai et al. 2011), added to the law `L`; undamped unless a damping
/// ratio is given.
///
/// A rolling spring **M**_r kept per contact: each step it is rotated into the tangent plane
/// and advanced by −k_r **ω**_r dt, with k_r as [`RollingStiffness`] says (`epsd`:
/// 2.25 k_n μ_r² R*², the default; [`Self::epsd2`]: k_t R*²), then limited to
/// |**M**_r| ≤ μ_r R* F_n (full mobilisation: the spring stays at the limit, plastic
/// rolling; F_n the law's whole normal force). Below the limit a viscous torque
/// −C_r **ω**_r, C_r = 2 η_r √(I_r k_r), is added when `damping_ratio` η_r > 0, with I_r the
/// spheres' moments of inertia about the contact point, 1/I_r = 1/(7/5 m_i r_i²) +
/// 1/(7/5 m_j r_j²) (a wall adds nothing), as LIGGGHTS' `epsd` takes it; `epsd2` has no
/// dashpot (η_r = 0, as [`Self::epsd2`] builds it). For Table 1 and μ_r = 0.1 the `epsd`
/// spring is 2.25 k_n μ_r² / k_t = 1/22 of the `epsd2` one.
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::ElasticPlasticRolling;
/// let law = ElasticPlasticRolling::new(LinearSpringDashpot::table1(), 0.1);
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.03, 0.03, rpm(10.0)))
///     .law(law)
///     .fill(Fill::lattice(200))
///     .threads(1)
///     .build()?;
/// sim.run_steps(100)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ElasticPlasticRolling<L> {
    /// The law that gives the force.
    pub law: L,
    /// Rolling friction coefficient μ_r (dimensionless, in [0, 1]).
    pub mu_r: f64,
    /// Rolling damping ratio η_r, in [0, 1) (0: no rolling dashpot).
    pub damping_ratio: f64,
    /// The rolling spring's stiffness.
    pub stiffness: RollingStiffness,
}

/// The derived text of before the stiffness could be chosen, for `epsd` (the scene
/// fingerprint of a checkpoint holds it, so that older checkpoints still restore); the
/// stiffness is shown when it is another.
impl<L: std::fmt::Debug> std::fmt::Debug for ElasticPlasticRolling<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("ElasticPlasticRolling");
        d.field("law", &self.law).field("mu_r", &self.mu_r).field("damping_ratio", &self.damping_ratio);
        if self.stiffness != RollingStiffness::Normal(2.25) {
            d.field("stiffness", &self.stiffness);
        }
        d.finish()
    }
}

impl<L: ContactLaw> ElasticPlasticRolling<L> {
    /// `law` with rolling friction coefficient `mu_r`, no rolling damping, the `epsd`
    /// spring k_r = 2.25 k_n μ_r² R*².
    pub fn new(law: L, mu_r: f64) -> Self {
        ElasticPlasticRolling { law, mu_r, damping_ratio: 0.0, stiffness: RollingStiffness::Normal(2.25) }
    }

    /// LIGGGHTS' `epsd2`: `law` with rolling friction coefficient `mu_r`, the spring
    /// k_r = k_t R*² and no dashpot. The law must have a tangential spring
    /// ([`ContactLaw::tangential_stiffness`]); a law without one is refused at build.
    ///
    /// ```
    /// use drumdem::prelude::*;
    /// use drumdem::contact::ElasticPlasticRolling;
    /// let law = ElasticPlasticRolling::epsd2(LinearSpringDashpot::table1(), 0.1);
    /// let mut sim = SimulationBuilder::new()
    ///     .geometry(Drum::capped(0.03, 0.03, rpm(10.0)))
    ///     .law(law)
    ///     .fill(Fill::lattice(200))
    ///     .threads(1)
    ///     .build()?;
    /// sim.run_steps(100)?;
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn epsd2(law: L, mu_r: f64) -> Self {
        ElasticPlasticRolling { law, mu_r, damping_ratio: 0.0, stiffness: RollingStiffness::Tangential }
    }

    /// The rolling part alone ([`Epsd`]), for a law composed of parts
    /// ([`super::Contact`]).
    pub fn part(&self) -> Epsd {
        Epsd { mu_r: self.mu_r, damping_ratio: self.damping_ratio, stiffness: self.stiffness }
    }

    /// The same model with the spring `stiffness` (`RollingStiffness::Normal(c)`: LIGGGHTS'
    /// `epsd3` with `coeffRollingStiffness` c).
    pub fn with_stiffness(mut self, stiffness: RollingStiffness) -> Self {
        self.stiffness = stiffness;
        self
    }

    /// The same model with rolling damping ratio `eta_r` (LIGGGHTS' `epsd` with
    /// `coefficientRollingViscousDamping` η_r).
    pub fn with_damping_ratio(mut self, eta_r: f64) -> Self {
        self.damping_ratio = eta_r;
        self
    }
}

impl<L: ContactLaw> ContactLaw for ElasticPlasticRolling<L> {
    /// The law's history, then the rolling spring **M**_r (N m).
    type History = (L::History, Vec3);
    const NEEDS_IDS: bool = L::NEEDS_IDS;
    const NEEDS_SPECIES: bool = L::NEEDS_SPECIES;
    const HAS_TORQUE: bool = true;
    const HAS_REACH: bool = L::HAS_REACH;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3 {
        self.force_and_torque(k, history, dt).0
    }

    #[inline(always)]
    fn force_and_torque(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> (Vec3, Vec3) {
        let (f, t) = self.law.force_and_torque(k, &mut history.0, dt);
        let fn_mag = f.dot(&k.normal).max(0.0);
        (f, t + self.part().torque(&self.law, k, fn_mag, &mut history.1, dt))
    }

    /// Visits the wrapped law with its choices fixed ([`ContactLaw::visit_fixed`]).
    #[inline(always)]
    fn visit_fixed<V: LawVisitor<Self::History>>(&self, visitor: V) -> V::Output {
        self.law.visit_fixed(super::fixed::ElasticPlasticOver { outer: self, visitor })
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.law.normal_force(k)
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        self.law.normal_stiffness(k)
    }

    fn reach(&self) -> f64 {
        self.law.reach()
    }

    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        self.law.tangential_stiffness(k)
    }

    fn tangential_update(&self) -> Option<super::TangentialUpdate> {
        self.law.tangential_update()
    }

    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        self.law.spring_length(&history.0)
    }

    /// The law's collision time t_col, or the rolling spring's half period where that is
    /// shorter, so that the time-step check resolves the spring too (a large
    /// `RollingStiffness::Normal` coefficient makes it the stiffest in the scene).
    ///
    /// The spring alone turns a sphere held at its centre at ω_r = √(k_r Σ 1/I), I = 2/5 m r²
    /// of each sphere: Σ 1/I = q / (m* R*²) with q = 5/8 for twins and 5/2 against a wall
    /// ([`CollisionScale::wall`]). With k_r = ρ k_n R*² (ρ = c μ_r² for `Normal(c)`,
    /// k_t / k_n for `Tangential`) the half period π/ω_r is t_col / √(ρ q), taking t_col as
    /// π √(m*/k_n): exact for an undamped linear law; damping lengthens t_col by
    /// 1/√(1 − η_n²) (2.5 % for Table 1) and Hertz's is 4.7 % longer than π √(m*/k_n) at
    /// the largest overlap, so the check then allows a step that much longer. Under one law
    /// for pairs and walls the twins' collision, t_wall/√2, stays the shortest while ρ < 0.8
    /// (the wall's spring, t_wall/√(2.5 ρ)): Table 1 with the default c = 2.25 is unaffected
    /// for μ_r up to √(0.8/2.25) = 0.60, and `epsd2` on it (ρ = 0.5) always.
    ///
    /// Not covered, inside the margin of 30 steps per half period (Adams–Bashforth 3 is
    /// stable to ω dt ≈ 0.72, against π/30 = 0.105): a pair of unequal spheres turns up to
    /// √2 as fast as twins of the smaller one's m* R*² (seen only when the wall law carries no
    /// spring of its own); and at a wall the spring turns with the tangential spring, whose
    /// own mode the check does not see. Under `Tangential` a [`super::PairTable`] inside this
    /// wrapper reads k_t / k_n of species 0 (and 0 against the walls): wrap each entry
    /// instead, `PairTable<ElasticPlasticRolling<_>>`, to check every pair.
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.rolling_collision_time(c, self.law.collision_time(c))
    }

    fn validate(&self) -> Result<()> {
        self.law.validate()?;
        self.validate_rolling()
    }

    fn check_species(&self, count: usize) -> Result<()> {
        self.law.check_species(count)
    }
}

impl<L: ContactLaw> ElasticPlasticRolling<L> {
    /// [`ContactLaw::collision_time`] given the law's own `t`.
    fn rolling_collision_time(&self, c: &CollisionScale, t: f64) -> f64 {
        let q: f64 = if c.wall { 2.5 } else { 0.625 };
        let rho = match self.stiffness {
            RollingStiffness::Normal(coeff) => coeff * self.mu_r * self.mu_r,
            RollingStiffness::Tangential => {
                // A touching probe at the scale: k_t / k_n does not depend on the overlap for
                // the built-in laws (both constant, or both ∝ √δ under Hertz).
                let r = c.effective_radius;
                let probe = Kinematics::new(Vec3::new(1.0, 0.0, 0.0), 1e-3 * r, Vec3::zeros(), c.effective_mass);
                let probe = if c.wall {
                    probe
                        .with_radii(r, f64::INFINITY)
                        .with_masses(c.effective_mass, f64::INFINITY)
                        .against_wall(WallId(0))
                } else {
                    probe.with_radii(2.0 * r, 2.0 * r).with_masses(2.0 * c.effective_mass, 2.0 * c.effective_mass)
                };
                self.law.tangential_stiffness(&probe).unwrap_or(0.0) / self.law.normal_stiffness(&probe)
            }
        };
        // √ρ √q, not √(ρ q): a coefficient near f64::MAX gives a tiny step, not 0 s.
        let t_roll = t / (rho.sqrt() * q.sqrt());
        // A NaN ratio (a user law's stiffness) leaves the law's own time.
        if t_roll < t { t_roll } else { t }
    }

    /// The rolling parameters' checks (the law's own are [`ContactLaw::validate`]'s).
    fn validate_rolling(&self) -> Result<()> {
        check_mu_r(self.mu_r)?;
        if !(0.0..1.0).contains(&self.damping_ratio) {
            return Err(Error::OutOfRange {
                name: "rolling damping ratio eta_r",
                value: self.damping_ratio,
                range: "[0, 1)",
            });
        }
        match self.stiffness {
            RollingStiffness::Normal(c) if !(c.is_finite() && c > 0.0) => Err(Error::OutOfRange {
                name: "rolling stiffness coefficient (k_r = c k_n mu_r² R*²)",
                value: c,
                range: "(0, inf)",
            }),
            RollingStiffness::Tangential => {
                // Any touching contact tells whether the law has a tangential spring.
                let probe = Kinematics::new(Vec3::new(1.0, 0.0, 0.0), 1e-6, Vec3::zeros(), 1e-3)
                    .with_radii(1e-3, 1e-3)
                    .with_masses(2e-3, 2e-3);
                match self.law.tangential_stiffness(&probe) {
                    Some(kt) if kt.is_finite() && kt >= 0.0 => Ok(()),
                    _ => Err(Error::OutOfRange {
                        name: "rolling stiffness k_t R*² (epsd2): the law's tangential stiffness",
                        value: self.law.tangential_stiffness(&probe).unwrap_or(f64::NAN),
                        range: "[0, inf): a law with a tangential spring (ContactLaw::tangential_stiffness)",
                    }),
                }
            }
            _ => Ok(()),
        }
    }
}
