//! From a checked scene to a running simulation: the law of every pair (plain, or a pair
//! table), the rolling wrapper, the shell and ends, the integrator, then the builder's
//! settings. Each step is a visitor of the registry ([`super::registry`]), so the
//! simulation inside the box is the monomorphised `Simulation<L, G, I>` a Rust program
//! would build, with the same bits.
//!
//! **What is compiled.** Every combination of law, shell, ends and integrator is a copy of
//! the engine (several seconds of release build each), so the default build compiles 10:
//!
//! | law | shells × ends | integrators |
//! |---|---|---|
//! | the plain linear law (one for every pair, a wall law of its own allowed), no rolling resistance: the paper's kind of scene, its own fastest engine | smooth, lifters, mesh × periodic, capped | Adams–Bashforth 3 |
//! | every other law: a pair table of [`SceneLaw`] (linear or Hertz–Mindlin, a table of one for one species), bare or under `epsd`, `epsd2`, `epsd3` | smooth × periodic, capped | Adams–Bashforth 3 |
//!
//! The cargo feature `scene-all` adds `cdt`, lifters and meshes for every law, and velocity Verlet and
//! symplectic Euler for the plain linear law (about two dozen copies). Another combination is refused
//! naming the key, the feature and this table; Rust builds any (`SimulationBuilder`). One
//! law type for both normal models ([`SceneLaw`]) halves the copies and keeps each law's
//! bits (`tests/scenes.rs`).

use std::marker::PhantomData;
use std::path::PathBuf;

use super::cohesive::{CohesiveLaw, SceneAdhesion};
use super::law::SceneLaw;
use super::registry::{self, NormalModel, NormalVisitor, RollingModel, RollingVisitor, SceneIntegrator, Side};
use super::registry::{IntegratorVisitor, ShellModel, ShellVisitor};
use super::run::Shared;
use super::{EndsKind, FillKind, Scene, key_err};
use crate::contact::{ContactLaw, PairTable};
use crate::error::Result;
use crate::geometry::{Drum, Geometry, rpm};
use crate::integrator::{AdamsBashforth3, Integrator};
use crate::math::vec3;
use crate::particles::{Fill, SizeDistribution, Species};
use crate::simulation::{AnySimulation, SimulationBuilder};
use crate::vtk::VtkOutput;

/// The name of Adams–Bashforth 3 in the registry.
const AB3: &str = "adams-bashforth-3";

/// ParaView frames to attach while the types are known (the force chains need the law).
#[derive(Debug, Clone)]
pub(crate) struct VtkRequest {
    pub dir: PathBuf,
    pub every: u64,
    pub surface: bool,
    pub chains: bool,
    pub on_failure: crate::simulation::OutputFailure,
}

/// A built scene.
pub(crate) struct Built {
    pub sim: Box<dyn AnySimulation>,
    pub vtk: Option<Shared<VtkOutput>>,
}

/// What every step of the dispatch carries.
pub(crate) struct Ctx<'a> {
    scene: &'a Scene,
    vtk: Option<VtkRequest>,
}

impl Scene {
    /// The scene built through the registry, with ParaView frames when asked for.
    pub(crate) fn build_with(&self, vtk: Option<VtkRequest>) -> Result<Built> {
        self.validate()?;
        registry::normal("contact.normal", &self.contact.normal, NormalStep { ctx: Ctx { scene: self, vtk } })
    }

    /// The name of species `k` in `[[pairs]]` and messages (`"particles"` without species).
    pub(crate) fn species_name(&self, k: usize) -> String {
        match self.species.get(k) {
            None => "particles".into(),
            Some(sp) if sp.name.is_empty() => format!("species {k}"),
            Some(sp) => sp.name.clone(),
        }
    }

