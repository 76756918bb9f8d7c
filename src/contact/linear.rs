//! The paper's linear spring–dashpot law with tangential history (Eqs. 1–2 of Third et al.
//! 2010), its closed-form collision, and the rotation of the tangential spring.

use super::normal::{LinearNormal, NormalModel};
use super::tangential::{ConstantStiffness, CoulombForm, HistorySpring};
use super::{CollisionScale, ContactLaw, Kinematics};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::math::Vec3;

/// Which normal force bounds the tangential force in [`LinearSpringDashpot`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum CoulombCap {
    /// The paper's Eq. 2: |F_t| ≤ μ k_n δ_n (the elastic part of the normal force).
    #[default]
    Elastic,
    /// |F_t| ≤ μ F_n with the damped normal force, the total tangential force (spring plus
    /// dashpot) on the cone; a sliding contact's spring is rescaled so that spring plus
    /// dashpot give the capped force, **δ**_t = −(**F**_t + c_t **v**_t)/k_t, as LAMMPS
    /// `pair granular` does (before drumdem 0.3 the spring alone was set to the cap).
    TotalNormal,
}

/// How [`LinearSpringDashpot`] advances the tangential spring of an enduring contact.
///
/// Both schemes advance the stored spring by the full **v**_t dt per evaluation (the
/// engine calls the law once per step, with the step as the history's advance); they differ
/// in the spring the force sees at the evaluation time t_n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum TangentialUpdate {
    /// The force sees the spring already advanced by the whole step, **δ**_t + **v**_t dt,
    /// as LAMMPS and LIGGGHTS (and drumdem up to 0.x) do. Under Adams–Bashforth (positions
    /// and velocities at t_n) the spring is then half a step ahead of t_n, which acts as an
    /// extra dashpot k_t dt/2: first order in dt (a sticking contact's logarithmic
    /// decrement is 19 % too large for η_t = 0.05, k_t = 500 N/m, m = 3.53e-5 kg at
    /// dt = 1e-5 s). Under velocity Verlet and symplectic Euler, which evaluate at x_{n+1}
    /// with the velocity that moved them there, the increment spans exactly that
    /// displacement: there this is the consistent, second-order update (as in LAMMPS and
    /// LIGGGHTS, which use velocity Verlet), and the only one the builder accepts.
    Explicit,
    /// The stored spring lives at half steps (t_n + dt/2); the force at t_n sees it
    /// advanced by half a step, **δ**_t + **v**_t dt/2 (the mean of the springs at
    /// t_n − dt/2 and t_n + dt/2), and the store advances by the other half: second order in
    /// dt for an enduring contact (the midpoint rule) under Adams–Bashforth. The default.
    /// Refused with velocity Verlet and symplectic Euler
    /// ([`crate::Integrator::positions_lead_springs`]): their positions already lead the
    /// springs by the whole increment, so this would lag the spring half a step behind the
    /// positions (a dashpot of −k_t dt/2, 19 % off the damping in the test above).
    #[default]
    Midpoint,
}

