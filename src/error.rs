//! Typed errors: what is wrong, the offending value, and the allowed range.
//!
//! One error type, [`Error`](enum@Error), covers the whole crate: building and running a simulation,
//! checkpoints, scene files, data files and every file written ([`Error::Io`] keeps the
//! operating system's [`std::io::ErrorKind`], see [`Error::io_kind`]). With the
//! [`From`] conversions a `main` returning [`Result`] can use `?` on this crate's calls and on
//! `std::io` calls alike:
//!
//! ```no_run
//! fn main() -> drumdem::Result<()> {
//!     let atoms = drumdem::io::read_lammps_data("bed.data")?;
//!     std::fs::create_dir_all("out")?; // a std::io::Error converts too
//!     drumdem::fs::write_atomic("out/count.txt", atoms.len().to_string().as_bytes())?;
//!     Ok(())
//! }
//! ```

use std::path::{Path, PathBuf};

use thiserror::Error;

/// Everything that can go wrong while building or running a simulation, or reading and
/// writing its files.
///
/// Build-time variants name the setting and its allowed range; run-time variants name the
/// particle (by stable id) and the step; file variants name the file. New variants may be
/// added in minor releases, so a `match` needs a wildcard arm.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// A setting is NaN or infinite.
    #[error("{name} must be finite, got {}", num(*value))]
    NotFinite {
        /// Name of the setting.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A setting that must be strictly positive is not.
    #[error("{name} must be > 0, got {}", num(*value))]
    NotPositive {
        /// Name of the setting.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A setting lies outside its allowed interval.
    #[error("{name} = {} is outside the allowed range {range}", num(*value))]
    OutOfRange {
        /// Name of the setting.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, written out (for example `[0, 1)`).
        range: &'static str,
    },
    /// A setting lies outside an allowed interval that depends on other settings (the
    /// interval is written out with their values).
    #[error("{name} = {} is outside the allowed range {range}", num(*value))]
    OutOfLimit {
        /// Name of the setting.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, with the values it depends on.
        range: String,
    },
    /// A value of one particle given to the builder is invalid (radius, mass, position,
    /// velocity, ...).
    #[error("particle {id}: {field} = {} is outside the allowed range {range}", num(*value))]
    InvalidParticle {
        /// Particle id (explicit particles are numbered 0, 1, … in the order added).
        id: u32,
        /// Which value (for a vector, the first component that is out of range).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        range: String,
    },
    /// A value of one species ([`crate::particles::Species`]) is invalid.
    #[error("species {species}: {field} = {} is outside the allowed range {range}", num(*value))]
    InvalidSpecies {
        /// The species, as `index "name"`.
        species: String,
        /// Which value.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        range: String,
    },
    /// A value of one species pair of a contact-law table ([`crate::contact::PairTable`]) or
    /// one material ([`crate::contact::Material`]) is invalid.
    #[error("{pair}: {field} = {} is outside the allowed range {range}", num(*value))]
    InvalidPair {
        /// The pair (`species 0 – species 1`, `species 2 – wall`) or material.
        pair: String,
        /// Which parameter.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        range: String,
    },
    /// An entry of a contact-law table ([`crate::contact::PairTable`]) is invalid: the pair,
    /// and what is wrong with its law.
    #[error("{pair}: {error}")]
    InPair {
        /// The pair (`species 0 – species 1`, `species 2 – the walls`).
        pair: String,
        /// What the law's own check found.
        error: Box<Error>,
    },
    /// A particle's species is not one the scene defines, or not one the contact law's
    /// table covers.
    #[error("particle {id}: species {species} is not {what} (species 0 to {last} are)")]
    UnknownSpecies {
        /// Particle id, or `u32::MAX` when the species is checked against a law's table.
        id: u32,
        /// The species.
        species: u16,
        /// What it is missing from: "defined in the builder" or "covered by the contact law's pair table".
        what: &'static str,
        /// The last species that is (`-1` when none is).
        last: i64,
    },
    /// Two particles given to the builder overlap by more than the overlap guard allows
    /// ([`crate::simulation::SimulationBuilder::max_overlap_fraction`] of the smaller radius).
    #[error(
        "particles {id} and {other} overlap by {overlap:.3e} m, more than {max_fraction} × the smaller \
         radius {radius:.3e} m: move them apart"
    )]
    InitialOverlap {
        /// Id of one particle.
        id: u32,
        /// Id of the other.
        other: u32,
        /// The overlap, m.
        overlap: f64,
        /// The smaller radius, m.
        radius: f64,
        /// The allowed fraction.
        max_fraction: f64,
    },
    /// `wall_law` was called before `law`, which sets both laws and would silently drop the
    /// wall law.
    #[error(
        "the builder's wall_law() was called before law(), which replaces both laws and drops the wall law: \
         call law() first, then wall_law()"
    )]
    WallLawDropped,
    /// The law's midpoint tangential-spring update with an integrator whose positions lead
    /// the springs by a whole increment (velocity Verlet, symplectic Euler): there the
    /// midpoint update lags the springs half a step behind the positions, a dashpot of
    /// −k_t dt/2 (19 % of a sticking contact's damping at η_t = 0.05), and the explicit
    /// update is the second-order one.
    #[error(
        "the contact law's midpoint tangential update would lag the springs half a step behind the positions \
         under {integrator} (a negative dashpot of k_t dt/2); with this integrator the explicit update is the \
         consistent one: use law.with_tangential(TangentialUpdate::Explicit) (or LinearSpringDashpot::table1_explicit())"
    )]
    TangentialUpdateMismatch {
        /// The integrator's name.
        integrator: &'static str,
    },
    /// The time step is larger than `t_col / 30` for the shortest collision (each kind of
    /// particle against its twin and against a wall; a rolling spring's half period where
    /// that is shorter).
    #[error(
        "time step dt = {dt:.2e} s exceeds t_col/{steps_per_collision} = {limit:.2e} s \
         (t_col = {t_col:.2e} s, the shortest collision of a particle with its twin or a wall, or a rolling spring's half period); lower dt or call allow_large_dt()"
    )]
    TimeStepTooLarge {
        /// The requested time step, s.
        dt: f64,
        /// The largest allowed time step, s.
        limit: f64,
        /// The shortest collision duration (particle–twin or particle–wall), or a rolling
        /// spring's half period where that is shorter, s.
        t_col: f64,
        /// Required number of steps per collision.
        steps_per_collision: u32,
    },
    /// The drum cannot hold a particle of the given size.
    #[error("drum {what} = {} m is not larger than the largest particle diameter {} m", num(*drum), num(*diameter))]
    DrumTooSmall {
        /// Which drum dimension (radius or length).
        what: &'static str,
        /// The drum dimension, m.
        drum: f64,
        /// The largest particle diameter, m.
        diameter: f64,
    },
    /// A periodic cell shorter than the neighbour-search cutoff would make a particle meet
    /// its own image.
    #[error(
        "periodic length {} m must be at least 2 × the search cutoff {} m (largest diameter + skin)",
        num(*length),
        num(*cutoff)
    )]
    PeriodTooShort {
        /// Periodic length, m.
        length: f64,
        /// Search cutoff, m.
        cutoff: f64,
    },
    /// A triangle mesh ([`crate::geometry::TriangleMesh`]) is refused: no triangles, a
    /// non-finite or degenerate triangle, a malformed STL file, or a mesh that does not fit
    /// the container.
    #[error("mesh {mesh}: {}{reason}", triangle.map(|t| format!("triangle {t}: ")).unwrap_or_default())]
    InvalidMesh {
        /// The mesh's name (its file, for a mesh read from STL).
        mesh: String,
        /// The triangle concerned (0-based, in file order), when one is.
        triangle: Option<usize>,
        /// What is wrong.
        reason: String,
    },
    /// A clump template ([`crate::particles::clump::ClumpTemplate`]) is refused: no spheres or
    /// too many, a non-finite offset, a radius that is not a finite number > 0, spheres that
    /// do not hold together as one body, a malformed line of a template file.
    #[error("clump template `{template}`: {reason}")]
    InvalidClump {
        /// The template's name (its file, for a template read from one).
        template: String,
        /// What is wrong (with the sphere or the line concerned).
        reason: String,
    },
    /// The requested fill does not fit.
    #[error("cannot place {requested} particles: only {available} lattice sites fit {reason}")]
    FillImpossible {
        /// Particles asked for.
        requested: usize,
        /// Sites that fit.
        available: usize,
        /// Why (which region or spacing).
        reason: String,
    },
    /// The centre of a particle given explicitly lies outside the geometry. (A sphere whose
    /// centre is inside but which cuts a wall is accepted; if it cuts deeper than the
    /// overlap guard allows, the first step reports [`Error::ExcessiveOverlap`].)
    #[error("particle {id} at ({}, {}, {}) m lies outside the geometry", num(*x), num(*y), num(*z))]
    ParticleOutside {
        /// Particle id.
        id: u32,
        /// Position x, m.
        x: f64,
        /// Position y, m.
        y: f64,
        /// Position z, m.
        z: f64,
    },
    /// The builder has no particles to simulate.
    #[error("the scene has no particles: call fill() or add_particle()")]
    NoParticles,
    /// The rayon thread pool could not be built.
    #[error("cannot build a thread pool of {threads} threads: {reason}")]
    ThreadPool {
        /// Requested thread count.
        threads: usize,
        /// rayon's message.
        reason: String,
    },
    /// The GPU backend (feature `gpu`) cannot run: no adapter, no f64 in its shaders, or a
    /// failed device operation.
    #[error("GPU backend on {adapter}: {reason}")]
    Gpu {
        /// The adapter (name, device type, driver), or "none".
        adapter: String,
        /// What failed.
        reason: String,
    },
    /// The `mpi` domain could not start or go on (its settings, or a step that failed on
    /// another rank).
    #[error("MPI domain: {message}")]
    Distributed {
        /// What happened.
        message: String,
    },
    /// A particle's state became NaN or infinite during the run.
    #[error("particle {id} has a non-finite {what} at step {step}")]
    NonFiniteState {
        /// Stable particle id.
        id: u32,
        /// Which quantity (position, velocity, angular velocity).
        what: &'static str,
        /// Step at which it was detected.
        step: u64,
    },
    /// A counter of the state (the neighbour list's build count) would pass its limit: a
    /// checked increment that refused to wrap.
    #[error("{name} = {value} cannot advance: at most {limit}")]
    CounterLimit {
        /// Which counter.
        name: &'static str,
        /// Its value.
        value: u64,
        /// Its largest allowed value.
        limit: u64,
    },
    /// A scene would need more memory than the machine has available or the builder's
    /// [`crate::SimulationBuilder::memory_limit`] allows, by an estimate made before
    /// anything large is allocated.
    #[error(
        "a scene of {particles} particles needs about {} GB of memory ({parts}), more than the {} GB that \
         {source_of_limit} allows; use fewer or larger particles, or free memory",
        gb(*estimate),
        gb(*limit)
    )]
    OutOfMemory {
        /// Particles in the scene.
        particles: usize,
        /// The estimate, bytes.
        estimate: f64,
        /// The limit, bytes.
        limit: f64,
        /// Where the limit comes from (`MemAvailable` in `/proc/meminfo`, a cgroup's limit,
        /// or the builder's setting).
        source_of_limit: &'static str,
        /// The estimate's parts, each in GB.
        parts: String,
    },
    /// A scene file has an unknown key, a malformed value or a value out of range.
    #[error("{}`{key}`: {reason}", file_prefix(file.as_deref()))]
    SceneFile {
        /// The file, when the scene was read from one ([`crate::scene::Scene::from_file`]).
        file: Option<PathBuf>,
        /// The full key path (`table.key`, for example `drum.radius_m`); for a syntax error
        /// that cannot be tied to a key, `line N`.
        key: String,
        /// What is wrong, with the value given and the allowed range where there is one.
        reason: String,
    },
    /// A file could not be read or written (the folder is missing, the disk is full, ...).
    /// The operating system's error is the [`std::error::Error::source`], and its kind is
    /// [`Error::io_kind`].
    #[error("{}{source}", file_prefix(Some(path)))]
    Io {
        /// The file (empty when the error came from a bare [`std::io::Error`] through
        /// [`From`]).
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A data file ([`crate::io::read_lammps_data`]) is not in the expected format: not
    /// UTF-8, a malformed or missing field, or a value out of range.
    #[error("{}{}{message}", file_prefix(Some(path)), line_prefix(*line))]
    DataFile {
        /// The file (`<text>` for [`crate::io::parse_lammps_data`]).
        path: PathBuf,
        /// 1-based line number, or 0 when the error concerns the whole file.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint could not be written, read or restored.
    #[error("checkpoint refused: {reason}")]
    Checkpoint {
        /// What was wrong.
        reason: String,
    },
    /// A value read from a checkpoint is invalid (a restore changes nothing then).
    #[error(
        "checkpoint refused: {}{field} = {} is outside the allowed range {range}",
        particle_prefix(*id),
        num(*value)
    )]
    CheckpointValue {
        /// The particle's id, for a per-particle value; `None` for the clock (step, time,
        /// shell angle).
        id: Option<u32>,
        /// Which value (for a vector, the first component that is out of range).
        field: &'static str,
        /// The value read.
        value: f64,
        /// The allowed range.
        range: String,
    },
    /// A checkpoint was written for another scene: a plain restore needs the same settings
    /// ([`crate::simulation::Simulation::restore_state_from`] continues a checkpoint under
    /// changed ones).
    #[error(
        "checkpoint refused: written for another scene:\n  {}{}",
        differences.join("\n  "),
        if *carries_over { "\n(restore_state_from continues a checkpoint's state under these changed settings)" } else { "" }
    )]
    CheckpointMismatch {
        /// The setting that differs (`geometry`, `law`, `wall law`, `integrator`, `dt`,
        /// `gravity`, `skin`, `max overlap`, `particle count`, or `scene` when the stored
        /// description cannot be split into fields).
        field: &'static str,
        /// Its value in the checkpoint, as written there.
        checkpoint: String,
        /// Its value in this simulation.
        current: String,
        /// Whether [`crate::simulation::Simulation::restore_state_from`] could take the
        /// checkpoint's state despite these differences.
        carries_over: bool,
        /// Each differing setting on a line of its own, with both values
        /// (`geometry omega: 1.0472 in the checkpoint, 0 here`).
        differences: Vec<String>,
    },
    /// An overlap exceeded the allowed fraction of the smaller radius.
    #[error(
        "overlap {overlap:e} m between particle {id} and {other} at step {step} exceeds \
         {max_fraction} × radius {radius:e} m (time step too large or impact too hard)"
    )]
    ExcessiveOverlap {
        /// Stable particle id.
        id: u32,
        /// The other body: a particle id, or `"shell"` / `"end plate"`.
        other: String,
        /// The overlap, m.
        overlap: f64,
        /// The radius it is compared with, m.
        radius: f64,
        /// The allowed fraction.
        max_fraction: f64,
        /// Step at which it was detected.
        step: u64,
    },
}

