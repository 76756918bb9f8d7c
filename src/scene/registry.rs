//! The registry: one table from the names a scene file uses to the types that implement
//! them, in the spirit of LIGGGHTS' `PairStyle(gran/hooke, PairGranHooke)`. The dispatch
//! (`match name { … }`), the lists of known names that errors print and the reference
//! page's lists all come from the tables in this file: **adding a model is one line** in
//! its table plus the type that implements the family's trait.
//!
//! Each family generates:
//! * a `pub const` list of its names (for errors, docs and tests), and
//! * a dispatcher `fn(key, name, visitor)` that calls `visitor.visit::<Type>()` for the type
//!   registered under `name`, or refuses an unknown name with [`Error::SceneFile`] naming
//!   the key and listing the known names.

use crate::contact::{
    ConstantRollingTorque, ContactLaw, ElasticPlasticRolling, HertzMindlin, Material, RollingStiffness,
};
use crate::error::{Error, Result};
use crate::geometry::{
    Attachment, Drum, DrumEnds, Ends, Geometry, LifterDrum, Lifters, MeshWall, Meshed, TriangleMesh,
};
use crate::integrator::{AdamsBashforth3, Integrator, SymplecticEuler, VelocityVerlet};

use super::Scene;
use super::cohesive::SceneAdhesion;
use super::law::SceneLaw;
use crate::contact::adhesion::{LiquidBridge, Sjkr};

