//! The tables of a scene file as Rust types: one struct per table, one field per key, the
//! unit in every key's name. Every key is optional; the defaults are Table 1 of the paper.
//! `docs/scene-reference.md` lists every key with its unit, default and range.

use serde::Deserialize;

use crate::contact::LinearSpringDashpot;

/// How the drum's ends are modelled in a scene file (`drum.ends`).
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
    /// The shell, a name of the registry ([`super::SHELLS`]): `"smooth"` (the default),
    /// `"lifters"` (then `[drum.lifters]`) or `"mesh"` (then `[drum.mesh]`).
    pub shell: String,
    /// `[drum.lifters]`: the lifters of `shell = "lifters"`.
    pub lifters: Option<LifterSpec>,
    /// `[drum.mesh]`: the triangle mesh of `shell = "mesh"`, in place of the exact cylinder.
    pub mesh: Option<MeshSpec>,
}

/// How a mesh wall moves (`drum.mesh.attachment`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum MeshAttachmentKind {
    /// Turning with the shell.
    #[default]
    Shell,
    /// Fixed in space.
    Fixed,
}

/// `[drum.mesh]`: a triangle mesh from an STL file as the drum's wall
/// ([`crate::geometry::Meshed`] over [`crate::geometry::DrumEnds`]): the ends stay the
/// drum's (periodic, or the flat end plates), the exact cylinder is left out.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct MeshSpec {
    /// The STL file (ASCII or binary), relative to the working directory (as `output.dir`).
    pub file: String,
    /// The factor from the file's units to metres (0.001 for millimetres), > 0.
    pub scale: f64,
    /// Triangles whose normals differ by less than this across an edge are one smooth patch
    /// (one tangential history slot per particle), degrees, in (0, 180].
    pub feature_angle_deg: f64,
    /// `"shell"` (turning with the drum) or `"fixed"`.
    pub attachment: MeshAttachmentKind,
}

impl Default for MeshSpec {
    fn default() -> Self {
        MeshSpec {
            file: String::new(),
            scale: 1.0,
            feature_angle_deg: crate::geometry::DEFAULT_FEATURE_ANGLE_DEGREES,
            attachment: MeshAttachmentKind::Shell,
        }
    }
}

impl Default for DrumSpec {
    fn default() -> Self {
        DrumSpec {
            radius_m: 0.05,
            length_m: 0.152,
            speed_rpm: 10.0,
            ends: EndsKind::Periodic,
            shell: "smooth".into(),
            lifters: None,
            mesh: None,
        }
    }
}

/// `[drum.lifters]`: straight bars along the whole drum, turning with the shell.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct LifterSpec {
    /// Number of lifters, evenly spaced, in [1, 1000].
    pub count: u16,
    /// Radial height, m, in (0, radius).
    pub height_m: f64,
    /// Thickness (tangential width), m, > 0.
    pub thickness_m: f64,
}

impl Default for LifterSpec {
    fn default() -> Self {
        LifterSpec { count: 6, height_m: 0.010, thickness_m: 0.005 }
    }
}

/// How the particles are placed at the start (`particles.fill`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum FillKind {
    /// The paper's lattice in the lower part of the drum.
    #[default]
    Lattice,
    /// Random loose packing (poured), left to settle.
    Poured,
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
    /// The fill.
    pub fill: FillKind,
    /// Lattice spacing, m (lattice fill only; default: the largest diameter plus a margin).
    pub spacing_m: Option<f64>,
    /// The particles' material (a `[[materials]]` name), for `contact.normal = "hertz"`
    /// without `[[species]]`.
    pub material: Option<String>,
    /// The grains' shape without `[[species]]`: `"sphere"` (the default), or a rigid clump
    /// of spheres, `"dimer"`, `"trimer"`, `"tetrahedron"`, `"rock"` (see
    /// `scene::SHAPES`), scaled to the volume of the drawn diameter.
    pub shape: Option<String>,
    /// A clump template file (one sphere per line, `x y z r` in m), instead of `shape`.
    pub shape_file: Option<String>,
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
            fill: FillKind::Lattice,
            spacing_m: None,
            material: None,
            shape: None,
            shape_file: None,
        }
    }
}