/// The paper's linear spring–dashpot with tangential history (Third et al. 2010, Eqs. 1–2).
///
/// Normal (Eq. 1, damping-ratio form, no attraction):
///
/// F_n = max(0, k_n δ_n − c_n v_n),  c_n = 2 η_n √(m_ij k_n)
///
/// Tangential (Eq. 2): a spring **δ**_t = ∫ **v**_t dt kept per contact,
///
/// **F**_t = −(k_t **δ**_t + c_t **v**_t),  c_t = 2 η_t √(m_ij k_t),  |**F**_t| ≤ μ k_n δ_n
///
/// Each step the stored spring is first rotated into the current tangent plane (its
/// magnitude kept), then advanced by **v**_t dt, the force seeing it either half-way
/// ([`TangentialUpdate::Midpoint`], the default: the spring at the evaluation time, second
/// order) or after the whole advance ([`TangentialUpdate::Explicit`], LAMMPS' and LIGGGHTS'
/// update, first order). When the trial force exceeds the Coulomb limit the force is scaled
/// to the limit along the trial direction and the spring is truncated to
/// **δ**_t = −**F**_t / k_t, so that the spring alone gives the capped force
/// (Cundall–Strack; under [`CoulombCap::TotalNormal`] the spring is rescaled so that spring
/// plus dashpot give it, as LAMMPS does); the truncated spring is what is stored, with
/// either scheme. Either way the whole tangential force, dashpot included, stays within
/// the cap.
///
/// `Debug` prints the fields as `#[derive(Debug)]` would, except that `tangential` is left
/// out when it is [`TangentialUpdate::Explicit`]: the text, part of a checkpoint's scene
/// fingerprint, is then exactly that of the law before the field existed, so checkpoints
/// written with the explicit update still restore.
#[derive(Clone, Copy, PartialEq)]
pub struct LinearSpringDashpot {
    /// Normal stiffness k_n, N/m.
    pub kn: f64,
    /// Tangential stiffness k_t, N/m.
    pub kt: f64,
    /// Normal damping ratio η_n, in [0, 1).
    pub eta_n: f64,
    /// Tangential damping ratio η_t, in [0, 1).
    pub eta_t: f64,
    /// Coulomb friction coefficient μ ≥ 0.
    pub mu: f64,
    /// Which normal force bounds the friction.
    pub cap: CoulombCap,
    /// How the tangential spring advances (second order by default).
    pub tangential: TangentialUpdate,
}

impl std::fmt::Debug for LinearSpringDashpot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("LinearSpringDashpot");
        d.field("kn", &self.kn)
            .field("kt", &self.kt)
            .field("eta_n", &self.eta_n)
            .field("eta_t", &self.eta_t)
            .field("mu", &self.mu)
            .field("cap", &self.cap);
        if self.tangential != TangentialUpdate::Explicit {
            d.field("tangential", &self.tangential);
        }
        d.finish()
    }
}

impl Default for LinearSpringDashpot {
    fn default() -> Self {
        Self::table1()
    }
}

impl LinearSpringDashpot {
    /// Table 1 of the paper: k_n = 1000 N/m, k_t = 500 N/m, η_n = 0.22, η_t = 0.2, μ = 0.7,
    /// with the paper's elastic Coulomb cap and the second-order tangential update
    /// ([`TangentialUpdate::Midpoint`]).
    pub fn table1() -> Self {
        LinearSpringDashpot {
            kn: 1000.0,
            kt: 500.0,
            eta_n: 0.22,
            eta_t: 0.2,
            mu: 0.7,
            cap: CoulombCap::Elastic,
            tangential: TangentialUpdate::Midpoint,
        }
    }

    /// Table 1 with the explicit, first-order tangential update
    /// ([`TangentialUpdate::Explicit`]): bit for bit the law of drumdem before the midpoint
    /// update, and the one the paper's reproduction campaign started with.
    pub fn table1_explicit() -> Self {
        Self::table1().with_tangential(TangentialUpdate::Explicit)
    }

    /// The law's normal part.
    pub fn normal(&self) -> LinearNormal {
        LinearNormal { kn: self.kn, eta_n: self.eta_n }
    }

    /// The law's tangential part: the crate's one history spring with a constant k_t, the
    /// Coulomb limit on μ k_n δ_n (the paper's, [`CoulombForm::TruncateSpring`]) or on μ F_n
    /// ([`CoulombForm::OnCone`]).
    pub fn spring(&self) -> HistorySpring<ConstantStiffness> {
        let (elastic_bound, form) = match self.cap {
            CoulombCap::Elastic => (true, CoulombForm::TruncateSpring),
            CoulombCap::TotalNormal => (false, CoulombForm::OnCone),
        };
        HistorySpring {
            stiffness: ConstantStiffness { kt: self.kt, eta_t: self.eta_t },
            mu: self.mu,
            elastic_bound,
            form,
            update: self.tangential,
        }
    }

    /// The same law as parts ([`super::Contact`]), to add a rolling or adhesion part to;
    /// the same bits as this law.
    pub fn composed(&self) -> super::Contact<LinearNormal, ConstantStiffness> {
        super::Contact::new(self.normal(), self.spring())
    }