/// Generates a family: the list of names and the dispatcher over the registered types.
macro_rules! registry {
    ($(
        $(#[$doc:meta])*
        $family:ident: $names:ident, $visitor:ident {
            $($name:literal => $ty:ty),+ $(,)?
        }
    )*) => {$(
        $(#[$doc])*
        pub const $names: &[&str] = &[$($name),+];

        #[doc = concat!("Calls `v.visit::<T>()` for the type `T` registered under `name` in [`", stringify!($names), "`].")]
        pub(crate) fn $family<V: $visitor>(key: &str, name: &str, v: V) -> Result<V::Out> {
            match name {
                $($name => v.visit::<$ty>(),)+
                other => Err(unknown(key, other, $names)),
            }
        }
    )*};
}

registry! {
    /// Normal models (`contact.normal`): the force along the normal, with the history
    /// spring of `contact.tangential` beside it.
    normal: NORMAL_MODELS, NormalVisitor {
        "linear" => Linear,
        "hertz" => Hertz,
    }
    /// Rolling resistance (`contact.rolling`), around any normal model.
    rolling: ROLLING_MODELS, RollingVisitor {
        "none" => NoRolling,
        "cdt" => Cdt,
        "epsd" => Epsd,
        "epsd2" => Epsd2,
        "epsd3" => Epsd3,
    }
    /// Cohesion (`contact.cohesion`): the adhesion part of the law, around either normal
    /// model.
    cohesion: COHESION_MODELS, CohesionVisitor {
        "none" => NoCohesion,
        "sjkr" => SimplifiedJkr,
        "liquid-bridge" => WilletBridge,
    }
    /// Shells (`drum.shell`).
    shell: SHELLS, ShellVisitor {
        "smooth" => Smooth,
        "lifters" => WithLifters,
        "mesh" => WithMesh,
    }
    /// Integrators (`run.integrator`).
    integrator: INTEGRATORS, IntegratorVisitor {
        "adams-bashforth-3" => AdamsBashforth3,
        "velocity-verlet" => VelocityVerlet,
        "symplectic-euler" => SymplecticEuler,
    }
}

/// Tangential models (`contact.tangential`). Both normal models carry the same history
/// spring (rotated into the tangent plane, Coulomb-capped, truncated when it slips), set by
/// `contact.coulomb_cap` and `contact.tangential_update`; it is the only one so far.
pub const TANGENTIAL_MODELS: &[&str] = &["history"];

/// The error for a name the registry does not know.
pub(crate) fn unknown(key: &str, name: &str, known: &[&str]) -> Error {
    super::key_err(key, format!("unknown model \"{name}\"; the registry knows: {}", known.join(", ")))
}

/// A species, or the walls, as a side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Species(usize),
    Wall,
}

/// A normal model: the law of one contact between two sides, from the scene.
pub(crate) trait NormalModel {
    /// The law between `a` and `b`, the scene's `[[pairs]]` entry `pair` applied.
    fn law(scene: &Scene, a: Side, b: Side, pair: Option<&super::PairSpec>) -> Result<SceneLaw>;
}

/// Visits a [`NormalModel`].
pub(crate) trait NormalVisitor {
    type Out;
    fn visit<M: NormalModel>(self) -> Result<Self::Out>;
}

/// The paper's linear spring–dashpot ([`LinearSpringDashpot`]).
pub(crate) struct Linear;

impl NormalModel for Linear {
    fn law(scene: &Scene, _: Side, _: Side, pair: Option<&super::PairSpec>) -> Result<SceneLaw> {
        let mut l = scene.law();
        l.tangential = scene.tangential_update();
        if let Some(p) = pair {
            l.kn = p.kn_n_per_m.unwrap_or(l.kn);
            l.kt = p.kt_n_per_m.unwrap_or(l.kt);
            l.eta_n = p.damping_ratio_normal.unwrap_or(l.eta_n);
            l.eta_t = p.damping_ratio_tangential.unwrap_or(l.eta_t);
            l.mu = p.friction.unwrap_or(l.mu);
        }
        Ok(SceneLaw::Linear(l))
    }
}

/// Hertz–Mindlin from `[[materials]]` by LIGGGHTS' mixing rules ([`HertzMindlin::mixed`]).
pub(crate) struct Hertz;

impl NormalModel for Hertz {
    fn law(scene: &Scene, a: Side, b: Side, pair: Option<&super::PairSpec>) -> Result<SceneLaw> {
        let ma = scene.material_of(a)?;
        let mb = match b {
            Side::Wall if scene.contact.wall_material.is_none() => ma.clone(),
            b => scene.material_of(b)?,
        };
        let mixed = HertzMindlin::mixed(&ma, &mb)?;
        let law = match pair {
            Some(p) if p.restitution.is_some() || p.friction.is_some() => HertzMindlin::new(
                mixed.effective_youngs_modulus(),
                mixed.effective_shear_modulus(),
                p.restitution.unwrap_or(mixed.restitution()),
                p.friction.unwrap_or(mixed.friction()),
            ),
            _ => mixed,
        };
        Ok(SceneLaw::Hertz(law.with_tangential(scene.tangential_update())))
    }
}

impl Scene {
    /// The material of a side: the species' (or `particles.material`), or the walls'
    /// (`contact.wall_material`, else the species' own: `a` of the pair asks for it).
    fn material_of(&self, side: Side) -> Result<Material> {
        let (key, name) = match side {
            Side::Species(_) if self.species.is_empty() => ("particles.material".to_string(), &self.particles.material),
            Side::Species(k) => (format!("species[{k}].material"), &self.species[k].material),
            Side::Wall => ("contact.wall_material".to_string(), &self.contact.wall_material),
        };
        let Some(name) = name else {
            return Err(super::key_err(
                &key,
                "is needed with contact.normal = \"hertz\": name a [[materials]] entry".into(),
            ));
        };
        let m = self.materials.iter().find(|m| &m.name == name).ok_or_else(|| {
            let known: Vec<&str> = self.materials.iter().map(|m| m.name.as_str()).collect();
            super::key_err(&key, format!("no [[materials]] entry is named \"{name}\"; there are: {}", known.join(", ")))
        })?;
        Ok(Material::new(m.name.clone(), m.youngs_modulus_pa, m.poisson_ratio, m.restitution, m.friction))
    }
}

/// A rolling resistance model: wraps any law.
pub(crate) trait RollingModel {
    /// The wrapped law.
    type Law<L: ContactLaw>: ContactLaw;
    /// The shells and integrators compiled for this model around the base law `L`.
    type Breadth<L: super::build::BaseLaw>: super::build::Breadth;
    /// `law` with the scene's rolling parameters.
    fn wrap<L: ContactLaw>(scene: &Scene, law: L) -> Self::Law<L>;
}

/// Visits a [`RollingModel`].
pub(crate) trait RollingVisitor {
    type Out;
    fn visit<R: RollingModel>(self) -> Result<Self::Out>;
}

/// No rolling resistance: the law as it is.
pub(crate) struct NoRolling;
/// LIGGGHTS' `cdt` ([`ConstantRollingTorque`]).
pub(crate) struct Cdt;
/// LIGGGHTS' `epsd` ([`ElasticPlasticRolling::new`], with `contact.rolling_damping_ratio`).
pub(crate) struct Epsd;
/// LIGGGHTS' `epsd2` ([`ElasticPlasticRolling::epsd2`]).
pub(crate) struct Epsd2;
/// LIGGGHTS' `epsd3` (`epsd` with the spring coefficient `contact.rolling_stiffness_coefficient`).
pub(crate) struct Epsd3;

impl RollingModel for NoRolling {
    type Law<L: ContactLaw> = L;
    type Breadth<L: super::build::BaseLaw> = L::Plain;
    fn wrap<L: ContactLaw>(_: &Scene, law: L) -> L {
        law
    }
}

impl RollingModel for Cdt {
    type Law<L: ContactLaw> = ConstantRollingTorque<L>;
    type Breadth<L: super::build::BaseLaw> = L::Cdt;
    fn wrap<L: ContactLaw>(scene: &Scene, law: L) -> Self::Law<L> {
        ConstantRollingTorque::new(law, scene.contact.rolling_friction)
    }
}

impl RollingModel for Epsd {
    type Law<L: ContactLaw> = ElasticPlasticRolling<L>;
    type Breadth<L: super::build::BaseLaw> = L::Epsd;
    fn wrap<L: ContactLaw>(scene: &Scene, law: L) -> Self::Law<L> {
        let r = ElasticPlasticRolling::new(law, scene.contact.rolling_friction);
        if scene.contact.rolling_damping_ratio > 0.0 {
            r.with_damping_ratio(scene.contact.rolling_damping_ratio)
        } else {
            r
        }
    }
}

impl RollingModel for Epsd2 {
    type Law<L: ContactLaw> = ElasticPlasticRolling<L>;
    type Breadth<L: super::build::BaseLaw> = L::Epsd;
    fn wrap<L: ContactLaw>(scene: &Scene, law: L) -> Self::Law<L> {
        ElasticPlasticRolling::epsd2(law, scene.contact.rolling_friction)
    }
}

impl RollingModel for Epsd3 {
    type Law<L: ContactLaw> = ElasticPlasticRolling<L>;
    type Breadth<L: super::build::BaseLaw> = L::Epsd;
    fn wrap<L: ContactLaw>(scene: &Scene, law: L) -> Self::Law<L> {
        Epsd::wrap(scene, law).with_stiffness(RollingStiffness::Normal(scene.contact.rolling_stiffness_coefficient))
    }
}

/// A cohesion model: the scene's adhesion part, or none.
pub(crate) trait CohesionModel {
    /// The part with the scene's parameters (checked by [`Scene::validate`]).
    fn part(scene: &Scene) -> Option<SceneAdhesion>;
}

/// Visits a [`CohesionModel`].
pub(crate) trait CohesionVisitor {
    type Out;
    fn visit<C: CohesionModel>(self) -> Result<Self::Out>;
}

/// No cohesion: the law as it is, with the bits of a scene written before cohesion existed.
pub(crate) struct NoCohesion;
/// LIGGGHTS' `cohesion sjkr` ([`Sjkr`]).
pub(crate) struct SimplifiedJkr;
/// Willet's liquid bridge ([`LiquidBridge`]).
pub(crate) struct WilletBridge;

impl CohesionModel for NoCohesion {
    fn part(_: &Scene) -> Option<SceneAdhesion> {
        None
    }
}

impl CohesionModel for SimplifiedJkr {
    fn part(scene: &Scene) -> Option<SceneAdhesion> {
        Some(SceneAdhesion::Sjkr(Sjkr::new(scene.contact.cohesion_energy_density_j_m3.unwrap_or(f64::NAN))))
    }
}

impl CohesionModel for WilletBridge {
    fn part(scene: &Scene) -> Option<SceneAdhesion> {
        let c = &scene.contact;
        Some(SceneAdhesion::Bridge(
            LiquidBridge::willet()
                .liquid_bridge_volume(c.liquid_bridge_volume_m3.unwrap_or(f64::NAN))
                .surface_tension(c.surface_tension_n_m.unwrap_or(f64::NAN))
                .contact_angle(c.contact_angle_rad),
        ))
    }
}

/// A shell: the geometry of a drum with ends `E`.
pub(crate) trait ShellModel {
    /// The integrators compiled for this shell (with a plain law).
    type Integrators: super::build::IntegratorSet;
    /// The geometry.
    type Geometry<E: Ends>: Geometry + Clone
    where
        Drum<E>: Geometry;
    /// The scene's geometry.
    fn geometry<E: Ends>(scene: &Scene, drum: Drum<E>) -> Result<Self::Geometry<E>>
    where
        Drum<E>: Geometry;
}

/// Visits a [`ShellModel`].
pub(crate) trait ShellVisitor {
    type Out;
    fn visit<S: ShellModel>(self) -> Result<Self::Out>;
}

/// The smooth drum ([`Drum`]).
pub(crate) struct Smooth;
/// A drum with lifters ([`LifterDrum`], `[drum.lifters]`).
pub(crate) struct WithLifters;

impl ShellModel for Smooth {
    type Integrators = super::build::AllIntegrators;
    type Geometry<E: Ends>
        = Drum<E>
    where
        Drum<E>: Geometry;
    fn geometry<E: Ends>(_: &Scene, drum: Drum<E>) -> Result<Drum<E>>
    where
        Drum<E>: Geometry,
    {
        Ok(drum)
    }
}

impl ShellModel for WithLifters {
    type Integrators = super::build::Ab3Only;
    type Geometry<E: Ends>
        = LifterDrum<E>
    where
        Drum<E>: Geometry;
    fn geometry<E: Ends>(scene: &Scene, drum: Drum<E>) -> Result<LifterDrum<E>>
    where
        Drum<E>: Geometry,
    {
        let l = scene.drum.lifters.clone().unwrap_or_default();
        Ok(LifterDrum::new(drum, Lifters::new(l.count, l.height_m, l.thickness_m)))
    }
}

/// A drum whose shell is a triangle mesh ([`Meshed`] over [`DrumEnds`], `[drum.mesh]`).
pub(crate) struct WithMesh;

impl ShellModel for WithMesh {
    type Integrators = super::build::Ab3Only;
    type Geometry<E: Ends>
        = Meshed<DrumEnds<E>>
    where
        Drum<E>: Geometry;
    fn geometry<E: Ends>(scene: &Scene, drum: Drum<E>) -> Result<Meshed<DrumEnds<E>>>
    where
        Drum<E>: Geometry,
    {
        let m = scene.drum.mesh.clone().unwrap_or_default();
        let mesh = TriangleMesh::read_stl(&m.file)?.scaled(m.scale)?;
        let attachment = match m.attachment {
            super::MeshAttachmentKind::Fixed => Attachment::Fixed,
            _ => Attachment::Shell,
        };
        Meshed::new(DrumEnds::new(drum), MeshWall::with_feature_angle(mesh, m.feature_angle_deg)?.attached(attachment))
    }
}

/// Visits an integrator type.
pub(crate) trait IntegratorVisitor {
    type Out;
    fn visit<I: Integrator + Clone + SceneIntegrator>(self) -> Result<Self::Out>;
}

/// An integrator a scene can name.
pub(crate) trait SceneIntegrator: Sized {
    /// A fresh integrator.
    fn make() -> Self;
}

impl SceneIntegrator for AdamsBashforth3 {
    fn make() -> Self {
        AdamsBashforth3::new()
    }
}

impl SceneIntegrator for VelocityVerlet {
    fn make() -> Self {
        VelocityVerlet::new()
    }
}

impl SceneIntegrator for SymplecticEuler {
    fn make() -> Self {
        SymplecticEuler::new()
    }
}
