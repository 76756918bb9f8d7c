//! Scene files: a whole scene as TOML, with the unit in every key name.
//!
//! ```toml
//! [drum]
//! radius_m = 0.05
//! length_m = 0.152
//! speed_rpm = 10.0
//! ends = "periodic"          # or "capped"
//!
//! [particles]
//! count = 11220
//! diameter_min_m = 2.85e-3
//! diameter_max_m = 3.15e-3
//! density_kg_m3 = 2500.0
//! initial_speed_m_s = 0.05   # each velocity component uniform in ±this, mean removed
//! seed = 1
//!
//! [contact]
//! kn_n_per_m = 1000.0
//! kt_n_per_m = 500.0
//! damping_ratio_normal = 0.22
//! damping_ratio_tangential = 0.2
//! friction = 0.7
//! coulomb_cap = "elastic"    # μ k_n δ_n (the paper); or "total-normal" for μ F_n
//!
//! # [[species]]             # optional, any number: then [particles] gives only count,
//! # name = "small"          # initial_speed_m_s and seed, and each species its own sizes,
//! # diameter_min_m = 2e-3   # density and share of the fill's volume
//! # diameter_max_m = 2e-3
//! # density_kg_m3 = 2500.0
//! # volume_fraction = 0.5
//!
//! [run]
//! dt_s = 1e-5
//! gravity_m_s2 = 9.81        # along −y
//! skin_m = 3e-4
//! threads = 0                # 0 = all cores
//! ```
//! Every table and key is optional and defaults to Table 1 of the paper
//! (`examples/table1.toml` holds the whole file). Unknown keys, malformed values and
//! out-of-range values are [`Error::SceneFile`] errors that name the full key path (for
//! example `drum.radius_m`), the file when there is one, the value and the allowed range.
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
//! ```
//! use drumdem::scene::{EndsKind, Scene};
//!
//! let scene = Scene::from_toml("[drum]\nends = \"capped\"\n[particles]\ncount = 500\n[run]\nthreads = 1\n")?;
//! assert_eq!(scene.drum.ends, EndsKind::Capped);
//! assert_eq!(scene.drum.radius_m, 0.05); // unset keys keep Table 1's values
//! let mut sim = scene.capped_builder()?.build()?; // or scene.build() for either ends
//! sim.run_steps(20)?;
//! // Errors name the key path and the allowed range.
//! let err = Scene::from_toml("[drum]\nradius_m = -1\n").unwrap_err().to_string();
//! assert!(err.contains("drum.radius_m"), "{err}");
//! # Ok::<(), drumdem::Error>(())
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::contact::{CoulombCap, LinearSpringDashpot};
use crate::error::{Error, Result};
use crate::geometry::{Capped, Drum, Periodic, rpm};
use crate::math::vec3;
use crate::particles::{Fill, SizeDistribution, Species};
use crate::simulation::SimulationBuilder;

/// How the drum's ends are modelled in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EndsKind {
    /// Periodic ends.
    #[default]
    Periodic,
    /// Flat frictionless end plates.
    Capped,
}

/// `[drum]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct DrumSpec {
    /// Shell radius, m.
    pub radius_m: f64,
    /// Length or periodic cell, m.
    pub length_m: f64,
    /// Rotation speed, revolutions per minute (counter-clockwise seen from +z).
    pub speed_rpm: f64,
    /// Ends.
    pub ends: EndsKind,
}

impl Default for DrumSpec {
    fn default() -> Self {
        DrumSpec { radius_m: 0.05, length_m: 0.152, speed_rpm: 10.0, ends: EndsKind::Periodic }
    }
}

/// `[particles]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct ParticleSpec {
    /// Number of particles.
    pub count: usize,
    /// Smallest diameter, m.
    pub diameter_min_m: f64,
    /// Largest diameter, m.
    pub diameter_max_m: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// Initial random speed per velocity component, m/s.
    pub initial_speed_m_s: f64,
    /// Seed of the initial state.
    pub seed: u64,
}

impl Default for ParticleSpec {
    fn default() -> Self {
        ParticleSpec {
            count: 11_220,
            diameter_min_m: 2.85e-3,
            diameter_max_m: 3.15e-3,
            density_kg_m3: 2500.0,
            initial_speed_m_s: 0.05,
            seed: 1,
        }
    }
}

