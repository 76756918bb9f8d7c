//! What [`ContactLaw::visit_fixed`] hands out: [`Fixed`], a law with one run-time choice
//! held as a constant (the laws say which, through [`Fix`]), and the visits through the laws
//! that wrap another ([`ConstantRollingTorque`], [`ElasticPlasticRolling`]): the wrapped law
//! is visited with its choices fixed, and the wrapper rebuilt around what that visit hands
//! out, so a Hertz–Mindlin law with rolling resistance vectorises as the bare law does.

use std::marker::PhantomData;

use super::{
    CollisionScale, ConstantRollingTorque, ContactLaw, ElasticPlasticRolling, Kinematics, LawVisitor, PairTable,
};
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
    const HAS_REACH: bool = L::HAS_REACH;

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

    fn reach(&self) -> f64 {
        self.0.reach()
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

/// A [`PairTable`] of at most [`FixedTable::MAX_SPECIES`] species, copied, with the choice `F`
/// fixes held as a constant in every entry (what [`ContactLaw::visit_fixed_table`] hands out
/// when the entries share it). A copy, not a reference, since a law is `'static`; the copy of
/// a two-species table (nine laws) costs a few cycles per contact of the batch it serves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct FixedTable<L, F> {
    /// The table's species count n (≤ MAX_SPECIES).
    count: usize,
    /// Its (n + 1)² laws, row-major, in the first entries; the rest repeat entry 0.
    laws: [L; FIXED_TABLE_LAWS],
    marker: PhantomData<F>,
}

/// Entries of a [`FixedTable`]: (MAX_SPECIES + 1)², a power of two, so that masking an
/// index keeps it in bounds without a check.
const FIXED_TABLE_LAWS: usize = 16;

impl<L: ContactLaw + Copy, F: Fix<L>> FixedTable<L, F> {
    /// The most species a fixed table copies.
    pub(super) const MAX_SPECIES: usize = 3;

    /// `table`'s laws, whose own choice is `F`'s value in every entry; `None` for a table of
    /// more than [`Self::MAX_SPECIES`] species.
    #[inline(always)]
    pub(super) fn new(table: &PairTable<L>) -> Option<Self> {
        let all = table.entries();
        let count = table.covered();
        if count > Self::MAX_SPECIES || all.len() != (count + 1) * (count + 1) {
            return None;
        }
        let mut laws = [all[0]; FIXED_TABLE_LAWS];
        laws[..all.len()].copy_from_slice(all);
        Some(FixedTable { count, laws, marker: PhantomData })
    }

    /// The law of the contact `k`, with `F`'s choice (the index arithmetic of
    /// [`PairTable::get`], masked into the array).
    #[inline(always)]
    fn law(&self, k: &Kinematics) -> L {
        let at = super::table::entry_index(self.count, k.species[0], k.species[1]);
        F::fix(self.laws[at & (FIXED_TABLE_LAWS - 1)])
    }
}

impl<L: ContactLaw + Copy, F: Fix<L>> ContactLaw for FixedTable<L, F> {
    type History = L::History;
    const NEEDS_IDS: bool = L::NEEDS_IDS;
    const NEEDS_SPECIES: bool = true;
    const HAS_TORQUE: bool = L::HAS_TORQUE;
    const HAS_REACH: bool = L::HAS_REACH;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3 {
        self.law(k).force(k, history, dt)
    }

    #[inline(always)]
    fn force_and_torque(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> (Vec3, Vec3) {
        self.law(k).force_and_torque(k, history, dt)
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.law(k).normal_force(k)
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        self.law(k).normal_stiffness(k)
    }

    fn reach(&self) -> f64 {
        self.laws.iter().map(|l| l.reach()).fold(0.0, f64::max)
    }

    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        self.law(k).tangential_stiffness(k)
    }

    fn tangential_update(&self) -> Option<TangentialUpdate> {
        self.laws[0].tangential_update()
    }

    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        self.laws[0].spring_length(history)
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.laws.iter().map(|l| l.collision_time(c)).fold(f64::INFINITY, f64::min)
    }

    fn validate(&self) -> Result<()> {
        self.laws.iter().try_for_each(|l| l.validate())
    }

    fn check_species(&self, count: usize) -> Result<()> {
        let _ = count;
        Ok(())
    }
}

/// Visits `table` with the choice `F` fixed in each entry ([`FixedTable`]), or as it is when
/// it is too large to copy. The caller has checked that `F`'s value is every entry's own.
#[inline(always)]
pub(super) fn visit_table<L, F, V>(table: &PairTable<L>, visitor: V) -> V::Output
where
    L: ContactLaw + Copy,
    F: Fix<L>,
    V: LawVisitor<L::History>,
{
    match FixedTable::<L, F>::new(table) {
        Some(fixed) => visitor.visit(&fixed),
        None => visitor.visit(table),
    }
}
