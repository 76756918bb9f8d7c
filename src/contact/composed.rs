//! A contact law composed of named parts, as MercuryDPM composes its species: a normal part
//! ([`LinearNormal`](super::normal::LinearNormal), [`HertzNormal`](super::normal::HertzNormal)),
//! the one tangential history spring with its stiffness
//! ([`ConstantStiffness`](super::tangential::ConstantStiffness),
//! [`MindlinStiffness`](super::tangential::MindlinStiffness)), a rolling part
//! ([`NoRolling`](super::NoRolling), [`Cdt`](super::Cdt), [`Epsd`](super::Epsd)) and an
//! adhesion part ([`NoAdhesion`](super::adhesion::NoAdhesion)). Monomorphised: a law pays
//! only for its parts, and the history is the tuple of theirs.

use super::adhesion::{AdhesionModel, NoAdhesion};
use super::fixed::{Fixed, FormIs, ON_CONE, SPRING_ONLY, TRUNCATE};
use super::normal::{NormalForce, NormalModel};
use super::rolling::{NoRolling, RollingModel};
use super::tangential::{CoulombForm, HistorySpring, SpringStiffness};
use super::{CollisionScale, ContactLaw, Kinematics, LawVisitor, TangentialUpdate};
use crate::error::{Error, Result};
use crate::math::Vec3;

/// A contact law of parts: normal `N`, tangential spring of stiffness `S`, rolling `R`,
/// adhesion `A`.
///
/// The crate's laws are these compositions: `LinearSpringDashpot::composed` and
/// `HertzMindlin::composed` give each as one, with the same bits (`tests/suite/law_parts.rs`), and
/// any other combination is one expression:
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::contact::{Cdt, Contact};
/// // Hertz–Mindlin with LIGGGHTS' constant directional rolling torque, as parts.
/// let glass = Material::new("glass", 5e6, 0.3, 0.6, 0.7);
/// let law = HertzMindlin::mixed(&glass, &glass)?.composed().with_rolling(Cdt::new(0.1));
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::capped(0.03, 0.03, rpm(10.0)))
///     .law(law)
///     .fill(Fill::lattice(200))
///     .dt(5e-6)
///     .threads(1)
///     .build()?;
/// sim.run_steps(100)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Contact<N, S, R = NoRolling, A = NoAdhesion> {
    /// The normal part.
    pub normal: N,
    /// The tangential history spring.
    pub tangential: HistorySpring<S>,
    /// The rolling part.
    pub rolling: R,
    /// The adhesion part.
    pub adhesion: A,
}

impl<N: NormalModel, S: SpringStiffness> Contact<N, S> {
    /// A law of the normal part `normal` and the spring `tangential`, without rolling
    /// resistance or adhesion.
    pub fn new(normal: N, tangential: HistorySpring<S>) -> Self {
        Contact { normal, tangential, rolling: NoRolling, adhesion: NoAdhesion }
    }
}

impl<N, S, R, A> Contact<N, S, R, A> {
    /// The same law with the rolling part `rolling`.
    pub fn with_rolling<R2>(self, rolling: R2) -> Contact<N, S, R2, A> {
        Contact { normal: self.normal, tangential: self.tangential, rolling, adhesion: self.adhesion }
    }
    /// The same law with the adhesion part `adhesion`.
    pub fn with_adhesion<A2>(self, adhesion: A2) -> Contact<N, S, R, A2> {
        Contact { normal: self.normal, tangential: self.tangential, rolling: self.rolling, adhesion }
    }
}

impl<N: NormalModel, S: SpringStiffness, R: RollingModel, A: AdhesionModel> ContactLaw for Contact<N, S, R, A> {
    /// The tangential spring (m), then the rolling part's history, then the adhesion part's.
    type History = (Vec3, R::History, A::History);
    const HAS_TORQUE: bool = R::TORQUE;
    const HAS_REACH: bool = A::HAS_REACH;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3 {
        self.force_and_torque(k, history, dt).0
    }