/// One `[[species]]` entry: a species of its own sizes and density, and its share of the
/// fill's volume. With species, `[particles]` gives only the count, speed, seed and fill.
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
    /// The species' material (a `[[materials]]` name), for `contact.normal = "hertz"`.
    pub material: Option<String>,
    /// The species' grain shape, as `particles.shape`.
    pub shape: Option<String>,
    /// A clump template file, as `particles.shape_file`.
    pub shape_file: Option<String>,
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
            material: None,
            shape: None,
            shape_file: None,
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

/// How the tangential spring advances (`contact.tangential_update`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum UpdateKind {
    /// The spring at the evaluation time (second order under Adams–Bashforth).
    Midpoint,
    /// LAMMPS' and LIGGGHTS' update (the one velocity Verlet and symplectic Euler take).
    Explicit,
}

/// `[contact]`: the law, named by its parts, and the linear law's parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct ContactSpec {
    /// Normal model, a name of the registry ([`super::NORMAL_MODELS`]).
    pub normal: String,
    /// Tangential model ([`super::TANGENTIAL_MODELS`]).
    pub tangential: String,
    /// Rolling resistance ([`super::ROLLING_MODELS`]).
    pub rolling: String,
    /// Normal stiffness, N/m (linear).
    pub kn_n_per_m: f64,
    /// Tangential stiffness, N/m (linear).
    pub kt_n_per_m: f64,
    /// Normal damping ratio, [0, 1) (linear).
    pub damping_ratio_normal: f64,
    /// Tangential damping ratio, [0, 1) (linear).
    pub damping_ratio_tangential: f64,
    /// Friction coefficient, ≥ 0 (linear).
    pub friction: f64,
    /// Coulomb cap (linear; Hertz–Mindlin caps at μ F_n).
    pub coulomb_cap: CapKind,
    /// How the tangential spring advances (default: midpoint with Adams–Bashforth 3,
    /// explicit with the other integrators).
    pub tangential_update: Option<UpdateKind>,
    /// Rolling friction coefficient μ_r, in [0, 1].
    pub rolling_friction: f64,
    /// Rolling damping ratio η_r, in [0, 1) (`epsd`, `epsd3`).
    pub rolling_damping_ratio: f64,
    /// The coefficient c of the `epsd3` spring k_r = c k_n μ_r² R*², > 0.
    pub rolling_stiffness_coefficient: f64,
    /// The walls' material (a `[[materials]]` name; Hertz–Mindlin; default: each species'
    /// own).
    pub wall_material: Option<String>,
    /// Cohesion, the law's adhesion part ([`super::COHESION_MODELS`]), for every pair and
    /// the walls alike.
    pub cohesion: String,
    /// `sjkr`: the cohesion energy density k_c, J/m³ (LIGGGHTS `cohesionEnergyDensity`), ≥ 0.
    pub cohesion_energy_density_j_m3: Option<f64>,
    /// `liquid-bridge`: the liquid volume of one bridge V, m³ (MercuryDPM
    /// `liquidBridgeVolume`), > 0.
    pub liquid_bridge_volume_m3: Option<f64>,
    /// `liquid-bridge`: the liquid's surface tension γ, N/m (MercuryDPM `surfaceTension`), ≥ 0.
    pub surface_tension_n_m: Option<f64>,
    /// `liquid-bridge`: the contact angle θ, rad (MercuryDPM `contactAngle`), in [0, π/2].
    pub contact_angle_rad: f64,
}

impl Default for ContactSpec {
    fn default() -> Self {
        let l = LinearSpringDashpot::table1();
        ContactSpec {
            normal: "linear".into(),
            tangential: "history".into(),
            rolling: "none".into(),
            kn_n_per_m: l.kn,
            kt_n_per_m: l.kt,
            damping_ratio_normal: l.eta_n,
            damping_ratio_tangential: l.eta_t,
            friction: l.mu,
            coulomb_cap: CapKind::Elastic,
            tangential_update: None,
            rolling_friction: 0.0,
            rolling_damping_ratio: 0.0,
            rolling_stiffness_coefficient: 2.25,
            wall_material: None,
            cohesion: "none".into(),
            cohesion_energy_density_j_m3: None,
            liquid_bridge_volume_m3: None,
            surface_tension_n_m: None,
            contact_angle_rad: 0.0,
        }
    }
}