/// One `[[species]]` entry: a species of its own sizes and density, and its share of the
/// fill's volume. With species, `[particles]` gives only the count, speed and seed.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct SpeciesSpec {
    /// Name.
    pub name: String,
    /// Smallest diameter, m.
    pub diameter_min_m: f64,
    /// Largest diameter, m.
    pub diameter_max_m: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// Share of the fill's particle volume (weights, normalised over the species).
    pub volume_fraction: f64,
}

impl Default for SpeciesSpec {
    fn default() -> Self {
        let p = ParticleSpec::default();
        SpeciesSpec {
            name: String::new(),
            diameter_min_m: p.diameter_min_m,
            diameter_max_m: p.diameter_max_m,
            density_kg_m3: p.density_kg_m3,
            volume_fraction: 1.0,
        }
    }
}

/// Which Coulomb cap, in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CapKind {
    /// μ k_n δ_n.
    #[default]
    Elastic,
    /// μ F_n.
    TotalNormal,
}

/// `[contact]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct ContactSpec {
    /// Normal stiffness, N/m.
    pub kn_n_per_m: f64,
    /// Tangential stiffness, N/m.
    pub kt_n_per_m: f64,
    /// Normal damping ratio, [0, 1).
    pub damping_ratio_normal: f64,
    /// Tangential damping ratio, [0, 1).
    pub damping_ratio_tangential: f64,
    /// Friction coefficient, ≥ 0.
    pub friction: f64,
    /// Coulomb cap.
    pub coulomb_cap: CapKind,
}

impl Default for ContactSpec {
    fn default() -> Self {
        let l = LinearSpringDashpot::table1();
        ContactSpec {
            kn_n_per_m: l.kn,
            kt_n_per_m: l.kt,
            damping_ratio_normal: l.eta_n,
            damping_ratio_tangential: l.eta_t,
            friction: l.mu,
            coulomb_cap: CapKind::Elastic,
        }
    }
}

/// `[run]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct RunSpec {
    /// Time step, s.
    pub dt_s: f64,
    /// Gravity along −y, m/s².
    pub gravity_m_s2: f64,
    /// Verlet skin, m.
    pub skin_m: f64,
    /// Threads (0 = all).
    pub threads: usize,
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec { dt_s: 1e-5, gravity_m_s2: 9.81, skin_m: 3e-4, threads: 0 }
    }
}

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct Scene {
    /// `[drum]`.
    pub drum: DrumSpec,
    /// `[particles]`.
    pub particles: ParticleSpec,
    /// `[contact]`.
    pub contact: ContactSpec,
    /// `[run]`.
    pub run: RunSpec,
    /// `[[species]]`, in order (species 0, 1, …); empty: one species from `[particles]`.
    pub species: Vec<SpeciesSpec>,
}

pub use crate::limits::{MAX_DENSITY, MAX_GRAVITY, MAX_STEP_FRACTION};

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
        Err(key_err(key, format!("must lie in [{lo}, {hi:.4e}] {unit} ({why}), got {v}")))
    }
}

/// The full key path of the TOML construct at byte `offset` of `text`: the last table
/// header before it, then the keys of the line (inline tables included) up to `offset`.
/// `line N` when no key can be identified.
fn key_path_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let offset = (0..=offset).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_no = text[..line_start].matches('\n').count() + 1;
    // A key path of bare-key characters, or nothing (then the caller falls back).
    let clean = |k: &str| -> String {
        let parts: Vec<&str> = k.split('.').map(|p| p.trim().trim_matches(|c| c == '"' || c == '\'')).collect();
        let bare = |p: &&str| !p.is_empty() && p.chars().all(|c| c.is_alphanumeric() || c == '_' || c == '-');
        if parts.iter().all(bare) { parts.join(".") } else { String::new() }
    };
    // The table: the last header at or before this line.
    let mut header = String::new();
    for l in text[..line_start].lines().chain(text[line_start..].lines().take(1)) {
        let t = l.trim_start();
        if t.starts_with('[') {
            let name = t.trim_start_matches('[');
            let name = name.split(']').next().unwrap_or(name).split('#').next().unwrap_or("");
            header = clean(name);
        }
    }
    let line = &text[line_start..];
    let line = &line[..line.find('\n').unwrap_or(line.len())];
    if line.trim_start().starts_with('[') {
        return if header.is_empty() { format!("line {line_no}") } else { header };
    }
    // Keys on this line up to the offset: `a = { b = 1, c = "x" }` at "x" gives a.c.
    let upto = &line[..(offset - line_start).min(line.len())];
    let (mut stack, mut current, mut token) = (Vec::<String>::new(), None::<String>, String::new());
    let mut quote = None;
    for c in upto.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) if current.is_none() => token.push(c),
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '=') if current.is_none() => current = Some(clean(&std::mem::take(&mut token))),
            (None, '{') => {
                stack.extend(current.take());
                token.clear();
            }
            (None, '}') => {
                stack.pop();
                current = None;
                token.clear();
            }
            (None, ',') => {
                current = None;
                token.clear();
            }
            (None, c) if current.is_none() => token.push(c),
            _ => {}
        }
    }
    // A span that starts at a key (an unknown field) has the key after the offset.
    if current.is_none() {
        let rest = &line[upto.len()..];
        let key = rest.split(['=', ',', '}']).next().unwrap_or("");
        token.push_str(key);
        let t = clean(&token);
        current = (!t.is_empty()).then_some(t);
    }
    let parts: Vec<String> = std::iter::once(header).chain(stack).chain(current).filter(|p| !p.is_empty()).collect();
    if parts.is_empty() { format!("line {line_no}") } else { parts.join(".") }
}

