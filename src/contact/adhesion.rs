//! The adhesion part of a contact law: an attraction between touching bodies (the slot that
//! cohesion models fill). None for now: [`NoAdhesion`] costs nothing.

use super::Kinematics;
use super::normal::NormalForce;
use crate::error::Result;

/// An adhesion part: an attractive normal force (N, ≥ 0, pulling the bodies together),
/// subtracted from the normal part's force.
pub trait AdhesionModel: Clone + Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    /// Whether the part attracts at all (false: the law skips it at compile time).
    const ACTIVE: bool;
    /// The attraction of the contact `k` whose normal part gave `normal`, N.
    fn attraction(&self, k: &Kinematics, normal: &NormalForce) -> f64;
    /// Checks the parameters.
    fn validate(&self) -> Result<()>;
}

/// No adhesion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoAdhesion;

impl AdhesionModel for NoAdhesion {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn attraction(&self, _: &Kinematics, _: &NormalForce) -> f64 {
        0.0
    }
    fn validate(&self) -> Result<()> {
        Ok(())
    }
}