    /// The `[[pairs]]` entry of species `a` with species `b` (or the walls, `b` = None).
    pub(crate) fn pair_for(&self, a: usize, b: Option<usize>) -> Option<&super::PairSpec> {
        let (na, nb) = (self.species_name(a), b.map_or("wall".to_string(), |b| self.species_name(b)));
        self.pairs.iter().find(|p| {
            p.between.len() == 2
                && ((p.between[0] == na && p.between[1] == nb) || (p.between[0] == nb && p.between[1] == na))
        })
    }

    /// The builder's settings that do not change its type: particles, fill, time step,
    /// gravity, skin, threads and the checks' options; a shape file that cannot be read
    /// (since `validate` read it) is an error.
    pub(crate) fn settings<L: ContactLaw, G: Geometry, I: Integrator + Clone>(
        &self,
        mut b: SimulationBuilder<L, G, I>,
    ) -> Result<SimulationBuilder<L, G, I>> {
        let p = &self.particles;
        if self.species.is_empty() {
            b = b
                .density(p.density_kg_m3)
                .sizes(SizeDistribution { min_diameter: p.diameter_min_m, max_diameter: p.diameter_max_m });
            if let Some(t) = super::shape_template("particles", &p.shape, &p.shape_file)? {
                b = b.shape(t);
            }
        }
        for (k, sp) in self.species.iter().enumerate() {
            let sizes = SizeDistribution { min_diameter: sp.diameter_min_m, max_diameter: sp.diameter_max_m };
            let mut species =
                Species::new(self.species_name(k), sp.density_kg_m3, sizes).volume_fraction(sp.volume_fraction);
            if let Some(t) = super::shape_template(&format!("species[{k}]"), &sp.shape, &sp.shape_file)? {
                species = species.with_shape(t);
            }
            b = b.species(species);
        }
        let mut fill = match p.fill {
            FillKind::Lattice => Fill::lattice(p.count),
            FillKind::Poured => Fill::poured(p.count),
        }
        .with_speed(p.initial_speed_m_s);
        if let Some(s) = p.spacing_m {
            fill = fill.with_spacing(s);
        }
        let r = &self.run;
        b = b
            .fill(fill)
            .seed(p.seed)
            .dt(r.dt_s)
            .gravity(vec3(0.0, -r.gravity_m_s2, 0.0))
            .skin(r.skin_m)
            .threads(r.threads);
        if r.allow_large_dt {
            b = b.allow_large_dt();
        }
        if let Some(n) = r.steps_per_collision {
            b = b.steps_per_collision(n);
        }
        if let Some(f) = r.max_overlap_fraction {
            b = b.max_overlap_fraction(f);
        }
        if let Some(v) = r.impact_speed_m_s {
            b = b.impact_speed(v);
        }
        Ok(b)
    }

    /// The periodic drum of `[drum]`.
    pub(crate) fn periodic_drum(&self) -> Drum<crate::geometry::Periodic> {
        let d = &self.drum;
        Drum::periodic(d.radius_m, d.length_m, rpm(d.speed_rpm))
    }

    /// The capped drum of `[drum]`.
    pub(crate) fn capped_drum(&self) -> Drum<crate::geometry::Capped> {
        let d = &self.drum;
        Drum::capped(d.radius_m, d.length_m, rpm(d.speed_rpm))
    }
}

struct NormalStep<'a> {
    ctx: Ctx<'a>,
}