impl Scene {
    /// Parses and checks a scene from TOML text.
    pub fn from_toml(text: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let key = key_path_at(text, span.start);
            let line_start = text[..span.start.min(text.len())].rfind('\n').map_or(0, |i| i + 1);
            let line = text[..line_start].matches('\n').count() + 1;
            let column = text[line_start..span.start.min(text.len()).max(line_start)].chars().count() + 1;
            key_err(&key, format!("{} (line {line}, column {column})", e.message().trim()))
        })?;
        scene.validate()?;
        // With species, the one-species keys of [particles] would be silently unused.
        if !scene.species.is_empty()
            && let Ok(table) = text.parse::<toml::Table>()
            && let Some(p) = table.get("particles").and_then(|p| p.as_table())
        {
            for key in ["diameter_min_m", "diameter_max_m", "density_kg_m3"] {
                if p.contains_key(key) {
                    return Err(key_err(
                        &format!("particles.{key}"),
                        "is given with [[species]], where each species has its own: move it into the species".into(),
                    ));
                }
            }
        }
        Ok(scene)
    }

    /// Reads a scene file. An unreadable file is [`Error::Io`]; every other error is
    /// [`Error::SceneFile`] naming the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let with_file = |e: Error| match e {
            Error::SceneFile { key, reason, .. } => Error::SceneFile { file: Some(PathBuf::from(path)), key, reason },
            e => e,
        };
        let text = std::str::from_utf8(&bytes).map_err(|e| {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            with_file(key_err(
                &format!("line {line}"),
                format!("not UTF-8 text (invalid byte at offset {})", e.valid_up_to()),
            ))
        })?;
        Self::from_toml(text).map_err(with_file)
    }

    /// Range checks that name the key (the builder checks the rest again); see the
    /// [module documentation](self) for the limits.
    pub fn validate(&self) -> Result<()> {
        let d = &self.drum;
        positive("drum.radius_m", d.radius_m)?;
        positive("drum.length_m", d.length_m)?;
        if !d.speed_rpm.is_finite() {
            return Err(key_err("drum.speed_rpm", format!("must be finite, got {}", d.speed_rpm)));
        }
        let p = &self.particles;
        if p.count == 0 {
            return Err(key_err("particles.count", "must be at least 1".into()));
        }
        positive("particles.diameter_min_m", p.diameter_min_m)?;
        positive("particles.diameter_max_m", p.diameter_max_m)?;
        if p.diameter_max_m < p.diameter_min_m {
            return Err(key_err(
                "particles.diameter_max_m",
                format!("must be >= particles.diameter_min_m = {}, got {}", p.diameter_min_m, p.diameter_max_m),
            ));
        }
        positive("particles.density_kg_m3", p.density_kg_m3)?;
        at_most("particles.density_kg_m3", p.density_kg_m3, 0.0, MAX_DENSITY, "kg/m³", "denser than any material")?;
        let r = &self.run;
        positive("run.dt_s", r.dt_s)?;
        if self.species.is_empty() {
            let v_max = MAX_STEP_FRACTION * p.diameter_min_m / r.dt_s;
            let why = "at most 0.1 × particles.diameter_min_m per run.dt_s";
            at_most("particles.initial_speed_m_s", p.initial_speed_m_s, 0.0, v_max, "m/s", why)?;
            let rpm_max = v_max / (rpm(1.0) * d.radius_m);
            let why = "a rim speed of at most 0.1 × particles.diameter_min_m per run.dt_s";
            at_most("drum.speed_rpm", d.speed_rpm, -rpm_max, rpm_max, "rpm", why)?;
        }
        let c = &self.contact;
        positive("contact.kn_n_per_m", c.kn_n_per_m)?;
        positive("contact.kt_n_per_m", c.kt_n_per_m)?;
        in_range("contact.damping_ratio_normal", c.damping_ratio_normal, 0.0, 1.0, "[0, 1)")?;
        in_range("contact.damping_ratio_tangential", c.damping_ratio_tangential, 0.0, 1.0, "[0, 1)")?;
        in_range("contact.friction", c.friction, 0.0, f64::INFINITY, "[0, inf)")?;
        at_most("run.gravity_m_s2", r.gravity_m_s2, -MAX_GRAVITY, MAX_GRAVITY, "m/s²", "about 1000 g")?;
        positive("run.skin_m", r.skin_m)?;
        if self.species.len() >= 65_535 {
            return Err(key_err("species", format!("at most 65534 species, got {}", self.species.len())));
        }
        for (k, sp) in self.species.iter().enumerate() {
            let key = |f: &str| format!("species[{k}].{f}");
            positive(&key("diameter_min_m"), sp.diameter_min_m)?;
            positive(&key("diameter_max_m"), sp.diameter_max_m)?;
            if sp.diameter_max_m < sp.diameter_min_m {
                return Err(key_err(
                    &key("diameter_max_m"),
                    format!("must be >= {} = {}, got {}", key("diameter_min_m"), sp.diameter_min_m, sp.diameter_max_m),
                ));
            }
            positive(&key("density_kg_m3"), sp.density_kg_m3)?;
            at_most(&key("density_kg_m3"), sp.density_kg_m3, 0.0, MAX_DENSITY, "kg/m³", "denser than any material")?;
            in_range(&key("volume_fraction"), sp.volume_fraction, 0.0, f64::INFINITY, "[0, inf)")?;
        }
        if !self.species.is_empty() {
            // With species, the smallest of their diameters bounds the speeds (the
            // [particles] diameters are not used).
            let d_min = self.species.iter().map(|sp| sp.diameter_min_m).fold(f64::INFINITY, f64::min);
            let v_max = MAX_STEP_FRACTION * d_min / r.dt_s;
            let why = "at most 0.1 × the smallest diameter per run.dt_s";
            at_most("particles.initial_speed_m_s", p.initial_speed_m_s, 0.0, v_max, "m/s", why)?;
            let rpm_max = v_max / (rpm(1.0) * d.radius_m);
            let why = "a rim speed of at most 0.1 × the smallest species diameter per run.dt_s";
            at_most("drum.speed_rpm", d.speed_rpm, -rpm_max, rpm_max, "rpm", why)?;
        }
        if !self.species.is_empty() && self.species.iter().all(|s| s.volume_fraction == 0.0) {
            return Err(key_err("species", "at least one species needs a volume_fraction > 0".into()));
        }
        Ok(())
    }

    /// The contact law.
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
            tangential: Default::default(),
        }
    }

    fn base(&self) -> SimulationBuilder {
        let p = &self.particles;
        let mut b = SimulationBuilder::new().law(self.law());
        if self.species.is_empty() {
            b = b
                .density(p.density_kg_m3)
                .sizes(SizeDistribution { min_diameter: p.diameter_min_m, max_diameter: p.diameter_max_m });
        }
        for (k, sp) in self.species.iter().enumerate() {
            let name = if sp.name.is_empty() { format!("species {k}") } else { sp.name.clone() };
            let sizes = SizeDistribution { min_diameter: sp.diameter_min_m, max_diameter: sp.diameter_max_m };
            b = b.species(Species::new(name, sp.density_kg_m3, sizes).volume_fraction(sp.volume_fraction));
        }
        b.fill(Fill { speed: p.initial_speed_m_s, ..Fill::lattice(p.count) })
            .seed(p.seed)
            .dt(self.run.dt_s)
            .gravity(vec3(0.0, -self.run.gravity_m_s2, 0.0))
            .skin(self.run.skin_m)
            .threads(self.run.threads)
    }

    /// A builder for a periodic drum (fails if the file says `ends = "capped"`).
    pub fn periodic_builder(&self) -> Result<SimulationBuilder<LinearSpringDashpot, Drum<Periodic>>> {
        if self.drum.ends != EndsKind::Periodic {
            return Err(key_err("drum.ends", "the scene is capped, not periodic".into()));
        }
        let d = &self.drum;
        Ok(self.base().geometry(Drum::periodic(d.radius_m, d.length_m, rpm(d.speed_rpm))))
    }

    /// A builder for a capped drum (fails if the file says `ends = "periodic"`).
    pub fn capped_builder(&self) -> Result<SimulationBuilder<LinearSpringDashpot, Drum<Capped>>> {
        if self.drum.ends != EndsKind::Capped {
            return Err(key_err("drum.ends", "the scene is periodic, not capped".into()));
        }
        let d = &self.drum;
        Ok(self.base().geometry(Drum::capped(d.radius_m, d.length_m, rpm(d.speed_rpm))))
    }

    /// Builds the scene's simulation whatever its ends, as a trait object
    /// ([`crate::simulation::AnySimulation`]): the caller need not name the geometry type.
    /// The engine inside is the monomorphised one of [`Self::periodic_builder`] or
    /// [`Self::capped_builder`], so the results are bitwise the same.
    pub fn build(&self) -> Result<Box<dyn crate::simulation::AnySimulation>> {
        Ok(match self.drum.ends {
            EndsKind::Periodic => Box::new(self.periodic_builder()?.build()?),
            EndsKind::Capped => Box::new(self.capped_builder()?.build()?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table1() {
        let s = Scene::from_toml("").unwrap();
        assert_eq!(s, Scene::default());
        assert_eq!(s.law(), LinearSpringDashpot::table1());
    }

    #[test]
    fn bad_files_name_the_key() {
        let cases = [
            ("[drum]\nradus_m = 0.05\n", "radus_m"),
            ("[drum]\nradius_m = -0.05\n", "drum.radius_m"),
            ("[contact]\ndamping_ratio_normal = 1.5\n", "contact.damping_ratio_normal"),
            ("[particles]\ncount = 0\n", "particles.count"),
            ("[run]\ndt_s = 0\n", "run.dt_s"),
            ("[drum]\nends = \"open\"\n", "ends"),
            ("[colour]\nred = 1\n", "colour"),
        ];
        for (text, key) in cases {
            let err = Scene::from_toml(text).unwrap_err().to_string();
            assert!(err.contains(key), "{text:?}: {err}");
        }
    }

    /// The key of every malformed value is its full path, never a fragment of the message.
    #[test]
    fn malformed_values_name_the_full_key_path() {
        let cases = [
            ("[drum]\nradius_m = \"big\"\n", "drum.radius_m"),
            ("[drum]\nradius_m = 0.05\nlength_m = [1, 2]\n", "drum.length_m"),
            ("[drum]\nradus_m = 0.05\n", "drum.radus_m"),
            ("[particles]\ncount = -3\n", "particles.count"),
            ("[particles]\ncount = 1.5\n", "particles.count"),
            ("[run]\nthreads = \"all\"\n", "run.threads"),
            ("[ run ]\n\"dt_s\" = true\n", "run.dt_s"),
            ("drum = { radius_m = 0.05, length_m = \"x\" }\n", "drum.length_m"),
            ("drum.speed_rpm = \"fast\"\n", "drum.speed_rpm"),
            ("[drum]\nends = \"open\"\n", "drum.ends"),
            ("[colour]\nred = 1\n", "colour"),
            ("[drum]\nradius_m = \n", "drum.radius_m"),
        ];
        for (text, key) in cases {
            match Scene::from_toml(text).unwrap_err() {
                Error::SceneFile { key: k, reason, file: None } => assert_eq!(k, key, "{text:?}: {reason}"),
                e => panic!("{text:?}: {e:?}"),
            }
        }
    }

    #[test]
    fn absurd_values_are_refused_with_the_range() {
        for (text, key, range) in [
            ("[particles]\ninitial_speed_m_s = 1e15\n", "particles.initial_speed_m_s", "[0, 2.8500e1] m/s"),
            ("[particles]\ninitial_speed_m_s = 30\n", "particles.initial_speed_m_s", "[0, 2.8500e1] m/s"),
            ("[drum]\nspeed_rpm = 1e9\n", "drum.speed_rpm", "rpm"),
            ("[drum]\nspeed_rpm = -1e9\n", "drum.speed_rpm", "rpm"),
            ("[particles]\ndensity_kg_m3 = 1e300\n", "particles.density_kg_m3", "[0, 1.0000e6] kg/m³"),
            ("[run]\ngravity_m_s2 = 1e20\n", "run.gravity_m_s2", "[-10000, 1.0000e4] m/s²"),
        ] {
            match Scene::from_toml(text).unwrap_err() {
                Error::SceneFile { key: k, reason, .. } => {
                    assert_eq!(k, key, "{text:?}");
                    assert!(reason.contains(range), "{text:?}: {reason}");
                }
                e => panic!("{text:?}: {e:?}"),
            }
        }
        // Just inside the limits.
        Scene::from_toml("[particles]\ninitial_speed_m_s = 28\n[drum]\nspeed_rpm = -5000\n").unwrap();
    }

    #[test]
    fn file_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("drumdem-scene-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        std::fs::write(&path, "[drum]\nradius_m = -1\n").unwrap();
        let err = Scene::from_file(&path).unwrap_err();
        assert_eq!(err.path(), Some(path.as_path()));
        assert!(err.to_string().starts_with(&format!("{}: `drum.radius_m`", path.display())), "{err}");
        std::fs::write(&path, b"[drum]\nradius_m = 0.05 # \xff\n").unwrap();
        let err = Scene::from_file(&path).unwrap_err();
        assert!(matches!(&err, Error::SceneFile { key, .. } if key == "line 2"), "{err:?}");
        assert_eq!(err.path(), Some(path.as_path()));
        let err = Scene::from_file(dir.join("missing.toml")).unwrap_err();
        assert_eq!(err.io_kind(), Some(std::io::ErrorKind::NotFound));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn species_tables_build_a_mixture() {
        let text = "[drum]\nends = \"capped\"\nradius_m = 0.04\nlength_m = 0.04\n[particles]\ncount = 300\n\
                    [run]\nthreads = 1\ndt_s = 5e-6\n\
                    [[species]]\nname = \"small\"\ndiameter_min_m = 2e-3\ndiameter_max_m = 2e-3\nvolume_fraction = 0.5\n\
                    [[species]]\nname = \"large\"\ndiameter_min_m = 4e-3\ndiameter_max_m = 4e-3\n\
                    density_kg_m3 = 7800.0\nvolume_fraction = 0.5\n";
        let scene = Scene::from_toml(text).unwrap();
        assert_eq!(scene.species.len(), 2);
        let sim = scene.build().unwrap();
        let p = sim.particles();
        assert!(p.species().contains(&0) && p.species().contains(&1));
        let i = p.species().iter().position(|&s| s == 1).unwrap();
        let m = 7800.0 * 4.0 / 3.0 * std::f64::consts::PI * 2e-3f64.powi(3);
        assert!((p.masses()[i] / m - 1.0).abs() < 1e-14);
        // One-species keys beside species, and bad species values, name the key.
        let err = Scene::from_toml(&text.replace("[run]", "density_kg_m3 = 2000.0\n[run]")).unwrap_err().to_string();
        assert!(err.contains("particles.density_kg_m3") && err.contains("species"), "{err}");
        let err =
            Scene::from_toml(&text.replace("density_kg_m3 = 7800.0", "density_kg_m3 = -1.0")).unwrap_err().to_string();
        assert!(err.contains("species[1].density_kg_m3"), "{err}");
        let err =
            Scene::from_toml(&text.replace("diameter_max_m = 4e-3", "diameter_max_m = 1e-3")).unwrap_err().to_string();
        assert!(err.contains("species[1].diameter_max_m") && err.contains("0.004"), "{err}");
        // The rim speed is bounded by the species' smallest diameter, not by [particles]'
        // default 2.85 mm: 0.1 × 2 mm per 5 µs is 40 m/s, 9 549 rpm at R = 0.04 m.
        let fast = text.replace("radius_m = 0.04", "radius_m = 0.04\nspeed_rpm = 9000.0");
        assert!(Scene::from_toml(&fast).is_ok());
        let too_fast = text.replace("radius_m = 0.04", "radius_m = 0.04\nspeed_rpm = 10000.0");
        let err = Scene::from_toml(&too_fast).unwrap_err().to_string();
        assert!(err.contains("drum.speed_rpm") && err.contains("smallest species diameter"), "{err}");
        let err = Scene::from_toml(
            &text
                .replace("diameter_min_m = 2e-3\ndiameter_max_m = 2e-3", "diameter_min_m = 2e-4\ndiameter_max_m = 2e-3")
                .replace("radius_m = 0.04", "radius_m = 0.04\nspeed_rpm = 2000.0"),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("drum.speed_rpm"), "{err}");
    }
}
