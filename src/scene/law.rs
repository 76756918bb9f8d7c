//! One law type for both normal models, so that the scene dispatch compiles one engine for
//! the linear law and Hertz–Mindlin (and one for each of their pair tables and rolling
//! wrappers), not one per model: each engine copy costs seconds of release build.
//!
//! The bits are each law's own: [`SceneLaw`] calls the law it holds, which computes exactly
//! what it computes alone, and both keep the same history (the tangential spring, a
//! [`Vec3`]), so a scene's state hash is that of the same scene built in Rust with the plain
//! law (`tests/scenes.rs`). Its `Debug` text is the held law's, so a checkpoint's scene
//! fingerprint is too.

use crate::contact::{CollisionScale, ContactLaw, HertzMindlin, Kinematics, LinearSpringDashpot, TangentialUpdate};
use crate::error::Result;
use crate::math::Vec3;

/// The law of one pair of a scene: a normal model of the registry with its tangential
/// spring.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum SceneLaw {
    /// `contact.normal = "linear"`.
    Linear(LinearSpringDashpot),
    /// `contact.normal = "hertz"`.
    Hertz(HertzMindlin),
}

impl std::fmt::Debug for SceneLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SceneLaw::Linear(l) => l.fmt(f),
            SceneLaw::Hertz(h) => h.fmt(f),
        }
    }
}

/// Calls `$body` with `$l` bound to the held law.
macro_rules! with_law {
    ($self:expr, $l:ident => $body:expr) => {
        match $self {
            SceneLaw::Linear($l) => $body,
            SceneLaw::Hertz($l) => $body,
        }
    };
}

impl ContactLaw for SceneLaw {
    type History = Vec3;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Vec3, dt: f64) -> Vec3 {
        with_law!(self, l => l.force(k, history, dt))
    }

    #[inline(always)]
    fn force_and_torque(&self, k: &Kinematics, history: &mut Vec3, dt: f64) -> (Vec3, Vec3) {
        with_law!(self, l => l.force_and_torque(k, history, dt))
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        with_law!(self, l => l.normal_force(k))
    }

    fn normal_stiffness(&self, k: &Kinematics) -> f64 {
        with_law!(self, l => l.normal_stiffness(k))
    }

    fn tangential_stiffness(&self, k: &Kinematics) -> Option<f64> {
        with_law!(self, l => l.tangential_stiffness(k))
    }

    fn tangential_update(&self) -> Option<TangentialUpdate> {
        with_law!(self, l => l.tangential_update())
    }

    fn spring_length(&self, history: &Vec3) -> Option<f64> {
        with_law!(self, l => l.spring_length(history))
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        with_law!(self, l => l.collision_time(c))
    }

    fn validate(&self) -> Result<()> {
        with_law!(self, l => l.validate())
    }

    fn check_species(&self, count: usize) -> Result<()> {
        with_law!(self, l => l.check_species(count))
    }
}

// Both laws take the trait's defaults for these; the enum must keep them equal.
const _: () = assert!(
    !LinearSpringDashpot::NEEDS_IDS
        && !LinearSpringDashpot::NEEDS_SPECIES
        && !LinearSpringDashpot::HAS_TORQUE
        && !HertzMindlin::NEEDS_IDS
        && !HertzMindlin::NEEDS_SPECIES
        && !HertzMindlin::HAS_TORQUE
);