fn file_prefix(path: Option<&Path>) -> String {
    match path {
        Some(p) if !p.as_os_str().is_empty() => format!("{}: ", p.display()),
        _ => String::new(),
    }
}

/// A value as the messages print it: plain decimals in the usual range, exponent form for a
/// huge or tiny one (`{}` writes 1e300 as 301 digits).
/// A number for a message: as given when it is short (a value the user typed, `1.0000001`,
/// keeps every digit), rounded to 6 significant digits when it carries more than 12 (a
/// computed value, `104719.75511965976` reads `104720`); exponent form beyond [1e-6, 1e9).
pub(crate) fn readable(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let digits = format!("{:e}", v).split('e').next().map_or(0, |m| m.chars().filter(char::is_ascii_digit).count());
    let shown: f64 = if digits > 12 { format!("{v:.5e}").parse().unwrap_or(v) } else { v };
    let a = shown.abs();
    if shown != 0.0 && !(1e-6..1e9).contains(&a) { format!("{shown:e}") } else { format!("{shown}") }
}

fn num(v: f64) -> String {
    readable(v)
}

/// Bytes as GB (10⁹ bytes), 4 significant digits after the point.
fn gb(bytes: f64) -> String {
    format!("{:.4}", bytes / 1e9)
}

fn particle_prefix(id: Option<u32>) -> String {
    id.map_or_else(String::new, |id| format!("particle {id}: "))
}

