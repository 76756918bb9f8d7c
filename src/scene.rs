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
//! [run]
//! dt_s = 1e-5
//! gravity_m_s2 = 9.81        # along −y
//! skin_m = 3e-4
//! threads = 0                # 0 = all cores
//! ```
//! Every table and key is optional and defaults to Table 1 of the paper
//! (`examples/table1.toml` holds the whole file). Unknown keys and out-of-range values are
//! errors that name the key.

use serde::Deserialize;

use crate::contact::{CoulombCap, LinearSpringDashpot};
use crate::error::{Error, Result};
use crate::geometry::{Capped, Drum, Periodic, rpm};
use crate::math::vec3;
use crate::particles::{Fill, SizeDistribution};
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
pub struct Scene {
    /// `[drum]`.
    pub drum: DrumSpec,
    /// `[particles]`.
    pub particles: ParticleSpec,
    /// `[contact]`.
    pub contact: ContactSpec,
    /// `[run]`.
    pub run: RunSpec,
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

impl Scene {
    /// Parses and checks a scene from TOML text.
    pub fn from_toml(text: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let msg = e.message().to_string();
            let key = msg.split('`').nth(1).unwrap_or("?").to_string();
            key_err(&key, e.to_string().trim().to_string())
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads a scene file.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Scene> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(&text)
    }

    /// Range checks that name the key (the builder checks the rest again).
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
        in_range("particles.initial_speed_m_s", p.initial_speed_m_s, 0.0, f64::INFINITY, "[0, inf)")?;
        let c = &self.contact;
        positive("contact.kn_n_per_m", c.kn_n_per_m)?;
        positive("contact.kt_n_per_m", c.kt_n_per_m)?;
        in_range("contact.damping_ratio_normal", c.damping_ratio_normal, 0.0, 1.0, "[0, 1)")?;
        in_range("contact.damping_ratio_tangential", c.damping_ratio_tangential, 0.0, 1.0, "[0, 1)")?;
        in_range("contact.friction", c.friction, 0.0, f64::INFINITY, "[0, inf)")?;
        let r = &self.run;
        positive("run.dt_s", r.dt_s)?;
        if !r.gravity_m_s2.is_finite() {
            return Err(key_err("run.gravity_m_s2", format!("must be finite, got {}", r.gravity_m_s2)));
        }
        positive("run.skin_m", r.skin_m)?;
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
        }
    }

    fn base(&self) -> SimulationBuilder {
        let p = &self.particles;
        SimulationBuilder::new()
            .law(self.law())
            .density(p.density_kg_m3)
            .sizes(SizeDistribution { min_diameter: p.diameter_min_m, max_diameter: p.diameter_max_m })
            .fill(Fill { count: p.count, spacing: None, speed: p.initial_speed_m_s })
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
}
