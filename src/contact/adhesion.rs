//! The adhesion part of a contact law: an attraction between the bodies, while they touch and,
//! for a part with a reach, across a gap. [`NoAdhesion`] costs nothing; the cohesion models
//! are LIGGGHTS' simplified JKR ([`Sjkr`], `contact/sjkr.rs`) and Willet's liquid bridge
//! ([`LiquidBridge`], `contact/bridge.rs`).

use super::Kinematics;
use super::normal::NormalForce;
use crate::error::Result;

pub use super::bridge::{BridgeState, LiquidBridge};
pub use super::sjkr::Sjkr;

/// An adhesion part: an attractive normal force (N, ≥ 0, pulling the bodies together),
/// subtracted from the normal part's force.
///
/// The composed law ([`Contact`](super::Contact)) bounds its friction by the normal part's
/// repulsion alone (|F_t| ≤ μ F_n,rep, not μ |F_n,rep − F_adh| as LIGGGHTS does), and hands
/// the part a contact across a gap (overlap ≤ 0, [`Kinematics::overlap`] minus the gap) only
/// when [`AdhesionModel::HAS_REACH`] is true; the normal, tangential and rolling parts are
/// then silent and their histories cleared.
pub trait AdhesionModel: Clone + Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    /// Whether the part attracts at all (false: the law skips it at compile time).
    const ACTIVE: bool;
    /// Whether the part acts across a gap up to [`AdhesionModel::reach`] (the law's
    /// [`ContactLaw::HAS_REACH`](super::ContactLaw::HAS_REACH)).
    const HAS_REACH: bool = false;
    /// The part's state per contact (`()`, or whether a liquid bridge has formed); the last
    /// member of the composed law's history.
    type History: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + crate::checkpoint::HistoryData + 'static;
    /// The gap across which the part acts, m (read only with `HAS_REACH`).
    fn reach(&self) -> f64 {
        0.0
    }
    /// The attraction of the contact `k` whose normal part gave `normal` (zero across a gap),
    /// N, advancing the part's `history`.
    fn attraction(&self, k: &Kinematics, normal: &NormalForce, history: &mut Self::History) -> f64;
    /// Checks the parameters.
    fn validate(&self) -> Result<()>;
}

/// No adhesion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoAdhesion;

impl AdhesionModel for NoAdhesion {
    const ACTIVE: bool = false;
    type History = ();
    #[inline(always)]
    fn attraction(&self, _: &Kinematics, _: &NormalForce, _: &mut ()) -> f64 {
        0.0
    }
    fn validate(&self) -> Result<()> {
        Ok(())
    }
}