impl NormalVisitor for NormalStep<'_> {
    type Out = Built;
    fn visit<M: NormalModel>(self) -> Result<Built> {
        let s = self.ctx.scene;
        let n = s.species.len().max(1);
        // Species a with species b, or with the walls (b = None).
        let law = |a: usize, b: Option<usize>| {
            M::law(s, Side::Species(a), b.map_or(Side::Wall, Side::Species), s.pair_for(a, b))
        };
        let (first, first_wall) = (law(0, Some(0))?, law(0, None)?);
        let mut plain = true;
        'check: for a in 0..n {
            if law(a, None)? != first_wall {
                plain = false;
                break;
            }
            for b in a..n {
                if law(a, Some(b))? != first {
                    plain = false;
                    break 'check;
                }
            }
        }
        // Cohesion: the same table, each law with the scene's adhesion part.
        let cohesion = &s.contact.cohesion;
        if let Some(part) = registry::cohesion("contact.cohesion", cohesion, CohesionPart(s))? {
            let mut table = PairTable::new(n, CohesiveLaw::new(first, part));
            for a in 0..n {
                for b in a..n {
                    table = table.pair(a as u16, b as u16, CohesiveLaw::new(law(a, Some(b))?, part));
                }
                table = table.wall(a as u16, CohesiveLaw::new(law(a, None)?, part));
            }
            return rolling_step(self.ctx, table, None);
        }
        match (first, first_wall) {
            // The paper's kind of scene keeps the plain linear law: the fastest engine.
            (SceneLaw::Linear(l), SceneLaw::Linear(w)) if plain && s.contact.rolling == "none" => {
                <FastPath as Breadth>::go(self.ctx, l, Some(w).filter(|w| *w != l))
            }
            // Every other law is a table of `SceneLaw`s (one species: a table of one).
            _ => {
                let mut table = PairTable::new(n, first);
                for a in 0..n {
                    for b in a..n {
                        table = table.pair(a as u16, b as u16, law(a, Some(b))?);
                    }
                    table = table.wall(a as u16, law(a, None)?);
                }
                rolling_step(self.ctx, table, None)
            }
        }
    }
}

fn rolling_step<L: BaseLaw>(ctx: Ctx<'_>, law: L, wall: Option<L>) -> Result<Built> {
    let name = ctx.scene.contact.rolling.clone();
    registry::rolling("contact.rolling", &name, RollingStep::<L> { ctx, law, wall })
}

struct RollingStep<'a, L> {
    ctx: Ctx<'a>,
    law: L,
    wall: Option<L>,
}

impl<L: BaseLaw> RollingVisitor for RollingStep<'_, L> {
    type Out = Built;
    fn visit<R: RollingModel>(self) -> Result<Built> {
        let s = self.ctx.scene;
        let law = R::wrap(s, self.law);
        let wall = self.wall.map(|w| R::wrap(s, w));
        <R::Breadth<L> as Breadth>::go(self.ctx, law, wall)
    }
}

/// A law of the dispatch (the pair table of [`SceneLaw`]s), with the breadth compiled for it
/// bare and under each rolling model: the table below.
pub(crate) trait BaseLaw: ContactLaw {
    /// Without rolling resistance.
    type Plain: Breadth;
    /// Under `cdt`.
    type Cdt: Breadth;
    /// Under `epsd`, `epsd2`, `epsd3`.
    type Epsd: Breadth;
}

/// What is compiled: one line per base law, its breadth without rolling resistance, under
/// `cdt` and under the `epsd` family (see the module documentation).
macro_rules! compiled {
    ($($law:ty => $plain:ty, $cdt:ty, $epsd:ty;)*) => {$(
        impl BaseLaw for $law {
            type Plain = $plain;
            type Cdt = $cdt;
            type Epsd = $epsd;
        }
    )*};
}

#[cfg(not(feature = "scene-all"))]
compiled! {
    // base law                no rolling   cdt                epsd, epsd2, epsd3
    PairTable<SceneLaw> =>    SmoothAb3,   Refused,           SmoothAb3;
    PairTable<CohesiveLaw> => SmoothAb3,   CohesionRolling,   CohesionRolling;
}

/// The plain linear law without rolling resistance (the paper's kind of scene).
#[cfg(not(feature = "scene-all"))]
type FastPath = ShellsAb3;

#[cfg(feature = "scene-all")]
compiled! {
    PairTable<SceneLaw> =>    ShellsAb3,   ShellsAb3,         ShellsAb3;
    PairTable<CohesiveLaw> => ShellsAb3,   CohesionRolling,   CohesionRolling;
}

