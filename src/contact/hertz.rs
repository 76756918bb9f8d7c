//! Hertz–Mindlin with tangential history, as LIGGGHTS' `pair_style gran model hertz
//! tangential history` defines it, and the material properties it is built from.

use super::fixed::{Fix, Fixed};
use super::normal::{HertzNormal, NormalModel};
use super::tangential::{CoulombForm, HistorySpring, MindlinStiffness};
use super::{CollisionScale, ContactLaw, Kinematics, LawVisitor, TangentialUpdate};
use crate::error::{Error, Result};
use crate::math::Vec3;

/// Elastic and frictional properties of one material: a species, or the walls.
///
/// ```
/// use drumdem::contact::{HertzMindlin, Material};
/// let glass = Material::new("glass", 5e6, 0.45, 0.8, 0.5); // softened, as DEM studies do
/// let steel = Material::new("steel", 2e8, 0.3, 0.8, 0.5);
/// let pair = HertzMindlin::mixed(&glass, &glass)?;
/// let wall = HertzMindlin::mixed(&glass, &steel)?;
/// assert!(wall.effective_youngs_modulus() > pair.effective_youngs_modulus());
/// // Bad input names the material, the parameter and its range.
/// let bad = Material::new("rubber", 1e6, 0.7, 0.8, 0.5);
/// let err = HertzMindlin::mixed(&bad, &steel).unwrap_err().to_string();
/// assert!(err.contains("rubber") && err.contains("Poisson") && err.contains("(-1, 0.5)"), "{err}");
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Material {
    /// Name, for messages.
    pub name: String,
    /// Young's modulus E, Pa (> 0).
    pub youngs_modulus: f64,
    /// Poisson ratio ν, in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Coefficient of restitution e, in (0, 1].
    pub restitution: f64,
    /// Coulomb friction coefficient μ (≥ 0).
    pub friction: f64,
}

impl Material {
    /// A material named `name` with every property set by name afterwards, so that no two
    /// numbers can be swapped unseen: [`Self::youngs_modulus`], [`Self::poisson_ratio`],
    /// [`Self::restitution`], [`Self::friction`]. Until set they are NaN, which
    /// [`Self::validate`] (and so every law built from it) refuses naming the property.
    ///
    /// ```
    /// use drumdem::contact::{HertzMindlin, Material};
    /// let glass = Material::named("glass").youngs_modulus(5e6).poisson_ratio(0.3).restitution(0.6).friction(0.7);
    /// assert_eq!(glass, Material::new("glass", 5e6, 0.3, 0.6, 0.7));
    /// // A property left out is named in the error.
    /// let err = HertzMindlin::mixed(&Material::named("sand").youngs_modulus(1e7), &glass).unwrap_err().to_string();
    /// assert!(err.contains("sand") && err.contains("Poisson"), "{err}");
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn named(name: impl Into<String>) -> Self {
        Material {
            name: name.into(),
            youngs_modulus: f64::NAN,
            poisson_ratio: f64::NAN,
            restitution: f64::NAN,
            friction: f64::NAN,
        }
    }

    /// A rigid wall of friction coefficient `friction` and restitution `restitution`
    /// against the particles: an infinite Young's modulus (Poisson ratio 0), so that a
    /// contact with it has the particle's compliance alone, 1/E* = (1 − ν²)/E and
    /// 1/G* = 2 (2 − ν)(1 + ν)/E, as LIGGGHTS' walls of a much stiffer material give.
    ///
    /// ```
    /// use drumdem::contact::{HertzMindlin, Material};
    /// let glass = Material::named("glass").youngs_modulus(5e6).poisson_ratio(0.3).restitution(0.6).friction(0.7);
    /// let wall = HertzMindlin::mixed(&glass, &Material::rigid("steel shell", 0.5, 0.6))?;
    /// assert_eq!(wall.effective_youngs_modulus(), 5e6 / (1.0 - 0.3 * 0.3));
    /// assert_eq!(wall.friction(), 0.6);  // the mean of the two materials'
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn rigid(name: impl Into<String>, friction: f64, restitution: f64) -> Self {
        Material { name: name.into(), youngs_modulus: f64::INFINITY, poisson_ratio: 0.0, restitution, friction }
    }