    /// The same law with the tangential spring advanced by `update`.
    pub fn with_tangential(self, update: TangentialUpdate) -> Self {
        LinearSpringDashpot { tangential: update, ..self }
    }

    /// Restitution coefficient of a head-on collision with the max(0, ·) cutoff
    /// (independent of mass), from the closed form in `docs/model.md`. NaN for a law that
    /// [`ContactLaw::validate`] refuses (η_n outside [0, 1), k_n ≤ 0).
    pub fn restitution(&self) -> f64 {
        let (_, e) = cutoff_collision(self.kn, self.eta_n, 1.0);
        e
    }

    /// Time from first touch until the normal force returns to zero, with the cutoff, for
    /// effective mass `m_eff` (kg), s. NaN for `m_eff` ≤ 0 or a law that
    /// [`ContactLaw::validate`] refuses.
    pub fn force_duration(&self, m_eff: f64) -> f64 {
        cutoff_collision(self.kn, self.eta_n, m_eff).0
    }
}

/// Closed form of a damped linear collision with the no-attraction cutoff: returns the time
/// until F_n = 0 and the restitution coefficient, for damping ratio 0 ≤ ζ < 1.
///
/// t_c = [π − atan2(2βω_d, ω_d² − β²)] / ω_d, e = exp(−β t_c), with β = ζω₀ and
/// ω_d = ω₀√(1 − ζ²). For ζ < 1/√2 this is `docs/model.md`'s form with `atan`; the two-argument
/// arctangent keeps it right above 1/√2, where ω_d² − β² turns negative. NaN outside
/// 0 ≤ ζ < 1 or for k_n or m_eff ≤ 0 (no oscillating collision to describe).
pub fn cutoff_collision(kn: f64, zeta: f64, m_eff: f64) -> (f64, f64) {
    let w0 = (kn / m_eff).sqrt();
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let beta = zeta * w0;
    let tc = (std::f64::consts::PI - (2.0 * beta * wd).atan2(wd * wd - beta * beta)) / wd;
    (tc, (-beta * tc).exp())
}

pub(super) fn check_ratio(name: &'static str, v: f64) -> Result<()> {
    check_finite(name, v)?;
    if !(0.0..1.0).contains(&v) {
        return Err(Error::OutOfRange { name, value: v, range: "[0, 1)" });
    }
    Ok(())
}

/// Tangential spring: rotate into the tangent plane, keep its magnitude.
#[inline(always)]
pub fn project_spring(spring: Vec3, n: &Vec3) -> Vec3 {
    let p = spring - n * spring.dot(n);
    let p2 = p.norm_squared();
    // p2 = 0 for a fresh contact (zero spring) or a spring exactly along n: nothing is left
    // in the tangent plane.
    if p2 > 0.0 { p * (spring.norm_squared() / p2).sqrt() } else { Vec3::zeros() }
}

impl ContactLaw for LinearSpringDashpot {
    type History = Vec3;

    #[inline(always)]
    fn force(&self, k: &Kinematics, spring: &mut Vec3, dt: f64) -> Vec3 {
        let normal = self.normal().force(k);
        k.normal * normal.total + self.spring().force(k, normal.total, normal.elastic, spring, dt)
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.normal().frictionless_force(k)
    }

    fn normal_stiffness(&self, _: &Kinematics) -> f64 {
        self.kn
    }

    fn tangential_stiffness(&self, _: &Kinematics) -> Option<f64> {
        Some(self.kt)
    }

    fn tangential_update(&self) -> Option<TangentialUpdate> {
        Some(self.tangential)
    }

    fn spring_length(&self, spring: &Vec3) -> Option<f64> {
        Some(spring.norm())
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.normal().collision_time(c)
    }