#[cfg(feature = "scene-all")]
type FastPath = Full;

/// Which shells and integrators are compiled for a law (see the module documentation).
pub(crate) trait Breadth {
    fn go<L: ContactLaw>(ctx: Ctx<'_>, law: L, wall: Option<L>) -> Result<Built>;
}

/// Every shell, with its integrators ([`ShellModel::Integrators`]; feature `scene-all`).
#[allow(dead_code)] // (type-level only; unused without `scene-all`)
pub(crate) struct Full;
/// Every shell under Adams–Bashforth 3.
#[allow(dead_code)]
pub(crate) struct ShellsAb3;
/// The smooth drum under Adams–Bashforth 3 only.
#[allow(dead_code)] // (unused with `scene-all`)
pub(crate) struct SmoothAb3;
/// Not compiled (feature `scene-all` compiles it).
#[allow(dead_code)] // (unused with `scene-all`)
pub(crate) struct Refused;

impl Breadth for Full {
    fn go<L: ContactLaw>(ctx: Ctx<'_>, law: L, wall: Option<L>) -> Result<Built> {
        let name = ctx.scene.drum.shell.clone();
        registry::shell("drum.shell", &name, ShellStep::<L, PickShells> { ctx, law, wall, pick: PhantomData })
    }
}

impl Breadth for ShellsAb3 {
    fn go<L: ContactLaw>(ctx: Ctx<'_>, law: L, wall: Option<L>) -> Result<Built> {
        let name = ctx.scene.drum.shell.clone();
        registry::shell("drum.shell", &name, ShellStep::<L, PickAb3> { ctx, law, wall, pick: PhantomData })
    }
}

/// Rolling resistance with cohesion: not in the scene dispatch of any build.
pub(crate) struct CohesionRolling;

impl Breadth for CohesionRolling {
    fn go<L: ContactLaw>(ctx: Ctx<'_>, _: L, _: Option<L>) -> Result<Built> {
        let c = &ctx.scene.contact;
        Err(key_err(
            "contact.rolling",
            format!(
                "\"{}\" with contact.cohesion = \"{}\" is not compiled into the scene dispatch (of any build): \
                 in Rust, compose it with Contact::with_rolling and Contact::with_adhesion",
                c.rolling, c.cohesion
            ),
        ))
    }
}

/// Builds the scene's adhesion part.
struct CohesionPart<'a>(&'a Scene);

impl registry::CohesionVisitor for CohesionPart<'_> {
    type Out = Option<SceneAdhesion>;
    fn visit<C: registry::CohesionModel>(self) -> Result<Option<SceneAdhesion>> {
        Ok(C::part(self.0))
    }
}

impl Breadth for Refused {
    fn go<L: ContactLaw>(ctx: Ctx<'_>, _: L, _: Option<L>) -> Result<Built> {
        let s = ctx.scene;
        let c = &s.contact;
        let (key, value) =
            if c.rolling != "none" { ("contact.rolling", &c.rolling) } else { ("contact.normal", &c.normal) };
        Err(key_err(
            key,
            format!(
                "\"{value}\" with contact.normal = \"{}\" is not compiled into this build of drumdem: \
                 build it with the cargo feature `scene-all`, or in Rust with SimulationBuilder (see \"What is \
                 compiled\" in docs/scene-reference.md)",
                c.normal
            ),
        ))
    }
}

/// Why a combination is not compiled.
#[allow(dead_code)] // (unused with `scene-all`)
fn not_compiled(s: &Scene, key: &str, value: &str, allowed: &str) -> crate::error::Error {
    let law = if s.contact.rolling != "none" {
        format!("contact.normal = \"{}\", contact.rolling = \"{}\"", s.contact.normal, s.contact.rolling)
    } else {
        format!("contact.normal = \"{}\"", s.contact.normal)
    };
    key_err(
        key,
        format!(
            "\"{value}\" is not compiled into this build's scene dispatch with {law}: it takes {allowed}; the \
             cargo feature `scene-all` compiles it (see \"What is compiled\" in docs/scene-reference.md; \
             SimulationBuilder builds any combination in Rust)"
        ),
    )
}