/// One `[[materials]]` entry (Hertz–Mindlin), mixed per pair by LIGGGHTS' rules.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct MaterialSpec {
    /// Name, which species and `contact.wall_material` refer to.
    pub name: String,
    /// Young's modulus, Pa, > 0.
    pub youngs_modulus_pa: f64,
    /// Poisson ratio, in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Coefficient of restitution, in (0, 1].
    pub restitution: f64,
    /// Friction coefficient, ≥ 0.
    pub friction: f64,
}

/// One `[[pairs]]` entry: an explicit entry of the pair table, overriding the mixed or
/// default law for two species (or a species and `"wall"`).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct PairSpec {
    /// The two species names (or `"wall"` as the second).
    pub between: Vec<String>,
    /// Normal stiffness, N/m (linear).
    pub kn_n_per_m: Option<f64>,
    /// Tangential stiffness, N/m (linear).
    pub kt_n_per_m: Option<f64>,
    /// Normal damping ratio (linear).
    pub damping_ratio_normal: Option<f64>,
    /// Tangential damping ratio (linear).
    pub damping_ratio_tangential: Option<f64>,
    /// Friction coefficient.
    pub friction: Option<f64>,
    /// Coefficient of restitution (Hertz–Mindlin).
    pub restitution: Option<f64>,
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
    /// Integrator, a name of the registry ([`super::INTEGRATORS`]).
    pub integrator: String,
    /// Lift the time-step and rim-speed checks (studies only).
    pub allow_large_dt: bool,
    /// Steps per shortest collision the time-step check asks for (default 30).
    pub steps_per_collision: Option<u32>,
    /// Largest overlap, a fraction of the smaller radius (default 0.5).
    pub max_overlap_fraction: Option<f64>,
    /// Impact speed of the time-step check's collisions, m/s (default 1).
    pub impact_speed_m_s: Option<f64>,
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            dt_s: 1e-5,
            gravity_m_s2: 9.81,
            skin_m: 3e-4,
            threads: 0,
            integrator: "adams-bashforth-3".into(),
            allow_large_dt: false,
            steps_per_collision: None,
            max_overlap_fraction: None,
            impact_speed_m_s: None,
        }
    }
}

/// What a stage does (`stages[k].kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum StageKind {
    /// Turn the drum (at `speed_rpm`, default `drum.speed_rpm`) for `seconds`.
    #[default]
    Rotate,
    /// Stop the drum and run until the bed has settled, at most `seconds`.
    Settle,
}

/// One `[[stages]]` entry. With none, the scene is one rotation of [`super::DEFAULT_SECONDS`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct StageSpec {
    /// What the stage does.
    pub kind: StageKind,
    /// Duration (rotate) or longest settling time (settle), s.
    pub seconds: f64,
    /// The drum speed from the start of a rotate stage, rpm (default `drum.speed_rpm`).
    pub speed_rpm: Option<f64>,
    /// Settled below this kinetic energy per unit mass, J/kg (settle).
    pub energy_j_per_kg: f64,
}

impl Default for StageSpec {
    fn default() -> Self {
        StageSpec { kind: StageKind::Rotate, seconds: super::DEFAULT_SECONDS, speed_rpm: None, energy_j_per_kg: 1e-5 }
    }
}

/// `[output]`: where files go, and which.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct OutputSpec {
    /// The output directory (relative paths from the working directory).
    pub dir: String,
    /// `[output.vtk]`: ParaView frames.
    pub vtk: Option<VtkSpec>,
    /// `[output.checkpoint]`: a checkpoint, rewritten at an interval; the run resumes from it.
    pub checkpoint: Option<CheckpointSpec>,
    /// `[output.mixing]`: the mixing measures as CSV.
    pub mixing: Option<MixingSpec>,
    /// `[output.dispersion]`: the axial dispersion series as CSV.
    pub dispersion: Option<DispersionSpec>,
    /// What the frame and series writers (VTK, mixing) do when a file cannot be written:
    /// `"stop"` the run with the error (the default) or `"warn"` once and go on.
    pub on_failure: OnFailureKind,
}