    /// The same material with Young's modulus `e` (Pa, > 0; infinite for a rigid wall).
    pub fn youngs_modulus(mut self, e: f64) -> Self {
        self.youngs_modulus = e;
        self
    }
    /// The same material with Poisson ratio `nu`, in (−1, 0.5).
    pub fn poisson_ratio(mut self, nu: f64) -> Self {
        self.poisson_ratio = nu;
        self
    }
    /// The same material with coefficient of restitution `e`, in (0, 1].
    pub fn restitution(mut self, e: f64) -> Self {
        self.restitution = e;
        self
    }
    /// The same material with Coulomb friction coefficient `mu` (≥ 0).
    pub fn friction(mut self, mu: f64) -> Self {
        self.friction = mu;
        self
    }

    /// A material of Young's modulus `youngs_modulus` (Pa), Poisson ratio `poisson_ratio`,
    /// restitution `restitution` and friction `friction`: four numbers in a row, easy to
    /// swap (e and μ both lie in [0, 1]); [`Self::named`] sets each by name.
    pub fn new(
        name: impl Into<String>,
        youngs_modulus: f64,
        poisson_ratio: f64,
        restitution: f64,
        friction: f64,
    ) -> Self {
        Material { name: name.into(), youngs_modulus, poisson_ratio, restitution, friction }
    }

    /// Checks the material, naming it in errors.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: f64, range: &str| Error::InvalidPair {
            pair: format!("material \"{}\"", self.name),
            field,
            value,
            range: range.to_string(),
        };
        // +inf is a rigid wall ([`Self::rigid`]); two rigid bodies have no compliance at all.
        if self.youngs_modulus.is_nan() || self.youngs_modulus <= 0.0 {
            return Err(bad("Young's modulus E (Pa)", self.youngs_modulus, "(0, inf] Pa (inf: a rigid wall)"));
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(bad("Poisson ratio", self.poisson_ratio, "(-1, 0.5)"));
        }
        check_restitution(&bad, self.restitution)?;
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(bad("friction coefficient mu", self.friction, "[0, inf)"));
        }
        Ok(())
    }
}

fn check_restitution<F: Fn(&'static str, f64, &str) -> Error>(bad: &F, e: f64) -> Result<()> {
    if !(e > 0.0 && e <= 1.0) {
        return Err(bad("coefficient of restitution e", e, "(0, 1]"));
    }
    Ok(())
}

/// Hertz–Mindlin with tangential history: LIGGGHTS' `pair_style gran model hertz tangential
/// history` (with `limitForce on`: no attractive normal force).
///
/// With the overlap δ, R* = r_i r_j/(r_i + r_j) (r_i against a wall), m* = m_i m_j/(m_i + m_j)
/// (m_i against a wall), and E*, G* the effective moduli of the pair:
///
/// * normal: F_n = max(0, k_n δ − γ_n v_n), k_n = 4/3 E* √(R* δ), γ_n = −2 √(5/6) β
///   √(S_n m*), S_n = 2 E* √(R* δ);
/// * tangential: a spring **δ**_t = ∫ **v**_t dt kept per contact (rotated into the tangent
///   plane each step, like [`super::LinearSpringDashpot`]'s), stiffness
///   k_t = S_t = 8 G* √(R* δ), damping γ_t = −2 √(5/6) β √(S_t m*); the trial force
///   **F**_t = −k_t **δ**_t − γ_t **v**_t is limited by Coulomb's law, how depending on
///   [`FrictionLimit`]: by default ([`FrictionLimit::Total`], as LAMMPS `pair granular`
///   does) the whole of it, |**F**_t| ≤ μ F_n, the spring then rescaled so that spring plus
///   dashpot give the capped force; with [`FrictionLimit::SpringOnly`] (LIGGGHTS) the spring
///   force k_t |**δ**_t| alone is tested against μ F_n (truncated to it, and then no damping),
///   so that a sticking contact's dashpot adds to it unlimited;
/// * β = ln e / √(ln² e + π²) from the coefficient of restitution e.
///
/// The closed forms of an undamped Hertz impact at speed v (tested in
/// `tests/suite/hertz.rs`): contact time 2.868 (m*²/(R* E*² v))^(1/5), largest overlap
/// (15 m* v²/(16 E* √R*))^(2/5), peak force 4/3 E* √R* δ_max^(3/2).
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::{HertzMindlin, Material};
/// let glass = Material::new("glass", 5e6, 0.45, 0.9, 0.5);
/// let steel = Material::new("steel", 2e8, 0.3, 0.9, 0.5);
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.03, 0.03, rpm(10.0)))
///     .law(HertzMindlin::mixed(&glass, &glass)?)
///     .wall_law(HertzMindlin::mixed(&glass, &steel)?)
///     .fill(Fill::lattice(200))
///     .threads(1)
///     .build()?;
/// sim.run_steps(100)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Clone, Copy, PartialEq)]
pub struct HertzMindlin {
    /// E*, Pa.
    e_star: f64,
    /// G*, Pa.
    g_star: f64,
    /// Coefficient of restitution e.
    restitution: f64,
    /// Friction coefficient μ.
    mu: f64,
    /// −2 √(5/6) β (≥ 0), from e.
    damping: f64,
    /// How the tangential spring advances.
    tangential: TangentialUpdate,
    /// What Coulomb's law bounds.
    limit: FrictionLimit,
}