impl Breadth for SmoothAb3 {
    fn go<L: ContactLaw>(ctx: Ctx<'_>, law: L, wall: Option<L>) -> Result<Built> {
        let s = ctx.scene;
        if s.drum.shell != "smooth" {
            registry::shell("drum.shell", &s.drum.shell, NameCheck)?;
            return Err(not_compiled(s, "drum.shell", &s.drum.shell, "\"smooth\""));
        }
        if s.run.integrator != AB3 {
            registry::integrator("run.integrator", &s.run.integrator, NameCheck)?;
            return Err(not_compiled(s, "run.integrator", &s.run.integrator, "\"adams-bashforth-3\""));
        }
        match s.drum.ends {
            EndsKind::Periodic => finish(ctx, law, wall, s.periodic_drum(), AdamsBashforth3::new()),
            EndsKind::Capped => finish(ctx, law, wall, s.capped_drum(), AdamsBashforth3::new()),
        }
    }
}

/// Only checks that a name is registered (instantiates nothing).
struct NameCheck;

impl ShellVisitor for NameCheck {
    type Out = ();
    fn visit<S: ShellModel>(self) -> Result<()> {
        Ok(())
    }
}

impl IntegratorVisitor for NameCheck {
    type Out = ();
    fn visit<I: Integrator + Clone + SceneIntegrator>(self) -> Result<()> {
        Ok(())
    }
}

impl NormalVisitor for NameCheck {
    type Out = ();
    fn visit<M: NormalModel>(self) -> Result<()> {
        Ok(())
    }
}

impl registry::CohesionVisitor for NameCheck {
    type Out = ();
    fn visit<C: registry::CohesionModel>(self) -> Result<()> {
        Ok(())
    }
}

impl RollingVisitor for NameCheck {
    type Out = ();
    fn visit<R: RollingModel>(self) -> Result<()> {
        Ok(())
    }
}

/// Checks every registry name of the scene (for [`Scene::validate`]).
pub(crate) fn check_names(s: &Scene) -> Result<()> {
    registry::normal("contact.normal", &s.contact.normal, NameCheck)?;
    if !registry::TANGENTIAL_MODELS.contains(&s.contact.tangential.as_str()) {
        return Err(registry::unknown("contact.tangential", &s.contact.tangential, registry::TANGENTIAL_MODELS));
    }
    registry::rolling("contact.rolling", &s.contact.rolling, NameCheck)?;
    registry::cohesion("contact.cohesion", &s.contact.cohesion, NameCheck)?;
    registry::shell("drum.shell", &s.drum.shell, NameCheck)?;
    registry::integrator("run.integrator", &s.run.integrator, NameCheck)
}

struct ShellStep<'a, L, P> {
    ctx: Ctx<'a>,
    law: L,
    wall: Option<L>,
    pick: PhantomData<P>,
}

/// Which integrators a [`ShellStep`] compiles for a shell.
pub(crate) trait Pick {
    type For<S: ShellModel>: IntegratorSet;
}

/// The shell's own ([`ShellModel::Integrators`]).
#[allow(dead_code)] // (type-level only)
pub(crate) struct PickShells;
/// Adams–Bashforth 3.
#[allow(dead_code)] // (type-level only)
pub(crate) struct PickAb3;

impl Pick for PickShells {
    type For<S: ShellModel> = S::Integrators;
}

impl Pick for PickAb3 {
    type For<S: ShellModel> = Ab3Only;
}