    fn validate(&self) -> Result<()> {
        check_positive("normal stiffness k_n", self.kn)?;
        check_positive("tangential stiffness k_t", self.kt)?;
        check_ratio("normal damping ratio eta_n", self.eta_n)?;
        check_ratio("tangential damping ratio eta_t", self.eta_t)?;
        check_finite("friction coefficient mu", self.mu)?;
        if self.mu < 0.0 {
            return Err(Error::OutOfRange { name: "friction coefficient mu", value: self.mu, range: "[0, inf)" });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law as it was before `tangential` existed, with the derived `Debug`.
    #[derive(Debug)]
    #[allow(dead_code)]
    struct LinearSpringDashpotBefore {
        kn: f64,
        kt: f64,
        eta_n: f64,
        eta_t: f64,
        mu: f64,
        cap: CoulombCap,
    }

    #[test]
    fn explicit_debug_text_is_the_old_derived_text() {
        for law in [
            LinearSpringDashpot::table1_explicit(),
            LinearSpringDashpot {
                kn: 2e5,
                eta_t: 0.05,
                cap: CoulombCap::TotalNormal,
                ..LinearSpringDashpot::table1_explicit()
            },
        ] {
            let before = LinearSpringDashpotBefore {
                kn: law.kn,
                kt: law.kt,
                eta_n: law.eta_n,
                eta_t: law.eta_t,
                mu: law.mu,
                cap: law.cap,
            };
            let old = |t: String| t.replace("LinearSpringDashpotBefore", "LinearSpringDashpot");
            assert_eq!(format!("{law:?}"), old(format!("{before:?}")));
            assert_eq!(format!("{law:#?}"), old(format!("{before:#?}")));
        }
        // The text checkpoints of the campaign carry (derived `Debug` before the field).
        assert_eq!(
            format!("{:?}", LinearSpringDashpot::table1_explicit()),
            "LinearSpringDashpot { kn: 1000.0, kt: 500.0, eta_n: 0.22, eta_t: 0.2, mu: 0.7, cap: Elastic }"
        );
        assert_eq!(
            format!("{:?}", LinearSpringDashpot::table1()),
            "LinearSpringDashpot { kn: 1000.0, kt: 500.0, eta_n: 0.22, eta_t: 0.2, mu: 0.7, cap: Elastic, \
             tangential: Midpoint }"
        );
        assert_eq!(LinearSpringDashpot::default(), LinearSpringDashpot::table1());
    }

    #[test]
    fn midpoint_force_sees_half_the_advance_and_stores_all_of_it() {
        let k = Kinematics::new(Vec3::new(0.0, 1.0, 0.0), 1e-5, Vec3::new(0.02, 0.0, 0.0), 3.5e-5);
        let dt = 1e-5;
        let (mut e, mut m) = (Vec3::new(1e-7, 0.0, 0.0), Vec3::new(1e-7, 0.0, 0.0));
        let fe = LinearSpringDashpot::table1_explicit().force(&k, &mut e, dt);
        let fm = LinearSpringDashpot::table1().force(&k, &mut m, dt);
        assert!((e - m).norm() < 1e-21, "both store the whole advance: {e} {m}");
        assert!((e.x - (1e-7 + 0.02 * dt)).abs() < 1e-20);
        // The midpoint force is weaker by k_t v_t dt/2 (both stick here).
        assert!((fm.x - fe.x - 500.0 * 0.02 * dt / 2.0).abs() < 1e-15, "{} {}", fm.x, fe.x);
        // A zero advance (velocity Verlet's start-up evaluation) gives the same force.
        let (mut e0, mut m0) = (Vec3::new(1e-7, 0.0, 0.0), Vec3::new(1e-7, 0.0, 0.0));
        let a = LinearSpringDashpot::table1_explicit().force(&k, &mut e0, 0.0);
        let b = LinearSpringDashpot::table1().force(&k, &mut m0, 0.0);
        assert_eq!((a, e0), (b, m0));
    }

    #[test]
    fn closed_form_matches_scene_numbers() {
        let law = LinearSpringDashpot::table1();
        let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.0015f64.powi(3);
        assert!((m - 3.5343e-5).abs() < 1e-9);
        assert!((law.restitution() - 0.54419).abs() < 2e-5);
        assert!((law.force_duration(m / 2.0) - 3.677e-4).abs() < 1e-7);
        assert!((law.force_duration(m) - 5.200e-4).abs() < 1e-7);
        assert!((law.collision_time(&CollisionScale::new(m / 2.0, 0.75e-3, 1.0)) - 4.281e-4).abs() < 1e-7);
    }
}