/// What the Coulomb limit μ F_n of [`HertzMindlin`] bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum FrictionLimit {
    /// The whole tangential force, spring plus dashpot: |**F**_t| ≤ μ F_n at every
    /// evaluation (Coulomb's law). When the trial force −k_t **δ**_t − γ_t **v**_t exceeds
    /// μ F_n it is scaled onto the cone, and the spring is rescaled so that spring plus
    /// dashpot give exactly that force (**δ**_t = −(**F**_t + γ_t **v**_t)/k_t), as LAMMPS
    /// `pair granular` (`tangential mindlin`) does. The default.
    #[default]
    Total,
    /// LIGGGHTS' `tangential history` test, for side-by-side runs with it: only the spring
    /// force k_t |**δ**_t| is compared with μ F_n; while it is below, the dashpot is added
    /// unlimited (an oblique impact at e = 0.8 reaches |**F**_t| = 17 μ F_n early in the
    /// contact, `tests/suite/hertz.rs`), above it the spring is truncated to the limit and the
    /// dashpot dropped. The law of drumdem 0.2.0, bit for bit.
    SpringOnly,
}

impl std::fmt::Debug for HertzMindlin {
    /// The derived text, with the friction limit only where it is not
    /// [`FrictionLimit::SpringOnly`]: that law's text (a checkpoint's scene fingerprint) is
    /// the one of drumdem 0.2.0, whose law it is, so those checkpoints restore into it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("HertzMindlin");
        d.field("e_star", &self.e_star)
            .field("g_star", &self.g_star)
            .field("restitution", &self.restitution)
            .field("mu", &self.mu)
            .field("damping", &self.damping)
            .field("tangential", &self.tangential);
        if self.limit != FrictionLimit::SpringOnly {
            d.field("limit", &self.limit);
        }
        d.finish()
    }
}

impl HertzMindlin {
    /// The law of a pair with effective Young's modulus `e_star` (Pa), effective shear
    /// modulus `g_star` (Pa), restitution `restitution` and friction `mu`; the tangential
    /// spring advanced by the midpoint update ([`TangentialUpdate::Midpoint`]; with velocity
    /// Verlet or symplectic Euler choose the explicit one, [`Self::with_tangential`]).
    ///
    /// `restitution` sets the damping through β = ln e / √(ln² e + π²), as LIGGGHTS does.
    /// The normal force never pulls (LIGGGHTS' `limitForce on`), so a collision ends before
    /// the overlap does and the realised restitution lies above `restitution`: 0.550,
    /// 0.718 and 0.902 for 0.5, 0.7 and 0.9 (`tests/suite/hertz.rs`).
    pub fn new(e_star: f64, g_star: f64, restitution: f64, mu: f64) -> Self {
        let l = restitution.ln();
        let beta = l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt();
        HertzMindlin {
            e_star,
            g_star,
            restitution,
            mu,
            damping: -2.0 * (5.0f64 / 6.0).sqrt() * beta,
            tangential: TangentialUpdate::Midpoint,
            limit: FrictionLimit::Total,
        }
    }