impl<L: ContactLaw, P: Pick> ShellVisitor for ShellStep<'_, L, P> {
    type Out = Built;
    fn visit<S: ShellModel>(self) -> Result<Built> {
        let s = self.ctx.scene;
        match s.drum.ends {
            EndsKind::Periodic => {
                let g = S::geometry(s, s.periodic_drum())?;
                <P::For<S> as IntegratorSet>::go(self.ctx, self.law, self.wall, g)
            }
            EndsKind::Capped => {
                let g = S::geometry(s, s.capped_drum())?;
                <P::For<S> as IntegratorSet>::go(self.ctx, self.law, self.wall, g)
            }
        }
    }
}

/// The integrators compiled for a shell.
pub(crate) trait IntegratorSet {
    fn go<L: ContactLaw, G: Geometry + Clone>(ctx: Ctx<'_>, law: L, wall: Option<L>, g: G) -> Result<Built>;
}

/// Every integrator of the registry.
#[allow(dead_code)] // (type-level only)
pub(crate) struct AllIntegrators;
/// Adams–Bashforth 3 only.
pub(crate) struct Ab3Only;

impl IntegratorSet for AllIntegrators {
    fn go<L: ContactLaw, G: Geometry + Clone>(ctx: Ctx<'_>, law: L, wall: Option<L>, g: G) -> Result<Built> {
        let name = ctx.scene.run.integrator.clone();
        registry::integrator("run.integrator", &name, IntegratorStep { ctx, law, wall, g })
    }
}

impl IntegratorSet for Ab3Only {
    fn go<L: ContactLaw, G: Geometry + Clone>(ctx: Ctx<'_>, law: L, wall: Option<L>, g: G) -> Result<Built> {
        let s = ctx.scene;
        if s.run.integrator != AB3 {
            registry::integrator("run.integrator", &s.run.integrator, NameCheck)?;
            return Err(key_err(
                "run.integrator",
                format!(
                    "\"{}\" is not compiled into this build's scene dispatch with drum.shell = \"{}\": it takes \
                     \"adams-bashforth-3\"; the cargo feature `scene-all` compiles the others for the smooth drum \
                     (see \"What is compiled\" in docs/scene-reference.md)",
                    s.run.integrator, s.drum.shell
                ),
            ));
        }
        finish(ctx, law, wall, g, AdamsBashforth3::new())
    }
}

struct IntegratorStep<'a, L, G> {
    ctx: Ctx<'a>,
    law: L,
    wall: Option<L>,
    g: G,
}

impl<L: ContactLaw, G: Geometry + Clone> IntegratorVisitor for IntegratorStep<'_, L, G> {
    type Out = Built;
    fn visit<I: Integrator + Clone + SceneIntegrator>(self) -> Result<Built> {
        finish(self.ctx, self.law, self.wall, self.g, I::make())
    }
}

/// The end of every dispatch: the builder of a `Simulation<L, G, I>`, built, with its
/// ParaView output attached.
fn finish<L: ContactLaw, G: Geometry + Clone, I: Integrator + Clone>(
    ctx: Ctx<'_>,
    law: L,
    wall: Option<L>,
    g: G,
    integrator: I,
) -> Result<Built> {
    let s = ctx.scene;
    let mut b = SimulationBuilder::new().geometry(g.clone()).law(law.clone()).integrator(integrator);
    if let Some(w) = wall {
        b = b.wall_law(w);
    }
    let mut sim = s.settings(b)?.build()?;
    let vtk = match ctx.vtk {
        Some(req) => {
            let mut out = VtkOutput::new(&req.dir)?.on_failure(req.on_failure);
            if req.surface {
                out = out.with_surface(g.clone());
            }
            if req.chains {
                // The forces the steps apply, walls and lifters included.
                sim.record_contacts(true);
                out = out.with_applied_contacts();
            }
            let shared = Shared::new(out);
            sim.attach(req.every, shared.observer())?;
            Some(shared)
        }
        None => None,
    };
    Ok(Built { sim: Box::new(sim), vtk })
}
