//! Normal parts of a contact law: the force along the normal, what the other parts read of
//! it (the elastic part for the paper's Coulomb limit, the stiffness for a rolling spring),
//! and the collision time the time-step check compares dt with.

use super::{CollisionScale, Kinematics};
use crate::error::Result;

/// The normal force of one evaluation, N, and its elastic part.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct NormalForce {
    /// The whole normal force (spring and dashpot), never pulling: ≥ 0.
    pub total: f64,
    /// The spring's share alone (k_n δ for the linear law).
    pub elastic: f64,
}

/// A normal part: the force along the normal of a touching contact.
pub trait NormalModel: Clone + Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    /// The force of the contact `k` (`k.velocity` is the relative velocity of the contact
    /// points; its normal component is negative while approaching).
    fn force(&self, k: &Kinematics) -> NormalForce;
    /// The force of a frictionless contact (the end plates), N.
    fn frictionless_force(&self, k: &Kinematics) -> f64 {
        self.force(k).total
    }
    /// The stiffness at this overlap, N/m (what a rolling spring is scaled by).
    fn stiffness(&self, k: &Kinematics) -> f64;
    /// Duration of a binary collision at the scale `c`, s.
    fn collision_time(&self, c: &CollisionScale) -> f64;
    /// Checks the parameters.
    fn validate(&self) -> Result<()>;
}

/// The paper's linear spring–dashpot along the normal: F_n = max(0, k_n δ − c_n v_n),
/// c_n = 2 η_n √(m* k_n).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LinearNormal {
    /// Stiffness k_n, N/m.
    pub kn: f64,
    /// Damping ratio η_n, in [0, 1).
    pub eta_n: f64,
}

impl LinearNormal {
    /// Stiffness `kn` (N/m) and damping ratio `eta_n`.
    pub fn new(kn: f64, eta_n: f64) -> Self {
        LinearNormal { kn, eta_n }
    }
}

impl NormalModel for LinearNormal {
    #[inline(always)]
    fn force(&self, k: &Kinematics) -> NormalForce {
        let vn = k.velocity.dot(&k.normal);
        let elastic = self.kn * k.overlap;
        let cn = 2.0 * self.eta_n * (self.kn).sqrt() * k.effective_mass.sqrt();
        NormalForce { total: (elastic - cn * vn).max(0.0), elastic }
    }

    #[inline(always)]
    fn frictionless_force(&self, k: &Kinematics) -> f64 {
        let vn = k.velocity.dot(&k.normal);
        let cn = 2.0 * self.eta_n * (self.kn * k.effective_mass).sqrt();
        (self.kn * k.overlap - cn * vn).max(0.0)
    }

    fn stiffness(&self, _: &Kinematics) -> f64 {
        self.kn
    }

    /// The classic duration π/ω_d (the longer of the two definitions, as in the paper); a
    /// linear contact's duration depends on neither the radius nor the impact speed.
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        let w0 = (self.kn / c.effective_mass).sqrt();
        std::f64::consts::PI / (w0 * (1.0 - self.eta_n * self.eta_n).sqrt())
    }

    fn validate(&self) -> Result<()> {
        crate::error::check_positive("normal stiffness k_n", self.kn)?;
        super::linear::check_ratio("normal damping ratio eta_n", self.eta_n)
    }
}

/// Hertz's normal force with LIGGGHTS' damping: k_n = 4/3 E* √(R* δ), F_n = max(0, k_n δ −
/// γ_n v_n), γ_n = −2 √(5/6) β √(2 E* √(R* δ) m*), β from the restitution.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct HertzNormal {
    /// Effective Young's modulus E*, Pa.
    pub e_star: f64,
    /// −2 √(5/6) β (≥ 0).
    pub damping: f64,
}

impl HertzNormal {
    /// √(R* δ), the factor of both stiffnesses.
    #[inline(always)]
    pub(crate) fn root(k: &Kinematics) -> f64 {
        (k.effective_radius() * k.overlap).sqrt()
    }
}

impl NormalModel for HertzNormal {
    #[inline(always)]
    fn force(&self, k: &Kinematics) -> NormalForce {
        let root = Self::root(k);
        let kn = 4.0 / 3.0 * self.e_star * root;
        let gamma_n = self.damping * (2.0 * self.e_star * root * k.effective_mass).sqrt();
        let vn = k.velocity.dot(&k.normal);
        let elastic = kn * k.overlap;
        NormalForce { total: (elastic - gamma_n * vn).max(0.0), elastic }
    }

    fn stiffness(&self, k: &Kinematics) -> f64 {
        4.0 / 3.0 * self.e_star * Self::root(k)
    }

    /// The undamped Hertz contact time at the scale's impact speed (damping lengthens it).
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        let m = c.effective_mass;
        2.868 * (m * m / (c.effective_radius * self.e_star * self.e_star * c.impact_speed)).powf(0.2)
    }

    fn validate(&self) -> Result<()> {
        crate::error::check_positive("effective Young's modulus E* (Pa)", self.e_star)?;
        crate::error::check_finite("Hertz damping factor", self.damping)?;
        Ok(())
    }
}
