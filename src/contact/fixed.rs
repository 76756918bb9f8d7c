//! The visits of [`ContactLaw::visit_fixed`] through the laws that wrap another
//! ([`ConstantRollingTorque`], [`ElasticPlasticRolling`]): the wrapped law is visited with its
//! run-time choices fixed, and the wrapper rebuilt around what that visit hands out, so a
//! Hertz–Mindlin law with rolling resistance vectorises as the bare law does.

use super::{ConstantRollingTorque, ContactLaw, ElasticPlasticRolling, LawVisitor};
use crate::math::Vec3;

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
