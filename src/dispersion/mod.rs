//! Axial dispersion statistics: mean displacement, mean square displacement, the
//! drift-corrected variance and the dispersion coefficient D_ax (Third et al. 2010,
//! Eqs. 3–4).
//!
//! [`AxialSampler`] is an [`Observer`](crate::simulation::Observer) that records the unwrapped axial coordinate of a
//! tracked set of particles (all of them, or a pulse that starts in an axial band) and
//! accumulates, for each of several time origins, the mean ⟨Δz⟩ and mean square ⟨Δz²⟩ of
//! the displacement since that origin. From these:
//!
//! * ⟨Δz⟩(t), ⟨Δz²⟩(t) and the corrected variance ⟨Δz²⟩ − ⟨Δz⟩² (Eq. 4), per origin and
//!   averaged over origins ([`AxialSampler::series`]);
//! * D_ax as half the slope of a least-squares line through the origin-averaged curve over a
//!   stated window ([`fit_line`], [`AxialSampler::diffusion`]); the standard error comes from
//!   the spread of the per-origin slopes (samples within one origin are strongly correlated,
//!   so the regression's own error would be far too small). With a single origin the error
//!   is the regression's, and with origins whose windows overlap it is their spread, which
//!   is too small as well: both are marked as a lower bound;
//! * for a pulse between reflecting end plates, the confined-diffusion solution
//!   ([`confined_msd`], [`fit_confined`]), which the early-time linear fit cannot follow once
//!   the pulse feels the plates;
//! * the bed's mean axial velocity over a window ([`AxialSampler::mean_velocity`]);
//! * the drift ⟨Δz⟩(t) of a periodic bed read as a random walk: its increment variance over
//!   windows ([`drift_increments`]), a fast-plus-correlated walk fitted to it
//!   ([`fit_drift_walk`]: the bed's effective diffusion coefficient and its velocity
//!   autocorrelation time), and how often the drift changes sense ([`drift_sense`]).
//! * a run's own error from its consecutive windows ([`window_scatter`], and
//!   [`confined_fit_error`] for the confined fit): one run has one trajectory, and windows
//!   much longer than its correlation time are independent samples.
//!
//! ```
//! use drumdem::dispersion::{Sample, drift_increments, drift_sense, fit_drift_walk};
//! // A bed that drifts to and fro: 2 mm swings every 20 s, sampled every 0.01 s.
//! let s: Vec<Sample> = (0..=12_000)
//!     .map(|k| {
//!         let t = k as f64 * 0.01;
//!         Sample { t, mean: 2e-3 * (t * std::f64::consts::PI / 10.0).sin(), ..Default::default() }
//!     })
//!     .collect();
//! assert_eq!(drift_sense(&s, 1e-3).sign_changes, 11);
//! let v: Vec<_> = [0.1, 1.0, 10.0].iter().filter_map(|&w| drift_increments(&[&s], w)).collect();
//! assert_eq!(v[2].count, 12);
//! let walk = fit_drift_walk(&v).expect("three windows");
//! assert!(walk.d() > 0.0);
//! ```
//!
//! Results are plain data; [`write_csv`] writes a series as CSV.

mod drift;
mod fits;
mod sampler;

use std::io::Write;

pub use drift::{DriftIncrements, DriftSense, DriftWalk, drift_increments, drift_sense, fit_drift_walk};
pub use fits::{
    CONFINED_TERMS, FitError, LineFit, WindowScatter, confined_fit_error, confined_msd, fit_confined, fit_line,
    window_scatter,
};
pub use sampler::{AxialSampler, Diffusion};

/// Which particles are tracked.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Tracked {
    /// Every particle.
    All,
    /// The particles whose unwrapped z at the start of sampling lies in `[lo, hi]` (m).
    Pulse {
        /// Lower edge, m.
        lo: f64,
        /// Upper edge, m.
        hi: f64,
    },
}

/// One point of a displacement series.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time since the origin, s.
    pub t: f64,
    /// ⟨Δz⟩, m.
    pub mean: f64,
    /// ⟨Δz²⟩, m².
    pub msd: f64,
    /// ⟨Δz²⟩ − ⟨Δz⟩², m².
    pub corrected: f64,
}

/// Writes a series as CSV: `t_s,mean_dz_m,msd_m2,corrected_var_m2`, atomically
/// ([`crate::fs::write_atomic_with`]: the file is complete or keeps its old contents).
pub fn write_csv(path: impl AsRef<std::path::Path>, series: &[Sample]) -> crate::error::Result<()> {
    crate::fs::write_atomic_with(path, |f| {
        writeln!(f, "t_s,mean_dz_m,msd_m2,corrected_var_m2")?;
        for s in series {
            writeln!(f, "{},{:e},{:e},{:e}", crate::math::time_text(s.t), s.mean, s.msd, s.corrected)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests;