    /// The law of a contact between materials `a` and `b` (a species and itself, two
    /// species, or a species and the walls), by the mixing rules LIGGGHTS uses:
    /// 1/E* = (1 − ν_a²)/E_a + (1 − ν_b²)/E_b, 1/G* = 2(2 − ν_a)(1 + ν_a)/E_a +
    /// 2(2 − ν_b)(1 + ν_b)/E_b; the restitution and friction of the pair are the means of the
    /// two materials' (LIGGGHTS takes them per pair: set them with [`HertzMindlin::new`]
    /// where they differ). Each material is checked first ([`Material::validate`]).
    pub fn mixed(a: &Material, b: &Material) -> Result<Self> {
        a.validate()?;
        b.validate()?;
        if a.youngs_modulus.is_infinite() && b.youngs_modulus.is_infinite() {
            return Err(Error::InvalidPair {
                pair: format!("materials \"{}\" and \"{}\"", a.name, b.name),
                field: "Young's modulus E (Pa)",
                value: f64::INFINITY,
                range: "finite for at least one of the two (two rigid bodies have no contact stiffness)".into(),
            });
        }
        let inv_e = |m: &Material| (1.0 - m.poisson_ratio * m.poisson_ratio) / m.youngs_modulus;
        let inv_g = |m: &Material| 2.0 * (2.0 - m.poisson_ratio) * (1.0 + m.poisson_ratio) / m.youngs_modulus;
        Ok(Self::new(
            1.0 / (inv_e(a) + inv_e(b)),
            1.0 / (inv_g(a) + inv_g(b)),
            0.5 * (a.restitution + b.restitution),
            0.5 * (a.friction + b.friction),
        ))
    }

    /// The same law with the tangential spring advanced by `update` (LIGGGHTS:
    /// [`TangentialUpdate::Explicit`]).
    pub fn with_tangential(mut self, update: TangentialUpdate) -> Self {
        self.tangential = update;
        self
    }

    /// The same law with the Coulomb limit applied as `limit` says (default
    /// [`FrictionLimit::Total`]; [`FrictionLimit::SpringOnly`] is LIGGGHTS' test).
    pub fn with_friction_limit(mut self, limit: FrictionLimit) -> Self {
        self.limit = limit;
        self
    }

    /// What the Coulomb limit bounds.
    pub fn friction_limit(&self) -> FrictionLimit {
        self.limit
    }

    /// Effective Young's modulus E*, Pa.
    pub fn effective_youngs_modulus(&self) -> f64 {
        self.e_star
    }
    /// Effective shear modulus G*, Pa.
    pub fn effective_shear_modulus(&self) -> f64 {
        self.g_star
    }
    /// Coefficient of restitution e the damping is derived from.
    pub fn restitution(&self) -> f64 {
        self.restitution
    }
    /// Friction coefficient μ.
    pub fn friction(&self) -> f64 {
        self.mu
    }

    /// Contact time of an undamped Hertz impact of effective mass `m` (kg) and radius `r`
    /// (m) at speed `v` (m/s): 2.868 (m²/(r E*² v))^(1/5), s.
    pub fn hertz_contact_time(&self, m: f64, r: f64, v: f64) -> f64 {
        2.868 * (m * m / (r * self.e_star * self.e_star * v)).powf(0.2)
    }

    /// Largest overlap of an undamped Hertz impact: (15 m v²/(16 E* √r))^(2/5), m.
    pub fn hertz_max_overlap(&self, m: f64, r: f64, v: f64) -> f64 {
        (15.0 * m * v * v / (16.0 * self.e_star * r.sqrt())).powf(0.4)
    }

    /// The same law as parts ([`super::Contact`]), to add a rolling or adhesion part to;
    /// the same bits as this law.
    pub fn composed(&self) -> super::Contact<HertzNormal, MindlinStiffness> {
        super::Contact::new(self.normal_part(), self.spring())
    }

    /// The law's normal part.
    pub fn normal_part(&self) -> HertzNormal {
        HertzNormal { e_star: self.e_star, damping: self.damping }
    }

