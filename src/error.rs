//! Typed errors: what is wrong, the offending value, and the allowed range.

use thiserror::Error;

/// Everything that can go wrong while building or running a simulation.
///
/// Build-time variants name the setting and its allowed range; run-time variants name the
/// particle (by stable id) and the step.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A setting is NaN or infinite.
    #[error("{name} must be finite, got {value}")]
    NotFinite {
        /// Name of the setting.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A setting that must be strictly positive is not.
    #[error("{name} must be > 0, got {value}")]
    NotPositive {
        /// Name of the setting.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A setting lies outside its allowed interval.
    #[error("{name} = {value} is outside the allowed range {range}")]
    OutOfRange {
        /// Name of the setting.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, written out (for example `[0, 1)`).
        range: &'static str,
    },
    /// The time step is larger than `t_col / 30` for the stiffest pair.
    #[error(
        "time step dt = {dt:e} s exceeds t_col/{steps_per_collision} = {limit:e} s \
         (t_col = {t_col:e} s for the stiffest pair); lower dt or call allow_large_dt()"
    )]
    TimeStepTooLarge {
        /// The requested time step, s.
        dt: f64,
        /// The largest allowed time step, s.
        limit: f64,
        /// Collision duration of the stiffest pair, s.
        t_col: f64,
        /// Required number of steps per collision.
        steps_per_collision: u32,
    },
    /// The drum cannot hold a particle of the given size.
    #[error("drum {what} = {drum} m is not larger than the largest particle diameter {diameter} m")]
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
        "periodic length {length} m must be at least 2 × the search cutoff {cutoff} m \
         (largest diameter + skin)"
    )]
    PeriodTooShort {
        /// Periodic length, m.
        length: f64,
        /// Search cutoff, m.
        cutoff: f64,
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
    #[error("particle {id} at ({x}, {y}, {z}) m lies outside the geometry")]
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
    /// A scene file has an unknown key or a value out of range.
    #[error("scene file: `{key}`: {reason}")]
    SceneFile {
        /// The key (`table.key`), or what could be identified of it.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// A checkpoint could not be written, read or restored.
    #[error("checkpoint refused: {reason}")]
    Checkpoint {
        /// What was wrong.
        reason: String,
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

/// Checkpoint errors live in the same enum (see [`crate::checkpoint`]).
impl Error {
    /// Shorthand for [`Error::Checkpoint`].
    pub fn checkpoint(reason: impl Into<String>) -> Self {
        Error::Checkpoint { reason: reason.into() }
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
