//! What [`ContactLaw::visit_fixed`] hands out: [`Fixed`], a law with one run-time choice
//! held as a constant (the laws say which, through [`Fix`]), and the visits through the laws
//! that wrap another ([`ConstantRollingTorque`], [`ElasticPlasticRolling`]): the wrapped law
//! is visited with its choices fixed, and the wrapper rebuilt around what that visit hands
//! out, so a Hertz–Mindlin law with rolling resistance vectorises as the bare law does.

use std::marker::PhantomData;

use super::{CollisionScale, ConstantRollingTorque, ContactLaw, ElasticPlasticRolling, Kinematics, LawVisitor};
use super::{TangentialUpdate, tangential::CoulombForm};
use crate::error::Result;
use crate::math::Vec3;

/// A run-time choice of the law `L` made a constant: [`Fix::fix`] returns the law with the
/// choice set from the implementor's compile-time parameter (a marker type per value).
pub(super) trait Fix<L>: Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    /// `law` with the choice set to this marker's value.
    fn fix(law: L) -> L;
}

/// The law `L` with the choice `F` fixes held as a constant the compiler sees: bitwise the
/// same forces as `L` when `F`'s value is `L`'s own (what the laws' `visit_fixed` ensure).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Fixed<L, F>(L, PhantomData<F>);

impl<L, F> Fixed<L, F> {
    /// `law`, whose own choice is `F`'s value.
    #[inline(always)]
    pub(super) fn new(law: L) -> Self {
        Fixed(law, PhantomData)
    }
}

impl<L: ContactLaw + Copy, F: Fix<L>> ContactLaw for Fixed<L, F> {
    type History = L::History;
    const NEEDS_IDS: bool = L::NEEDS_IDS;
    const NEEDS_SPECIES: bool = L::NEEDS_SPECIES;
    const HAS_TORQUE: bool = L::HAS_TORQUE;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3 {
        F::fix(self.0).force(k, history, dt)
    }

    #[inline(always)]
    fn force_and_torque(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> (Vec3, Vec3) {
        F::fix(self.0).force_and_torque(k, history, dt)
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        F::fix(self.0).normal_force(k)
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        self.0.normal_stiffness(k)
    }

    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        self.0.tangential_stiffness(k)
    }

    fn tangential_update(&self) -> Option<TangentialUpdate> {
        self.0.tangential_update()
    }

    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        self.0.spring_length(history)
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.0.collision_time(c)
    }

    fn validate(&self) -> Result<()> {
        self.0.validate()
    }

    fn check_species(&self, count: usize) -> Result<()> {
        self.0.check_species(count)
    }
}

/// The Coulomb form of a composed law as a constant: [`TRUNCATE`], [`ON_CONE`] or
/// [`SPRING_ONLY`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct FormIs<const FORM: u8>;

/// [`FormIs`]'s code for [`CoulombForm::TruncateSpring`].
pub(super) const TRUNCATE: u8 = 0;
/// [`FormIs`]'s code for [`CoulombForm::OnCone`].
pub(super) const ON_CONE: u8 = 1;
/// [`FormIs`]'s code for [`CoulombForm::SpringOnly`].
pub(super) const SPRING_ONLY: u8 = 2;

impl<N: Copy, S: Copy, R: Copy, A: Copy, const FORM: u8> Fix<super::Contact<N, S, R, A>> for FormIs<FORM>
where
    super::Contact<N, S, R, A>: Send + Sync + 'static,
{
    #[inline(always)]
    fn fix(mut law: super::Contact<N, S, R, A>) -> super::Contact<N, S, R, A> {
        law.tangential.form = match FORM {
            TRUNCATE => CoulombForm::TruncateSpring,
            ON_CONE => CoulombForm::OnCone,
            _ => CoulombForm::SpringOnly,
        };
        law
    }
}

/// Rebuilds a [`ConstantRollingTorque`] around the wrapped law's fixed visit.
pub(super) struct ConstantOver<'a, L, V> {
    /// The wrapper whose law is visited.
    pub(super) outer: &'a ConstantRollingTorque<L>,
    /// The visit to run with the rebuilt wrapper.
    pub(super) visitor: V,
}

impl<L: ContactLaw, V: LawVisitor<L::History>> LawVisitor<L::History> for ConstantOver<'_, L, V> {
    type Output = V::Output;

    #[inline(always)]
    fn visit<F: ContactLaw<History = L::History>>(self, law: &F) -> V::Output {
        self.visitor.visit(&ConstantRollingTorque { law: law.clone(), mu_r: self.outer.mu_r })
    }
}

/// Rebuilds an [`ElasticPlasticRolling`] around the wrapped law's fixed visit.
pub(super) struct ElasticPlasticOver<'a, L, V> {
    /// The wrapper whose law is visited.
    pub(super) outer: &'a ElasticPlasticRolling<L>,
    /// The visit to run with the rebuilt wrapper.
    pub(super) visitor: V,
}

impl<L: ContactLaw, V: LawVisitor<(L::History, Vec3)>> LawVisitor<L::History> for ElasticPlasticOver<'_, L, V> {
    type Output = V::Output;

    #[inline(always)]
    fn visit<F: ContactLaw<History = L::History>>(self, law: &F) -> V::Output {
        let o = self.outer;
        self.visitor.visit(&ElasticPlasticRolling {
            law: law.clone(),
            mu_r: o.mu_r,
            damping_ratio: o.damping_ratio,
            stiffness: o.stiffness,
        })
    }
}
