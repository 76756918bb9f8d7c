//! The law of a scene with cohesion (`contact.cohesion` other than `"none"`): the scene's
//! normal model composed with one adhesion part, for every pair and the walls. One type for
//! both normal models and both cohesion models, as [`SceneLaw`](super::law::SceneLaw) is one
//! for the normal models, so that cohesion adds two engine copies to the build, not eight.

use crate::contact::adhesion::{AdhesionModel, BridgeState, LiquidBridge, Sjkr};
use crate::contact::normal::{HertzNormal, LinearNormal, NormalForce};
use crate::contact::tangential::{ConstantStiffness, MindlinStiffness};
use crate::contact::{CollisionScale, Contact, ContactLaw, Kinematics, NoRolling, TangentialUpdate};
use crate::error::Result;
use crate::math::Vec3;

use super::law::SceneLaw;

/// The adhesion part a scene names: `"sjkr"` or `"liquid-bridge"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum SceneAdhesion {
    Sjkr(Sjkr),
    Bridge(LiquidBridge),
}

impl AdhesionModel for SceneAdhesion {
    const ACTIVE: bool = true;
    const HAS_REACH: bool = true;
    type History = BridgeState;

    /// Zero for sjkr (it acts only while touching), the rupture distance for a bridge.
    fn reach(&self) -> f64 {
        match self {
            SceneAdhesion::Sjkr(_) => 0.0,
            SceneAdhesion::Bridge(b) => b.reach(),
        }
    }

    #[inline(always)]
    fn attraction(&self, k: &Kinematics, normal: &NormalForce, history: &mut BridgeState) -> f64 {
        match self {
            SceneAdhesion::Sjkr(s) => s.attraction(k, normal, &mut ()),
            SceneAdhesion::Bridge(b) => b.attraction(k, normal, history),
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            SceneAdhesion::Sjkr(s) => s.validate(),
            SceneAdhesion::Bridge(b) => b.validate(),
        }
    }
}

/// A scene's normal model with its spring and the scene's adhesion part.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum CohesiveLaw {
    /// `contact.normal = "linear"`.
    Linear(Contact<LinearNormal, ConstantStiffness, NoRolling, SceneAdhesion>),
    /// `contact.normal = "hertz"`.
    Hertz(Contact<HertzNormal, MindlinStiffness, NoRolling, SceneAdhesion>),
}

impl CohesiveLaw {
    /// `law` (its parts, the same bits) with the adhesion part `adhesion`.
    pub(crate) fn new(law: SceneLaw, adhesion: SceneAdhesion) -> Self {
        match law {
            SceneLaw::Linear(l) => CohesiveLaw::Linear(l.composed().with_adhesion(adhesion)),
            SceneLaw::Hertz(h) => CohesiveLaw::Hertz(h.composed().with_adhesion(adhesion)),
        }
    }
}

impl std::fmt::Debug for CohesiveLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CohesiveLaw::Linear(l) => l.fmt(f),
            CohesiveLaw::Hertz(h) => h.fmt(f),
        }
    }
}

/// Calls `$body` with `$l` bound to the held law.
macro_rules! with_law {
    ($self:expr, $l:ident => $body:expr) => {
        match $self {
            CohesiveLaw::Linear($l) => $body,
            CohesiveLaw::Hertz($l) => $body,
        }
    };
}

impl ContactLaw for CohesiveLaw {
    type History = (Vec3, (), BridgeState);
    const HAS_REACH: bool = true;

    #[inline(always)]
    fn force(&self, k: &Kinematics, history: &mut Self::History, dt: f64) -> Vec3 {
        with_law!(self, l => l.force(k, history, dt))
    }

    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        with_law!(self, l => l.normal_force(k))
    }

    fn reach(&self) -> f64 {
        with_law!(self, l => l.reach())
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

    fn spring_length(&self, history: &Self::History) -> Option<f64> {
        with_law!(self, l => l.spring_length(history))
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        with_law!(self, l => l.collision_time(c))
    }

    fn validate(&self) -> Result<()> {
        with_law!(self, l => l.validate())
    }
}

// The composed laws take the trait's defaults for these; the enum must keep them equal.
const _: () = assert!(
    !<Contact<LinearNormal, ConstantStiffness, NoRolling, SceneAdhesion> as ContactLaw>::HAS_TORQUE
        && !<Contact<HertzNormal, MindlinStiffness, NoRolling, SceneAdhesion> as ContactLaw>::HAS_TORQUE
        && <Contact<LinearNormal, ConstantStiffness, NoRolling, SceneAdhesion> as ContactLaw>::HAS_REACH
        && <Contact<HertzNormal, MindlinStiffness, NoRolling, SceneAdhesion> as ContactLaw>::HAS_REACH
);
