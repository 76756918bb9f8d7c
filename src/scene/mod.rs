//! Scene files: a whole scene as TOML, with the unit in every key name, and one registry
//! from the names a file uses to the types that implement them.
//!
//! ```toml
//! [drum]
//! radius_m = 0.05
//! length_m = 0.152
//! speed_rpm = 10.0
//! ends = "periodic"          # or "capped"
//! shell = "smooth"           # or "lifters", with [drum.lifters] count, height_m, thickness_m,
//!                            # or "mesh", with [drum.mesh] file, scale, feature_angle_deg, attachment
//!
//! [particles]
//! count = 11220
//! diameter_min_m = 2.85e-3
//! diameter_max_m = 3.15e-3
//! density_kg_m3 = 2500.0
//! initial_speed_m_s = 0.05   # each velocity component uniform in ±this, mean removed
//! seed = 1
//! fill = "lattice"           # or "poured"
//!
//! [contact]
//! normal = "linear"          # or "hertz", from [[materials]]
//! tangential = "history"
//! rolling = "none"           # or "cdt", "epsd", "epsd2", "epsd3", with rolling_friction
//! kn_n_per_m = 1000.0
//! kt_n_per_m = 500.0
//! damping_ratio_normal = 0.22
//! damping_ratio_tangential = 0.2
//! friction = 0.7
//! coulomb_cap = "elastic"    # μ k_n δ_n (the paper); or "total-normal" for μ F_n
//!
//! [run]
//! dt_s = 1e-5
//! gravity_m_s2 = 9.81        # along −y
//! skin_m = 3e-4
//! threads = 0                # 0 = all cores
//! integrator = "adams-bashforth-3"
//!
//! # [[species]], [[materials]], [[pairs]], [[stages]], [output] (vtk, checkpoint,
//! # mixing, dispersion): see docs/scene-reference.md.
//! ```
//! Every table and key is optional and defaults to Table 1 of the paper
//! (`examples/table1.toml` holds the whole file; `docs/scene-reference.md` lists every key
//! with its unit, default and range; `examples/scenes/` holds the shipped scenes). Unknown
//! keys, unknown model names, malformed values, out-of-range values and keys that the chosen
//! models would not read are [`Error::SceneFile`] errors that name the full key path (for
//! example `drum.radius_m`), the file when there is one, the value and the allowed range; an
//! unknown model name lists the names the registry knows.
//!
//! Besides the obvious signs and finiteness, values that cannot describe a meaningful run
//! are refused:
//! * `particles.initial_speed_m_s` and the shell's rim speed (`drum.speed_rpm` × 2π/60 ×
//!   `drum.radius_m`) must not exceed [`MAX_STEP_FRACTION`] × `particles.diameter_min_m` /
//!   `run.dt_s` (28.5 m/s for Table 1): a faster particle would cross more than a tenth of
//!   the smallest diameter in one time step, and contacts could not be resolved;
//! * `particles.density_kg_m3` must lie in (0, [`MAX_DENSITY`]] kg/m³;
//! * `run.gravity_m_s2` must lie in [−[`MAX_GRAVITY`], [`MAX_GRAVITY`]] m/s².
//!
//! [`Scene::build`] gives the simulation (any law, shell, ends and integrator the
//! [registry](NORMAL_MODELS) names, as a `Box<dyn AnySimulation>`); [`SceneRun`] runs the
//! whole scene: its stages, its outputs, its checkpoint and a resume from it.
//!
//! ```
//! use drumdem::scene::{EndsKind, Scene};
//!
//! let scene = Scene::from_toml("[drum]\nends = \"capped\"\n[particles]\ncount = 500\n[run]\nthreads = 1\n")?;
//! assert_eq!(scene.drum.ends, EndsKind::Capped);
//! assert_eq!(scene.drum.radius_m, 0.05); // unset keys keep Table 1's values
//! let mut sim = scene.capped_builder()?.build()?; // or scene.build() for any scene
//! sim.run_steps(20)?;
//! // Errors name the key path and the allowed range.
//! let err = Scene::from_toml("[drum]\nradius_m = -1\n").unwrap_err().to_string();
//! assert!(err.contains("drum.radius_m"), "{err}");
//! // An unknown model lists the registry's names.
//! let err = Scene::from_toml("[contact]\nrolling = \"sticky\"\n").unwrap_err().to_string();
//! assert!(err.contains("contact.rolling") && err.contains("cdt, epsd, epsd2"), "{err}");
//! # Ok::<(), drumdem::Error>(())
//! ```