    /// The law's tangential part: the crate's one history spring with Mindlin's stiffness,
    /// bounded by μ F_n on the cone ([`FrictionLimit::Total`]) or LIGGGHTS' way
    /// ([`FrictionLimit::SpringOnly`]).
    pub fn spring(&self) -> HistorySpring<MindlinStiffness> {
        HistorySpring {
            stiffness: MindlinStiffness { g_star: self.g_star, damping: self.damping },
            mu: self.mu,
            elastic_bound: false,
            form: match self.limit {
                FrictionLimit::Total => CoulombForm::OnCone,
                FrictionLimit::SpringOnly => CoulombForm::SpringOnly,
            },
            update: self.tangential,
        }
    }
}

impl ContactLaw for HertzMindlin {
    type History = Vec3;

    #[inline(always)]
    fn force(&self, k: &Kinematics, spring: &mut Vec3, dt: f64) -> Vec3 {
        let normal = self.normal_part().force(k);
        k.normal * normal.total + self.spring().force(k, normal.total, normal.elastic, spring, dt)
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.normal_part().force(k).total
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        4.0 / 3.0 * self.e_star * (k.effective_radius() * k.overlap).sqrt()
    }

    /// 8 G* √(R* δ), the stiffness of the tangential spring.
    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        Some(8.0 * self.g_star * (k.effective_radius() * k.overlap).sqrt())
    }

    fn tangential_update(&self) -> Option<TangentialUpdate> {
        Some(self.tangential)
    }

    fn spring_length(&self, spring: &Vec3) -> Option<f64> {
        Some(spring.norm())
    }

    /// Visits the law with its [`FrictionLimit`] a constant: the two limits take different
    /// code paths, and a branch between them in every contact kept the engine's batches
    /// from vectorising (1.67x slower on one thread, `LAW=hertz scripts/bench_vs_liggghts.sh`
    /// against the previous build, 2026-12-24).
    #[inline(always)]
    fn visit_fixed<V: LawVisitor<Vec3>>(&self, visitor: V) -> V::Output {
        match self.limit {
            FrictionLimit::Total => visitor.visit(&Fixed::<_, LimitIs<false>>::new(*self)),
            FrictionLimit::SpringOnly => visitor.visit(&Fixed::<_, LimitIs<true>>::new(*self)),
        }
    }

    /// A table whose entries share a [`FrictionLimit`] is visited with it a constant: a
    /// two-species table of Hertz laws ran at 0.51 of the one law before
    /// (`option_cost --only hertz-table2`, 2026-12-24).
    #[inline(always)]
    fn visit_fixed_table<V: LawVisitor<Vec3>>(table: &super::PairTable<Self>, visitor: V) -> V::Output {
        match table.common(|l| l.limit) {
            Some(FrictionLimit::Total) => super::fixed::visit_table::<_, LimitIs<false>, _>(table, visitor),
            Some(FrictionLimit::SpringOnly) => super::fixed::visit_table::<_, LimitIs<true>, _>(table, visitor),
            None => visitor.visit(table),
        }
    }

    /// The undamped Hertz contact time at the scale's impact speed (damping lengthens it).
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.hertz_contact_time(c.effective_mass, c.effective_radius, c.impact_speed)
    }

    fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: f64, range: &str| Error::InvalidPair {
            pair: "Hertz–Mindlin law".into(),
            field,
            value,
            range: range.to_string(),
        };
        if !(self.e_star.is_finite() && self.e_star > 0.0) {
            return Err(bad("effective Young's modulus E* (Pa)", self.e_star, "(0, inf) Pa"));
        }
        if !(self.g_star.is_finite() && self.g_star > 0.0) {
            return Err(bad("effective shear modulus G* (Pa)", self.g_star, "(0, inf) Pa"));
        }
        check_restitution(&bad, self.restitution)?;
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(bad("friction coefficient mu", self.mu, "[0, inf)"));
        }
        Ok(())
    }
}

/// The friction limit of [`HertzMindlin`] as a constant: [`FrictionLimit::SpringOnly`] when
/// `SPRING_ONLY`, else [`FrictionLimit::Total`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct LimitIs<const SPRING_ONLY: bool>;

impl<const SPRING_ONLY: bool> Fix<HertzMindlin> for LimitIs<SPRING_ONLY> {
    #[inline(always)]
    fn fix(mut law: HertzMindlin) -> HertzMindlin {
        law.limit = if SPRING_ONLY { FrictionLimit::SpringOnly } else { FrictionLimit::Total };
        law
    }
}