fn line_prefix(line: usize) -> String {
    if line > 0 { format!("line {line}: ") } else { String::new() }
}

/// Checkpoint errors live in the same enum (see [`crate::checkpoint`]).
impl Error {
    /// Shorthand for [`Error::Checkpoint`].
    pub fn checkpoint(reason: impl Into<String>) -> Self {
        Error::Checkpoint { reason: reason.into() }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    /// The kind of the operating system's error for [`Error::Io`] (for example
    /// [`std::io::ErrorKind::NotFound`] for a missing folder, `StorageFull` for a full disk);
    /// `None` for every other variant.
    pub fn io_kind(&self) -> Option<std::io::ErrorKind> {
        match self {
            Error::Io { source, .. } => Some(source.kind()),
            _ => None,
        }
    }

    /// The file the error concerns, for [`Error::Io`], [`Error::DataFile`] and
    /// [`Error::SceneFile`] read from a file.
    pub fn path(&self) -> Option<&Path> {
        match self {
            Error::Io { path, .. } | Error::DataFile { path, .. } => Some(path),
            Error::SceneFile { file, .. } => file.as_deref(),
            _ => None,
        }
    }
}

/// A bare [`std::io::Error`] (no file known) becomes [`Error::Io`] with an empty path, so
/// `?` works on `std::io` calls in a function returning [`Result`].
impl From<std::io::Error> for Error {
    fn from(source: std::io::Error) -> Self {
        Error::Io { path: PathBuf::new(), source }
    }
}

/// Result alias for this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64> {
    if !value.is_finite() {
        return Err(Error::NotFinite { name, value });
    }
    if value <= 0.0 {
        return Err(Error::NotPositive { name, value });
    }
    Ok(value)
}

/// Checks that `value` is finite.
pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<f64> {
    if !value.is_finite() {
        return Err(Error::NotFinite { name, value });
    }
    Ok(value)
}