mod build;
mod cohesive;
mod law;
mod parse;
mod registry;
mod run;
mod spec;
#[cfg(test)]
mod tests;
mod validate;

pub use registry::{COHESION_MODELS, INTEGRATORS, NORMAL_MODELS, ROLLING_MODELS, SHELLS, TANGENTIAL_MODELS};
pub use run::{SceneProgress, SceneRun};
pub use spec::{
    CapKind, CheckpointSpec, ContactSpec, DispersionSpec, DrumSpec, EndsKind, FillKind, LifterSpec, MaterialSpec,
    MeshAttachmentKind, MeshSpec, MixingSpec, OnFailureKind, OutputSpec, PairSpec, ParticleSpec, RunSpec, Scene,
    SpeciesSpec, StageKind, StageSpec, TrackedKind, UpdateKind, VtkSpec,
};

use crate::contact::{CoulombCap, LinearSpringDashpot, TangentialUpdate};
use crate::error::readable;
use crate::error::{Error, Result};
use crate::geometry::{Capped, Drum, Periodic};
use crate::simulation::SimulationBuilder;

pub use crate::limits::{MAX_DENSITY, MAX_GRAVITY, MAX_STEP_FRACTION};
/// How long a scene without `[[stages]]` rotates, s.
pub const DEFAULT_SECONDS: f64 = 0.5;

/// The grain shapes a scene file names (`particles.shape`, `species[k].shape`), one table:
/// each a clump template of unit sphere radius, which the builder scales to each grain's
/// volume.
pub const SHAPES: &[(&str, &str)] = &[
    ("sphere", "a lone sphere (the default)"),
    ("dimer", "two equal spheres, centres one radius apart"),
    ("trimer", "three equal spheres in a line, neighbours one radius apart"),
    ("tetrahedron", "four equal spheres at the corners of a regular tetrahedron of edge one radius"),
    ("rock", "the irregular 5-sphere template (ClumpTemplate::rock)"),
];

/// The clump template of a scene's `shape` or `shape_file` keys under `at` (`None`: spheres).
pub(crate) fn shape_template(
    at: &str,
    shape: &Option<String>,
    file: &Option<String>,
) -> Result<Option<crate::particles::clump::ClumpTemplate>> {
    use crate::particles::clump::ClumpTemplate;
    let template = match (shape.as_deref(), file) {
        (Some(_), Some(_)) => {
            return Err(key_err(&format!("{at}.shape_file"), format!("is given with {at}.shape: give one of them")));
        }
        (None, None) | (Some("sphere"), None) => return Ok(None),
        (None, Some(f)) => ClumpTemplate::read(std::path::Path::new(f))
            .map_err(|e| key_err(&format!("{at}.shape_file"), e.to_string()))?,
        (Some(name), None) => match name {
            "dimer" => ClumpTemplate::dimer(1.0, 1.0)?,
            "trimer" => ClumpTemplate::trimer(1.0, 1.0)?,
            "tetrahedron" => ClumpTemplate::tetrahedron(1.0, 1.0)?,
            "rock" => ClumpTemplate::rock(1.0)?,
            other => {
                let names: Vec<&str> = SHAPES.iter().map(|(n, _)| *n).collect();
                return Err(key_err(
                    &format!("{at}.shape"),
                    format!("unknown shape \"{other}\": expected one of {}", names.join(", ")),
                ));
            }
        },
    };
    Ok(Some(template))
}

fn key_err(key: &str, reason: String) -> Error {
    Error::SceneFile { file: None, key: key.to_string(), reason }
}

fn positive(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(key_err(key, format!("must be a finite number > 0, got {v}"))) }
}

fn in_range(key: &str, v: f64, lo: f64, hi: f64, range: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v < hi { Ok(()) } else { Err(key_err(key, format!("must lie in {range}, got {v}"))) }
}