    #[inline(always)]
    fn force_and_torque(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> (Vec3, Vec3) {
        if A::HAS_REACH && k.overlap <= 0.0 {
            return (k.normal * -self.across_gap(k, history), Vec3::zeros());
        }
        let mut normal = self.normal.force(k);
        // The friction (and rolling) bound is the normal part's repulsion, the attraction
        // aside.
        let repulsive = normal.total;
        if A::ACTIVE {
            normal.total -= self.adhesion.attraction(k, &normal, &mut history.2);
        }
        let f = k.normal * normal.total + self.tangential.force(k, repulsive, normal.elastic, &mut history.0, dt);
        if !R::TORQUE {
            return (f, Vec3::zeros());
        }
        let fn_mag = if A::ACTIVE { repulsive } else { f.dot(&k.normal).max(0.0) };
        (f, self.rolling.torque(self, k, fn_mag, &mut history.1, dt))
    }

    /// The frictionless contact (an end plate): the normal part's force less the attraction.
    /// Such a wall keeps no history, so a liquid bridge acts on it only while touching.
    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        if !A::ACTIVE {
            return self.normal.frictionless_force(k);
        }
        let mut state = A::History::default();
        if A::HAS_REACH && k.overlap <= 0.0 {
            let apart = NormalForce { total: 0.0, elastic: 0.0 };
            return -self.adhesion.attraction(k, &apart, &mut state);
        }
        let normal = self.normal.force(k);
        self.normal.frictionless_force(k) - self.adhesion.attraction(k, &normal, &mut state)
    }

    fn reach(&self) -> f64 {
        if A::HAS_REACH { self.adhesion.reach() } else { 0.0 }
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        self.normal.stiffness(k)
    }

    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        Some(self.tangential.stiffness.stiffness_and_damping(k).0)
    }

    fn tangential_update(&self) -> Option<TangentialUpdate> {
        Some(self.tangential.update)
    }

    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        Some(history.0.norm())
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.rolling.collision_time(self, c, self.normal.collision_time(c))
    }

    /// Visits the law with its Coulomb form a constant (the three forms take different code
    /// paths; see [`ContactLaw::visit_fixed`]).
    #[inline(always)]
    fn visit_fixed<V: LawVisitor<Self::History>>(&self, visitor: V) -> V::Output {
        match self.tangential.form {
            CoulombForm::TruncateSpring => visitor.visit(&Fixed::<_, FormIs<TRUNCATE>>::new(*self)),
            CoulombForm::OnCone => visitor.visit(&Fixed::<_, FormIs<ON_CONE>>::new(*self)),
            CoulombForm::SpringOnly => visitor.visit(&Fixed::<_, FormIs<SPRING_ONLY>>::new(*self)),
        }
    }

    /// A table whose entries share a Coulomb form is visited with it a constant.
    #[inline(always)]
    fn visit_fixed_table<V: LawVisitor<Self::History>>(table: &super::PairTable<Self>, visitor: V) -> V::Output {
        use super::fixed::visit_table;
        match table.common(|l| l.tangential.form) {
            Some(CoulombForm::TruncateSpring) => visit_table::<_, FormIs<TRUNCATE>, _>(table, visitor),
            Some(CoulombForm::OnCone) => visit_table::<_, FormIs<ON_CONE>, _>(table, visitor),
            Some(CoulombForm::SpringOnly) => visit_table::<_, FormIs<SPRING_ONLY>, _>(table, visitor),
            None => visitor.visit(table),
        }
    }

    fn validate(&self) -> Result<()> {
        self.normal.validate()?;
        self.tangential.stiffness.validate()?;
        let mu = self.tangential.mu;
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(Error::OutOfRange { name: "friction coefficient mu", value: mu, range: "[0, inf)" });
        }
        self.rolling.validate(self)?;
        self.adhesion.validate()
    }
}

impl<N: NormalModel, S: SpringStiffness, R: RollingModel, A: AdhesionModel> Contact<N, S, R, A> {
    /// A contact across a gap (a part with a reach): the attraction alone, N; the spring and
    /// the rolling history cleared (nothing slides or rolls against a liquid).
    #[inline(always)]
    fn across_gap(&self, k: &Kinematics, history: &mut (Vec3, R::History, A::History)) -> f64 {
        history.0 = Vec3::zeros();
        history.1 = R::History::default();
        let apart = NormalForce { total: 0.0, elastic: 0.0 };
        self.adhesion.attraction(k, &apart, &mut history.2)
    }
}
