//! The tangential part of a contact law: one history spring, shared by every law. Each
//! evaluation rotates the stored spring into the current tangent plane, advances it by
//! **v**_t dt ([`TangentialUpdate`]: the force sees it half-way or after the whole advance),
//! forms the trial force −(k_t **δ**_t + c_t **v**_t) and bounds it by Coulomb's law in one of
//! three forms ([`CoulombForm`]), truncating the stored spring while sliding. The stiffness
//! and damping come from a [`SpringStiffness`]: constant (the paper's linear law) or
//! Mindlin's 8 G* √(R* δ).

use super::{Kinematics, TangentialUpdate, project_spring};
use crate::math::Vec3;

/// How Coulomb's limit bounds the tangential force and what is stored while sliding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum CoulombForm {
    /// The whole trial force is scaled onto the limit and the spring truncated so that the
    /// spring alone gives the capped force (Cundall–Strack; the paper's linear law).
    TruncateSpring,
    /// The whole trial force is scaled onto the limit and the spring rescaled so that spring
    /// plus dashpot give it (LAMMPS `pair granular`).
    OnCone,
    /// LIGGGHTS' `tangential history`: the spring force alone is compared with the limit;
    /// below it the dashpot is added unlimited, above it the spring is truncated to the
    /// limit and the dashpot dropped.
    SpringOnly,
}

/// The tangential spring's stiffness k_t (N/m) and dashpot c_t (N s/m) at one contact.
pub trait SpringStiffness: Clone + Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    /// (k_t, c_t) of the contact `k`.
    fn stiffness_and_damping(&self, k: &Kinematics) -> (f64, f64);
    /// Checks the parameters.
    fn validate(&self) -> crate::error::Result<()>;
}

/// A constant k_t with damping ratio η_t: c_t = 2 η_t √(m* k_t) (the paper's law).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ConstantStiffness {
    /// k_t, N/m.
    pub kt: f64,
    /// η_t, in [0, 1).
    pub eta_t: f64,
}

impl SpringStiffness for ConstantStiffness {
    #[inline(always)]
    fn stiffness_and_damping(&self, k: &Kinematics) -> (f64, f64) {
        (self.kt, 2.0 * self.eta_t * (self.kt).sqrt() * k.effective_mass.sqrt())
    }
    fn validate(&self) -> crate::error::Result<()> {
        crate::error::check_positive("tangential stiffness k_t", self.kt)?;
        super::linear::check_ratio("tangential damping ratio eta_t", self.eta_t)
    }
}

/// Mindlin's k_t = 8 G* √(R* δ) with LIGGGHTS' damping γ_t = −2 √(5/6) β √(k_t m*).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct MindlinStiffness {
    /// Effective shear modulus G*, Pa.
    pub g_star: f64,
    /// −2 √(5/6) β (≥ 0), as the normal part's.
    pub damping: f64,
}

impl SpringStiffness for MindlinStiffness {
    #[inline(always)]
    fn stiffness_and_damping(&self, k: &Kinematics) -> (f64, f64) {
        let kt = 8.0 * self.g_star * super::normal::HertzNormal::root(k);
        (kt, self.damping * (kt * k.effective_mass).sqrt())
    }
    fn validate(&self) -> crate::error::Result<()> {
        crate::error::check_positive("effective shear modulus G* (Pa)", self.g_star)?;
        crate::error::check_finite("Mindlin damping factor", self.damping)?;
        Ok(())
    }
}

/// The history spring with its Coulomb limit: friction coefficient μ, the bound's normal
/// force (the elastic part, the paper's μ k_n δ_n, or the whole), the form of the limit and
/// the update.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct HistorySpring<S> {
    /// Stiffness and damping.
    pub stiffness: S,
    /// Coulomb friction coefficient μ ≥ 0.
    pub mu: f64,
    /// Bound by μ times the elastic normal force (true: the paper's Eq. 2) or the whole.
    pub elastic_bound: bool,
    /// How the limit is applied.
    pub form: CoulombForm,
    /// How the spring advances.
    pub update: TangentialUpdate,
}

impl<S: SpringStiffness> HistorySpring<S> {
    /// The tangential force on body i (N) of the contact `k` whose normal force is
    /// `(total, elastic)` (N), advancing `spring` (m) by `dt` (s).
    ///
    /// Without a data-dependent branch: each candidate is computed and one selected, the
    /// same for every contact of the law, so that the engine's batches vectorise.
    #[inline(always)]
    pub fn force(&self, k: &Kinematics, total: f64, elastic: f64, spring: &mut Vec3, dt: f64) -> Vec3 {
        let n = &k.normal;
        let vt = k.velocity - n * k.velocity.dot(n);
        let (kt, ct) = self.stiffness.stiffness_and_damping(k);
        // The force sees the spring advanced by `seen` (the whole step, or half of it); the
        // store advances by the rest.
        let midpoint = self.update == TangentialUpdate::Midpoint;
        let seen = if midpoint { 0.5 * dt } else { dt };
        let s = project_spring(*spring, n) + vt * seen;
        let ahead = s + vt * (dt - seen);
        let stuck = if midpoint { ahead } else { s };
        let limit = self.mu * if self.elastic_bound { elastic } else { total };
        match self.form {
            CoulombForm::TruncateSpring | CoulombForm::OnCone => {
                let trial = -(s * kt + vt * ct);
                // scale = min(1, limit / |trial|) (1 when |trial| = 0, where the quotient is
                // infinite or NaN and `min` keeps 1).
                let t2 = trial.norm_squared();
                let sliding = t2 > limit * limit;
                let scale = (limit / t2.sqrt()).min(1.0);
                let ft = trial * scale;
                // While sliding, truncate the spring (at the evaluation time; a sliding
                // spring stays at the cap, so the half step ahead is the same spring).
                let on_cone = match self.form {
                    CoulombForm::OnCone => ft + vt * ct,
                    _ => ft,
                };
                let truncated = on_cone * (-1.0 / kt);
                *spring = if sliding { truncated } else { stuck };
                ft
            }
            CoulombForm::SpringOnly => {
                let spring_force = s * -kt;
                let f2 = spring_force.norm_squared();
                let sliding = f2 > limit * limit;
                let capped = spring_force * (limit / f2.sqrt()).min(1.0);
                *spring = if sliding { capped * (-1.0 / kt) } else { stuck };
                if sliding { capped } else { spring_force - vt * ct }
            }
        }
    }
}