fn at_most(key: &str, v: f64, lo: f64, hi: f64, unit: &str, why: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        let (lo, hi, v) = (readable(lo), readable(hi), readable(v));
        Err(key_err(key, format!("must lie in [{lo}, {hi}] {unit} ({why}), got {v}")))
    }
}

impl Scene {
    /// The tangential update: `contact.tangential_update`, else the midpoint one under
    /// Adams–Bashforth 3 and the explicit one under the other integrators.
    pub fn tangential_update(&self) -> TangentialUpdate {
        match self.contact.tangential_update {
            Some(UpdateKind::Midpoint) => TangentialUpdate::Midpoint,
            Some(UpdateKind::Explicit) => TangentialUpdate::Explicit,
            None if self.run.integrator == "adams-bashforth-3" => TangentialUpdate::Midpoint,
            None => TangentialUpdate::Explicit,
        }
    }

    /// The linear law of `[contact]` (what `contact.normal = "linear"` gives every pair
    /// without a `[[pairs]]` entry).
    pub fn law(&self) -> LinearSpringDashpot {
        let c = &self.contact;
        LinearSpringDashpot {
            kn: c.kn_n_per_m,
            kt: c.kt_n_per_m,
            eta_n: c.damping_ratio_normal,
            eta_t: c.damping_ratio_tangential,
            mu: c.friction,
            cap: match c.coulomb_cap {
                CapKind::Elastic => CoulombCap::Elastic,
                CapKind::TotalNormal => CoulombCap::TotalNormal,
            },
            tangential: self.tangential_update(),
        }
    }

    /// The scene is the linear law without cohesion in a smooth drum under Adams–Bashforth 3,
    /// one law for every pair: what the typed builders give.
    fn check_typed(&self) -> Result<()> {
        for (key, value, wanted) in [
            ("contact.normal", &self.contact.normal, "linear"),
            ("contact.rolling", &self.contact.rolling, "none"),
            ("contact.cohesion", &self.contact.cohesion, "none"),
            ("drum.shell", &self.drum.shell, "smooth"),
            ("run.integrator", &self.run.integrator, "adams-bashforth-3"),
        ] {
            if value != wanted {
                return Err(key_err(
                    key,
                    format!(
                        "is \"{value}\": the typed builders give the \"{wanted}\" one; Scene::build gives any scene"
                    ),
                ));
            }
        }
        if !self.pairs.is_empty() {
            return Err(key_err(
                "pairs",
                "need a pair table: the typed builders give one law; Scene::build gives any scene".into(),
            ));
        }
        Ok(())
    }

    /// A builder for a periodic drum (fails if the file says `ends = "capped"`, or names
    /// another law, shell or integrator than Table 1's kinds: [`Self::build`] takes those).
    pub fn periodic_builder(&self) -> Result<SimulationBuilder<LinearSpringDashpot, Drum<Periodic>>> {
        if self.drum.ends != EndsKind::Periodic {
            return Err(key_err("drum.ends", "the scene is capped, not periodic".into()));
        }
        self.check_typed()?;
        Ok(self.settings(SimulationBuilder::new().law(self.law()))?.geometry(self.periodic_drum()))
    }

    /// A builder for a capped drum (fails if the file says `ends = "periodic"`, or names
    /// another law, shell or integrator than Table 1's kinds: [`Self::build`] takes those).
    pub fn capped_builder(&self) -> Result<SimulationBuilder<LinearSpringDashpot, Drum<Capped>>> {
        if self.drum.ends != EndsKind::Capped {
            return Err(key_err("drum.ends", "the scene is periodic, not capped".into()));
        }
        self.check_typed()?;
        Ok(self.settings(SimulationBuilder::new().law(self.law()))?.geometry(self.capped_drum()))
    }

    /// Builds the scene's simulation, whatever its law, shell, ends and integrator, as a
    /// trait object ([`crate::simulation::AnySimulation`]): the caller need not name the
    /// types. The engine inside is the monomorphised `Simulation<L, G, I>` that
    /// `SimulationBuilder` gives for the same parts, so the results are bitwise the same.
    /// No stages run and no outputs are attached: [`SceneRun`] does that.
    pub fn build(&self) -> Result<Box<dyn crate::simulation::AnySimulation>> {
        Ok(self.build_with(None)?.sim)
    }
}