/// `output.on_failure`: see [`crate::simulation::OutputFailure`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum OnFailureKind {
    /// Stop the run: the step after the failed write returns the error.
    #[default]
    Stop,
    /// Print the first failure to stderr and go on.
    Warn,
}

impl OnFailureKind {
    /// The library's policy for this key.
    pub fn policy(self) -> crate::simulation::OutputFailure {
        match self {
            OnFailureKind::Stop => crate::simulation::OutputFailure::Stop,
            OnFailureKind::Warn => crate::simulation::OutputFailure::Warn,
        }
    }
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            dir: "out/scene".into(),
            vtk: None,
            checkpoint: None,
            mixing: None,
            dispersion: None,
            on_failure: OnFailureKind::Stop,
        }
    }
}

/// `[output.vtk]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct VtkSpec {
    /// The frames' directory, relative to `output.dir` (or absolute).
    pub dir: String,
    /// Interval between frames, s.
    pub every_s: f64,
    /// Also the container's surface, turning with each frame.
    pub surface: bool,
    /// Also the contact network (force chains).
    pub force_chains: bool,
}

impl Default for VtkSpec {
    fn default() -> Self {
        VtkSpec { dir: "vtk".into(), every_s: 0.01, surface: true, force_chains: false }
    }
}

/// `[output.checkpoint]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct CheckpointSpec {
    /// Interval between checkpoints, s of simulated time (and one at the end).
    pub every_s: f64,
    /// File name in `output.dir`.
    pub file: String,
}

impl Default for CheckpointSpec {
    fn default() -> Self {
        CheckpointSpec { every_s: 1.0, file: "run.ckpt".into() }
    }
}

/// `[output.mixing]`: [`crate::mixing::MixingLog`] into `mixing.csv` and `axial_profile.csv`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct MixingSpec {
    /// Interval between rows, s.
    pub every_s: f64,
    /// The species whose Lacey index is taken (a species name; default the first).
    pub species: Option<String>,
    /// Lacey cells sized to hold about this many particles of the initial fill.
    pub cell_particles: usize,
    /// Cells with fewer particles are not counted (≥ 2).
    pub min_per_cell: usize,
    /// Slices of the axial profile.
    pub bins: usize,
}

impl Default for MixingSpec {
    fn default() -> Self {
        MixingSpec { every_s: 0.1, species: None, cell_particles: 60, min_per_cell: 20, bins: 10 }
    }
}

/// Which particles `[output.dispersion]` tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum TrackedKind {
    /// Every particle.
    #[default]
    All,
    /// Those whose axial position at the first sample lies in `pulse_m`.
    Pulse,
}

/// `[output.dispersion]`: [`crate::dispersion::AxialSampler`] into `dispersion.csv`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct DispersionSpec {
    /// Interval between samples, s.
    pub every_s: f64,
    /// Sampling starts at this simulated time, s (the warm-up before it).
    pub start_s: f64,
    /// Which particles.
    pub tracked: TrackedKind,
    /// The pulse's axial range [lo, hi], m (`tracked = "pulse"`).
    pub pulse_m: Option<[f64; 2]>,
    /// A new time origin every this many samples (≥ 1).
    pub origin_every: usize,
    /// At most this many origins (≥ 1).
    pub max_origins: usize,
}

impl Default for DispersionSpec {
    fn default() -> Self {
        DispersionSpec {
            every_s: 0.01,
            start_s: 0.0,
            tracked: TrackedKind::All,
            pulse_m: None,
            origin_every: 1000,
            max_origins: 10,
        }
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
    /// `[[materials]]`, for Hertz–Mindlin.
    pub materials: Vec<MaterialSpec>,
    /// `[[pairs]]`: explicit pair-table entries.
    pub pairs: Vec<PairSpec>,
    /// `[[stages]]`, in order; empty: one rotation of [`super::DEFAULT_SECONDS`].
    pub stages: Vec<StageSpec>,
    /// `[output]`.
    pub output: OutputSpec,
}
