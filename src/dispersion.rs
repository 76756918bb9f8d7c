//! Axial dispersion statistics: mean displacement, mean square displacement, the
//! drift-corrected variance and the dispersion coefficient D_ax (Third et al. 2010,
//! Eqs. 3–4).
//!
//! [`AxialSampler`] is an [`Observer`] that records the unwrapped axial coordinate of a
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

use std::collections::HashMap;
use std::io::Write;

use crate::particles::Particles;
use crate::simulation::{Frame, Observer};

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

/// A straight-line fit y = a + b t.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LineFit {
    /// Intercept.
    pub intercept: f64,
    /// Slope.
    pub slope: f64,
    /// Standard error of the slope.
    pub slope_se: f64,
    /// Points used.
    pub points: usize,
}

/// Least-squares line through the points with `lo <= t <= hi`. `None` with fewer than three.
pub fn fit_line(points: impl IntoIterator<Item = (f64, f64)>, lo: f64, hi: f64) -> Option<LineFit> {
    let p: Vec<(f64, f64)> = points.into_iter().filter(|q| q.0 >= lo && q.0 <= hi).collect();
    let n = p.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mt = p.iter().map(|q| q.0).sum::<f64>() / nf;
    let my = p.iter().map(|q| q.1).sum::<f64>() / nf;
    let stt = p.iter().map(|q| (q.0 - mt).powi(2)).sum::<f64>();
    if stt <= 0.0 {
        return None;
    }
    let slope = p.iter().map(|q| (q.0 - mt) * (q.1 - my)).sum::<f64>() / stt;
    let intercept = my - slope * mt;
    let rss = p.iter().map(|q| (q.1 - intercept - slope * q.0).powi(2)).sum::<f64>();
    Some(LineFit { intercept, slope, slope_se: (rss / (nf - 2.0) / stt).sqrt(), points: n })
}

/// A dispersion coefficient with its error and fit window.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Diffusion {
    /// D_ax, m²/s.
    pub d: f64,
    /// Standard error of D_ax, m²/s.
    pub se: f64,
    /// Fit window start, s.
    pub t_start: f64,
    /// Fit window end, s.
    pub t_end: f64,
    /// Number of time origins averaged.
    pub origins: usize,
    /// True when `se` is a lower bound: the regression error of a single origin, or the
    /// spread of origins whose fit windows overlap (their slopes share one trajectory, so
    /// they scatter less than independent runs would: over 40 replicas in
    /// `tests/dispersion.rs` the replicas' spread exceeds the reported `se` more than twice
    /// when the windows overlap, and a reviewer's Monte Carlo found 4× at 3 s spacing and a
    /// 38 s window). Independent runs (seeds) then give the error.
    pub se_is_lower_bound: bool,
}

#[derive(Debug, Clone)]
struct Origin {
    t0: f64,
    z0: Vec<f64>,
    series: Vec<Sample>,
}

/// Records axial displacements of a tracked set of particles; see the module docs.
#[derive(Debug, Clone)]
pub struct AxialSampler {
    tracked: Tracked,
    origin_every: usize,
    max_origins: usize,
    ids: Vec<u32>,
    samples_seen: usize,
    origins: Vec<Origin>,
}

impl AxialSampler {
    /// Tracks `tracked`; a new time origin starts every `origin_every` samples (≥ 1), up to
    /// `max_origins` (≥ 1). One origin reproduces the paper's single time series.
    pub fn new(tracked: Tracked, origin_every: usize, max_origins: usize) -> Self {
        AxialSampler {
            tracked,
            origin_every: origin_every.max(1),
            max_origins: max_origins.max(1),
            ids: Vec::new(),
            samples_seen: 0,
            origins: Vec::new(),
        }
    }

    /// Ids of the tracked particles (fixed at the first sample).
    pub fn tracked_ids(&self) -> &[u32] {
        &self.ids
    }

    /// Records one sample at time `t` (s) from `p`.
    pub fn record(&mut self, t: f64, p: &Particles) {
        let z: Vec<f64> = (0..p.len()).map(|i| p.unwrapped_z(i)).collect();
        // A simulation always holds every tracked id, so this cannot fail.
        let _ = self.record_values(t, p.ids(), &z);
    }

    /// Records one sample at time `t` (s) from unwrapped axial coordinates `z` (m) of the
    /// particles with ids `ids` (any order; the tracked set is chosen at the first sample).
    /// Fails, recording nothing, when `ids` and `z` differ in length or a tracked id is
    /// missing.
    pub fn record_values(&mut self, t: f64, ids: &[u32], z: &[f64]) -> crate::error::Result<()> {
        if ids.len() != z.len() {
            return Err(crate::error::Error::OutOfRange {
                name: "axial samples",
                value: z.len() as f64,
                range: "one coordinate per id",
            });
        }
        let index: HashMap<u32, usize> = ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        if self.samples_seen == 0 {
            self.ids = ids
                .iter()
                .zip(z)
                .filter(|(_, zi)| match self.tracked {
                    Tracked::All => true,
                    Tracked::Pulse { lo, hi } => (lo..=hi).contains(*zi),
                })
                .map(|(&id, _)| id)
                .collect();
        }
        let z: Vec<f64> = match self.ids.iter().map(|id| index.get(id).map(|&i| z[i])).collect::<Option<Vec<f64>>>() {
            Some(z) => z,
            None => {
                return Err(crate::error::Error::OutOfRange {
                    name: "axial samples",
                    value: ids.len() as f64,
                    range: "every tracked particle id present",
                });
            }
        };
        if self.samples_seen.is_multiple_of(self.origin_every) && self.origins.len() < self.max_origins {
            self.origins.push(Origin { t0: t, z0: z.clone(), series: Vec::new() });
        }
        let n = z.len().max(1) as f64;
        for o in &mut self.origins {
            let (mut s1, mut s2) = (0.0, 0.0);
            for (a, b) in z.iter().zip(&o.z0) {
                let d = a - b;
                s1 += d;
                s2 += d * d;
            }
            let (mean, msd) = (s1 / n, s2 / n);
            o.series.push(Sample { t: t - o.t0, mean, msd, corrected: msd - mean * mean });
        }
        self.samples_seen += 1;
        Ok(())
    }

    /// Number of time origins started.
    pub fn origins(&self) -> usize {
        self.origins.len()
    }

    /// The series of origin `k` (0 = the first, the paper's single series), or `None` when
    /// fewer than `k + 1` origins have started.
    pub fn origin_series(&self, k: usize) -> Option<&[Sample]> {
        self.origins.get(k).map(|o| o.series.as_slice())
    }

    /// The series averaged over all origins that reached each lag.
    pub fn series(&self) -> Vec<Sample> {
        let len = self.origins.first().map_or(0, |o| o.series.len());
        (0..len)
            .filter_map(|lag| {
                let with: Vec<&Sample> = self.origins.iter().filter_map(|o| o.series.get(lag)).collect();
                let k = with.len() as f64;
                (k > 0.0).then(|| Sample {
                    t: with[0].t,
                    mean: with.iter().map(|s| s.mean).sum::<f64>() / k,
                    msd: with.iter().map(|s| s.msd).sum::<f64>() / k,
                    corrected: with.iter().map(|s| s.corrected).sum::<f64>() / k,
                })
            })
            .collect()
    }

    /// D_ax = slope / 2 of the drift-corrected variance (`corrected = true`, Eq. 4) or of the
    /// MSD (Eq. 3) over lags in `[lo, hi]` (s), averaged over the origins that cover the
    /// window; the error is the standard error of the per-origin values, flagged as a lower
    /// bound ([`Diffusion::se_is_lower_bound`]) when origins closer than `hi − lo` make their
    /// windows overlap.
    ///
    /// `None` when no particle is tracked (a pulse band that held none at the first
    /// sample) or no origin's series covers the window.
    pub fn diffusion(&self, corrected: bool, lo: f64, hi: f64) -> Option<Diffusion> {
        if self.ids.is_empty() {
            return None;
        }
        let pick = |s: &Sample| if corrected { s.corrected } else { s.msd };
        let (mut per, mut starts, mut fits) = (Vec::new(), Vec::new(), Vec::new());
        // An origin covers the window when its series reaches `hi`, to a part in 1e9 (a
        // sample time is step · dt − start and can fall an ulp short of a round `hi`).
        let reach = hi - 1e-9 * hi.abs().max(1.0);
        for o in self.origins.iter().filter(|o| o.series.last().is_some_and(|s| s.t >= reach)) {
            if let Some(f) = fit_line(o.series.iter().map(|s| (s.t, pick(s))), lo, hi) {
                per.push(0.5 * f.slope);
                starts.push(o.t0);
                fits.push(f);
            }
        }
        // Windows [t0 + lo, t0 + hi] of consecutive origins overlap when closer than hi − lo.
        let overlapping = starts.windows(2).any(|w| w[1] - w[0] < (hi - lo) * (1.0 - 1e-9));
        match per.len() {
            0 => None,
            1 => Some(Diffusion {
                d: per[0],
                se: 0.5 * fits[0].slope_se,
                t_start: lo,
                t_end: hi,
                origins: 1,
                se_is_lower_bound: true,
            }),
            k => {
                let m = per.iter().sum::<f64>() / k as f64;
                let var = per.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (k as f64 - 1.0);
                Some(Diffusion {
                    d: m,
                    se: (var / k as f64).sqrt(),
                    t_start: lo,
                    t_end: hi,
                    origins: k,
                    se_is_lower_bound: overlapping,
                })
            }
        }
    }

    /// Mean axial velocity of the tracked set between `lo` and `hi` (s after the first
    /// origin), m/s: the least-squares slope of ⟨Δz⟩.
    /// `None` when no particle is tracked or the window holds fewer than three samples.
    pub fn mean_velocity(&self, lo: f64, hi: f64) -> Option<f64> {
        if self.ids.is_empty() {
            return None;
        }
        let o = self.origins.first()?;
        fit_line(o.series.iter().map(|s| (s.t, s.mean)), lo, hi).map(|f| f.slope)
    }
}

impl Observer for AxialSampler {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.record(frame.time, frame.particles);
    }

    fn save(&self) -> Option<Vec<u8>> {
        let mut w = crate::checkpoint::Writer::default();
        w.u32s(&self.ids);
        w.u64(self.samples_seen as u64);
        w.u64(self.origins.len() as u64);
        for o in &self.origins {
            w.f64(o.t0);
            w.f64s(&o.z0);
            let flat: Vec<f64> = o.series.iter().flat_map(|s| [s.t, s.mean, s.msd, s.corrected]).collect();
            w.f64s(&flat);
        }
        // Reuse the framing for integrity; strip nothing: the bytes are nested in the checkpoint.
        Some(w.finish())
    }

    fn load(&mut self, bytes: &[u8]) -> crate::error::Result<()> {
        let mut r = crate::checkpoint::Reader::open(bytes)?;
        let ids = r.u32s(None, "tracked ids")?;
        let samples_seen = r.u64()? as usize;
        let n = r.u64()? as usize;
        let mut origins = Vec::with_capacity(n.min(1 << 16));
        for _ in 0..n {
            let t0 = r.f64()?;
            let z0 = r.f64s(Some(ids.len()), "origin positions")?;
            let flat = r.f64s(None, "series")?;
            // Four numbers per sample, and no origin with more samples than were taken.
            if flat.len() % 4 != 0 || flat.len() / 4 > samples_seen {
                return Err(crate::error::Error::Checkpoint {
                    reason: format!(
                        "axial sampler: an origin's series holds {} numbers, not 4 per sample for at most {samples_seen} samples",
                        flat.len()
                    ),
                });
            }
            let series =
                flat.chunks_exact(4).map(|c| Sample { t: c[0], mean: c[1], msd: c[2], corrected: c[3] }).collect();
            origins.push(Origin { t0, z0, series });
        }
        r.done()?;
        self.ids = ids;
        self.samples_seen = samples_seen;
        self.origins = origins;
        Ok(())
    }
}

/// Mean square displacement at time `t` (s) of particles that start uniformly in the pulse
/// `[a, b]` and diffuse with coefficient `d` (m²/s) between reflecting walls at 0 and `l`
/// (m). Closed form from the Neumann heat kernel
/// p(z, t | z0) = 1/l + (2/l) Σ cos(k z0) cos(k z) exp(−k² d t), k = nπ/l, integrated term by
/// term over z ∈ [0, l] and z0 ∈ [a, b]; the series is summed until the decay factor
/// e^{−k² d t} falls below 1e-14. Requires 0 ≤ a < b ≤ l and d ≥ 0; returns NaN otherwise.
///
/// At times so short that the series would need more than [`CONFINED_TERMS`] terms (d t
/// below about 1.9e-12 m² for l = 0.152 m: 32 l² / (π² CONFINED_TERMS²)), the walls are
/// not felt yet when the pulse lies at least 10 √(2 d t) from both: the free value 2 d t is
/// returned (exact to e^{−50}); otherwise NaN, rather than an unconverged sum.
pub fn confined_msd(d: f64, t: f64, a: f64, b: f64, l: f64) -> f64 {
    if !(0.0 <= a && a < b && b <= l && d >= 0.0) {
        return f64::NAN;
    }
    if t <= 0.0 {
        return 0.0;
    }
    // Terms until e^{−k² d t} < 1e-14: k² d t > 32.24.
    let needed = l / std::f64::consts::PI * (32.24 / (d * t)).sqrt();
    if needed >= CONFINED_TERMS as f64 {
        let sigma = (2.0 * d * t).sqrt();
        return if a.min(l - b) >= 10.0 * sigma { 2.0 * d * t } else { f64::NAN };
    }
    let w = b - a;
    // Uniform part: (1/(l w)) ∫_a^b ((l − z0)³ + z0³)/3 dz0.
    let prim = |z0: f64| (z0.powi(4) - (l - z0).powi(4)) / 12.0;
    let mut total = (prim(b) - prim(a)) / (l * w);
    let pi = std::f64::consts::PI;
    for n in 1..=CONFINED_TERMS {
        let k = n as f64 * pi / l;
        let decay = (-k * k * d * t).exp();
        if decay < 1e-14 {
            break;
        }
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        // ∫_0^l (z − z0)² cos(kz) dz = A − B z0.
        let big_a = 2.0 * l * sign / (k * k);
        let big_b = 2.0 * (sign - 1.0) / (k * k);
        // ∫_a^b cos(k z0) dz0 and ∫_a^b z0 cos(k z0) dz0.
        let c0 = ((k * b).sin() - (k * a).sin()) / k;
        let zc = |z: f64| z * (k * z).sin() / k + (k * z).cos() / (k * k);
        let c1 = zc(b) - zc(a);
        total += 2.0 / (l * w) * decay * (big_a * c0 - big_b * c1);
    }
    total
}

/// Most terms [`confined_msd`] sums.
pub const CONFINED_TERMS: usize = 200_000;

/// Fits `d` (m²/s) of [`confined_msd`] to measured (t, MSD) points by least squares
/// (golden-section search in log d between `d_lo` and `d_hi`).
///
/// `None` when there is nothing to fit or the fit is not trustworthy: no points, a pulse
/// that is not `0 ≤ a < b ≤ l`, a bracket that is not `0 < d_lo < d_hi < ∞`, a non-finite
/// cost (a non-finite point), or a best fit at an end of the bracket (the minimum lies
/// outside it: widen the bracket).
pub fn fit_confined(points: &[(f64, f64)], a: f64, b: f64, l: f64, d_lo: f64, d_hi: f64) -> Option<f64> {
    if points.is_empty() || !(0.0 < d_lo && d_lo < d_hi && d_hi.is_finite()) {
        return None;
    }
    let cost = |d: f64| points.iter().map(|&(t, m)| (confined_msd(d, t, a, b, l) - m).powi(2)).sum::<f64>();
    // `confined_msd` is NaN for an invalid pulse, so this also refuses one.
    if !cost(d_lo).is_finite() || !cost(d_hi).is_finite() {
        return None;
    }
    let (lo0, hi0) = (d_lo.ln(), d_hi.ln());
    let (lo, hi, f1, f2) = golden_section(|x| cost(x.exp()), lo0, hi0, 40);
    let best = 0.5 * (lo + hi);
    // 40 golden-section steps shrink the bracket to 0.618^40 ≈ 4e-9 of its width: a best fit
    // within 1e-6 of an end means the minimum was not inside.
    let edge = 1e-6 * (hi0 - lo0);
    (best - lo0 > edge && hi0 - best > edge && f1.is_finite() && f2.is_finite()).then(|| best.exp())
}

/// Golden-section search for a minimum of `f` in `[lo, hi]`, `iters` steps (each one new
/// evaluation): the final bracket and the values at its two inner points.
fn golden_section(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, iters: usize) -> (f64, f64, f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..iters {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    (lo, hi, f1, f2)
}

/// The mean square change of the bed's mean displacement ⟨Δz⟩ over windows of one length,
/// V(w) = ⟨(X(t + w) − X(t))²⟩ with X = ⟨Δz⟩ of one time origin: one point of the curve
/// that tells a random walk of the whole bed (V ∝ w) from a steady drift (V ∝ w²).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DriftIncrements {
    /// Window length w, s.
    pub window: f64,
    /// V(w), m².
    pub mean_square: f64,
    /// Number of windows averaged.
    pub count: usize,
}

/// ⟨Δz⟩ at time `t` of a series, interpolated linearly between samples; `None` outside it.
fn mean_at(series: &[Sample], t: f64) -> Option<f64> {
    let (first, last) = (series.first()?, series.last()?);
    if !(t >= first.t && t <= last.t) {
        return None;
    }
    // k ≥ 1, since t ≥ the first sample's time.
    let k = series.partition_point(|s| s.t <= t);
    if k >= series.len() {
        return Some(last.mean);
    }
    let (a, b) = (&series[k - 1], &series[k]);
    let f = if b.t > a.t { (t - a.t) / (b.t - a.t) } else { 0.0 };
    Some(a.mean + f * (b.mean - a.mean))
}

/// V(w) of the drift ⟨Δz⟩ (the `mean` of each sample) over consecutive, non-overlapping
/// windows of length `window` (s) from the start of each series, the windows of all the
/// series pooled (independent runs, or time windows of one run, each its own series).
/// A series contributes no window shorter than its mean sampling interval (an increment
/// between interpolated points inside one interval says nothing about the walk), so a
/// series of n samples gives at most n − 1 windows. `None` when `window` is not finite and
/// positive or no series holds a whole window.
pub fn drift_increments(series: &[&[Sample]], window: f64) -> Option<DriftIncrements> {
    if !(window.is_finite() && window > 0.0) {
        return None;
    }
    let (mut sum, mut count) = (0.0, 0usize);
    for s in series {
        let (Some(first), Some(last)) = (s.first(), s.last()) else { continue };
        let t0 = first.t;
        if s.len() < 2 || window * ((s.len() - 1) as f64) < last.t - t0 {
            continue;
        }
        for k in 0..s.len() as u64 {
            let (a, b) = (t0 + k as f64 * window, t0 + (k + 1) as f64 * window);
            let (Some(xa), Some(xb)) = (mean_at(s, a), mean_at(s, b)) else { break };
            sum += (xb - xa).powi(2);
            count += 1;
        }
    }
    (count > 0).then(|| DriftIncrements { window, mean_square: sum / count as f64, count })
}

/// The drift read as a random walk with two parts: fast, uncorrelated steps (the rattle of
/// the bed, diffusive at every window measured) and a slow velocity that forgets itself
/// exponentially (an Ornstein–Uhlenbeck velocity, autocorrelation ⟨U²⟩ e^{−s/τ}). Its
/// increments have
///
/// V(w) = 2 D_fast w + 2 D_slow [w − τ (1 − e^{−w/τ})],
///
/// ballistic in the slow part for w ≪ τ and diffusive (2 D w, D = D_fast + D_slow) for
/// w ≫ τ: D is the bed's effective diffusion coefficient, the one that sets the spread of
/// the drift over long times.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DriftWalk {
    /// The fast, uncorrelated part, m²/s.
    pub d_fast: f64,
    /// The slow, correlated part, m²/s.
    pub d_slow: f64,
    /// Velocity autocorrelation time τ of the slow part, s.
    pub tau: f64,
    /// Whether τ lies inside the range the windows can tell (0.1 times the shortest window
    /// to 10 times the longest, ends excluded) with a slow part present: false when the
    /// windows are all much longer than τ (τ is then only an upper bound; D still holds) or
    /// the slow part still looks ballistic at the longest window (then D is only a lower
    /// bound: longer runs are needed).
    pub tau_resolved: bool,
    /// Root mean square of the relative residuals (V − V_model) / V.
    pub rms_relative_residual: f64,
}

impl DriftWalk {
    /// Effective (long-time) diffusion coefficient of the bed's mean position, D_fast +
    /// D_slow, m²/s.
    pub fn d(&self) -> f64 {
        self.d_fast + self.d_slow
    }

    /// The model's V(w) (m²) for a window `w` (s): also the expected ⟨Δz⟩² at time `w`
    /// after an origin.
    pub fn variance(&self, w: f64) -> f64 {
        2.0 * self.d_fast * w + 2.0 * self.d_slow * ou_g(w, self.tau)
    }
}

/// g(w, τ) = w − τ (1 − e^{−w/τ}) of [`DriftWalk`], written to keep its digits for w ≪ τ.
fn ou_g(w: f64, tau: f64) -> f64 {
    let x = w / tau;
    if x < 1e-3 { w * x * (0.5 - x / 6.0 + x * x / 24.0) } else { w + tau * (-x).exp_m1() }
}

/// Fits [`DriftWalk`] to measured points of V(w) by weighted least squares on the relative
/// residuals (each point weighted by its number of windows: its relative error is about
/// √(2/count)). For each τ, D_fast and D_slow (both ≥ 0) solve a linear problem exactly; τ
/// is found by a scan in log τ refined by golden section. `None` with fewer than three
/// points of positive, finite V at distinct windows.
///
/// Windows shorter than τ are not independent (consecutive ones share the slow velocity),
/// so the count overstates their weight; weighting by n_eff = count · w / max(w, 2τ)
/// instead (iterated with the fitted τ) was tried and scattered more over replicas of
/// three 300 s OU drifts (sd of D 13.5 % against 12.6 % at τ = 1 s, 19.6 % against 18.4 %
/// at τ = 3 s, 60 replicas each; commit 482f607, the weighting not kept in the code), so
/// the counts are kept. With three runs of 300 s this
/// fit gives D within about ±15 % (τ = 1 s) to ±21 % (τ = 3 s), one standard deviation
/// over 200 replicas (14.5 % and 21.3 %; means 0.985 and 0.974, within 1.5 and 1.8
/// standard errors of no bias: `tests/dispersion.rs`,
/// `three_runs_of_300_s_give_d_within_the_replica_scatter`).
pub fn fit_drift_walk(points: &[DriftIncrements]) -> Option<DriftWalk> {
    let p: Vec<&DriftIncrements> =
        points.iter().filter(|q| q.mean_square > 0.0 && q.mean_square.is_finite() && q.count > 0).collect();
    let (w_min, w_max) = p.iter().fold((f64::INFINITY, 0.0f64), |(a, b), q| (a.min(q.window), b.max(q.window)));
    if p.len() < 3 || w_max <= w_min {
        return None;
    }
    // For τ: the best (D_fast, D_slow) ≥ 0 and the weighted mean square relative residual.
    // With u = 2w/V and s = 2g/V, minimise Σ n (1 − a u − b s)².
    let fit = |tau: f64| {
        let (mut uu, mut us, mut ss, mut u1, mut s1, mut n1) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for q in &p {
            let (n, u, s) = (q.count as f64, 2.0 * q.window / q.mean_square, 2.0 * ou_g(q.window, tau) / q.mean_square);
            (uu, us, ss, u1, s1, n1) = (uu + n * u * u, us + n * u * s, ss + n * s * s, u1 + n * u, s1 + n * s, n1 + n);
        }
        let cost = |a: f64, b: f64| (n1 - 2.0 * (a * u1 + b * s1) + a * a * uu + 2.0 * a * b * us + b * b * ss) / n1;
        let det = uu * ss - us * us;
        let both = (det > 0.0).then(|| ((u1 * ss - s1 * us) / det, (s1 * uu - u1 * us) / det));
        let mut best = [(u1 / uu, 0.0), (0.0, s1 / ss)]
            .into_iter()
            .chain(both.filter(|&(a, b)| a >= 0.0 && b >= 0.0))
            .filter(|&(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (a, b, cost(a, b)))
            .collect::<Vec<_>>();
        best.sort_by(|x, y| x.2.total_cmp(&y.2));
        best.first().copied().unwrap_or((f64::NAN, f64::NAN, f64::INFINITY))
    };
    let (lo, hi) = ((0.1 * w_min).ln(), (10.0 * w_max).ln());
    let n = 200;
    let at = |k: usize| lo + (hi - lo) * k as f64 / n as f64;
    let best = (0..=n).map(|k| (k, fit(at(k).exp()).2)).min_by(|x, y| x.1.total_cmp(&y.1))?.0;
    // Golden section between the neighbours of the best grid point.
    let (a, b, _, _) = golden_section(|x| fit(x.exp()).2, at(best.saturating_sub(1)), at((best + 1).min(n)), 60);
    let tau = (0.5 * (a + b)).exp();
    let (d_fast, d_slow, cost) = fit(tau);
    (d_fast.is_finite() && d_slow.is_finite() && cost.is_finite()).then_some(DriftWalk {
        d_fast,
        d_slow,
        tau,
        tau_resolved: best > 0 && best < n && d_slow > 0.0,
        rms_relative_residual: cost.max(0.0).sqrt(),
    })
}

/// How often the drift ⟨Δz⟩(t) changes sense, with a hysteresis `h` (m) so that jitter
/// smaller than `h` counts nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct DriftSense {
    /// Turning points: the bed turned back by more than `h` from its furthest point in the
    /// direction it was going.
    pub reversals: usize,
    /// Changes of sign: ⟨Δz⟩ went from at least `h` to at most −`h`, or back.
    pub sign_changes: usize,
}

/// Counts the [`DriftSense`] of a series with hysteresis `h` (m; a non-positive or non-finite
/// `h` counts nothing).
pub fn drift_sense(series: &[Sample], h: f64) -> DriftSense {
    let mut out = DriftSense::default();
    if !(h.is_finite() && h > 0.0) {
        return out;
    }
    let Some(x0) = series.first().map(|s| s.mean) else { return out };
    // Direction of travel: +1, −1 or 0 (not yet moved by h from x0); `ext` its furthest point.
    let (mut dir, mut ext) = (0i8, x0);
    // Sign of ⟨Δz⟩ once it left the band (−h, h).
    let mut sign = 0i8;
    for s in series {
        let x = s.mean;
        match dir {
            0 if (x - x0).abs() > h => (dir, ext) = (if x > x0 { 1 } else { -1 }, x),
            0 => {}
            1 if x > ext => ext = x,
            -1 if x < ext => ext = x,
            _ if (x - ext).abs() > h => {
                out.reversals += 1;
                (dir, ext) = (-dir, x);
            }
            _ => {}
        }
        let now = if x >= h {
            1
        } else if x <= -h {
            -1
        } else {
            0
        };
        if now != 0 {
            if sign != 0 && now != sign {
                out.sign_changes += 1;
            }
            sign = now;
        }
    }
    out
}

/// A quantity measured in consecutive windows of one run: their mean, their scatter and the
/// standard error that scatter implies ([`window_scatter`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct WindowScatter {
    /// Number of whole windows used.
    pub windows: usize,
    /// Window length, s.
    pub window: f64,
    /// Mean of the windows' values.
    pub mean: f64,
    /// Sample standard deviation of the windows' values.
    pub sd: f64,
    /// Standard error of their mean, `sd / √windows`.
    pub se: f64,
}

/// Measures a run's own error from its consecutive windows `[k w, (k + 1) w]`, `k = 0, 1, …`,
/// as many as fit in `0..=t_end` (s): `value(lo, hi)` gives the quantity in one window
/// (say, half the slope of the corrected variance: D_ax), and the result is their mean,
/// standard deviation and the standard error of the mean.
///
/// The samples of one run are strongly correlated, so a regression's own error says little;
/// windows much longer than the correlation time are independent, and their scatter does.
/// When the curve is a steady slope plus noise whose increments are uncorrelated over a
/// window (a random walk about the line), the least-squares slope of a window of length `w`
/// has variance 1.2 q / w and that of the whole run 1.2 q / T (q the noise's growth rate
/// of variance), so `se` is then also the standard error of the least-squares slope over the
/// whole run, `T = windows · w` (checked by Monte Carlo in `tests/dispersion.rs`), in
/// expectation: one run's `se` from n windows is itself uncertain by about 1/√(2(n − 1)),
/// 24 % for ten windows (compare a difference against a t distribution with n − 1 degrees of
/// freedom). A window may end up to 1e-9 · `t_end` past `t_end` (rounding of sample times).
///
/// `None` with fewer than three windows or more than a million, a `w` or `t_end` that is
/// not finite and positive, or a window whose `value` is `None` or not finite.
///
/// ```
/// use drumdem::dispersion::{fit_line, window_scatter};
/// // MSD = 2 D t with D = 1.8e-6 m²/s, sampled every 0.01 s for 90 s.
/// let p: Vec<(f64, f64)> = (0..=9_000).map(|k| k as f64 * 0.01).map(|t| (t, 3.6e-6 * t)).collect();
/// let half_slope = |lo: f64, hi: f64| fit_line(p.iter().copied(), lo, hi + 0.005).map(|f| 0.5 * f.slope);
/// let s = window_scatter(90.0, 30.0, half_slope).expect("three windows");
/// assert_eq!(s.windows, 3);
/// assert!((s.mean - 1.8e-6).abs() < 1e-15 && s.se < 1e-15);
/// ```
pub fn window_scatter(t_end: f64, w: f64, mut value: impl FnMut(f64, f64) -> Option<f64>) -> Option<WindowScatter> {
    if !(t_end.is_finite() && t_end > 0.0 && w.is_finite() && w > 0.0) {
        return None;
    }
    // Whole windows only; a hair of slack so that t_end = 3 w gives three.
    let n = (t_end / w * (1.0 + 1e-9)).floor();
    if !(3.0..=1e6).contains(&n) {
        return None;
    }
    let n = n as usize;
    let mut v = Vec::with_capacity(n);
    for k in 0..n {
        let x = value(k as f64 * w, (k + 1) as f64 * w)?;
        if !x.is_finite() {
            return None;
        }
        v.push(x);
    }
    let nf = n as f64;
    let mean = v.iter().sum::<f64>() / nf;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
    Some(WindowScatter { windows: n, window: w, mean, sd, se: sd / nf.sqrt() })
}

/// The standard error of a whole-run fit, estimated from the run's own windows
/// ([`confined_fit_error`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct FitError {
    /// Number of whole windows whose residuals gave the noise.
    pub windows: usize,
    /// Window length, s.
    pub window: f64,
    /// Standard error of the fitted D, m²/s.
    pub se: f64,
    /// Root mean square over the windows of the measured half-slope minus the fitted
    /// solution's, m²/s: how far single windows stray from the fit.
    pub rms_residual: f64,
}

/// The error of the confined-diffusion fit `d` ([`fit_confined`] of `points` (t, MSD) with
/// the same `a`, `b`, `l`), from the run's own windows of length `w` (s).
///
/// One run's MSD is the solution plus noise that accumulates along the run (a random walk
/// about the curve, of a strength that may change with time). In each whole window the
/// noise's strength q_k follows from the window's residual slope r_k (measured minus the
/// solution's): a least-squares slope over w has variance 1.2 q / w, so q_k = w r_k² / 1.2.
/// The fit, linearised, is δd = Σ_i g_i δy_i with g_i = f_D(t_i) / Σ f_D² (f_D = ∂ MSD / ∂D,
/// a central difference), and a random walk's δy_i = ∫_0^{t_i} ξ, so
/// Var d = Σ_i q(t_i) (t_i − t_{i−1}) G_i², G_i = Σ_{j ≥ i} g_j; the factor n / (n − 1)
/// makes up, roughly, for residuals taken from the fit itself. Points past the last whole
/// window take its q. Over 400 synthetic runs of 240 s in 30 s windows (`tests/dispersion.rs`) the fits
/// scatter 0.96 times this se (root mean square over the runs) with noise of steady
/// strength and 0.94 times with noise growing in proportion to t; an equal-weight mean of
/// the windows' D would claim 1.35 and 1.95 times the fits' scatter.
///
/// Limits: the fit leans on a few early windows, so one run's se has only about five
/// degrees of freedom (uncertain by some 30–35 %; judge a difference against a t
/// distribution with about 5). A systematic misfit of the model (a start-up transient, a D
/// that varies along the axis, the walls' position) shows up in the residuals and inflates
/// q, while its bias of D itself is in no se: compare fits over parts of the run for that.
/// Between the walls the real fluctuation is bounded rather than a growing walk, so late
/// windows may overstate it.
///
/// `None` with fewer than three whole windows, a `d` or `w` that is not finite and positive,
/// points not sorted by time or starting before 0, a pulse [`confined_msd`] refuses, or a
/// solution insensitive to D (every ∂ MSD / ∂D zero).
///
/// ```
/// use drumdem::dispersion::{confined_fit_error, confined_msd, fit_confined};
/// let (a, b, l) = (0.0245, 0.1245, 0.149);
/// let p: Vec<(f64, f64)> = (0..=120).map(|k| k as f64).map(|t| (t, confined_msd(1.8e-6, t, a, b, l))).collect();
/// let d = fit_confined(&p, a, b, l, 1e-7, 1e-4).expect("a fit");
/// let e = confined_fit_error(&p, d, a, b, l, 30.0).expect("four windows");
/// assert_eq!(e.windows, 4);
/// assert!(e.se < 1e-3 * d, "noiseless points: {e:?}");
/// ```
pub fn confined_fit_error(points: &[(f64, f64)], d: f64, a: f64, b: f64, l: f64, w: f64) -> Option<FitError> {
    if !(d.is_finite() && d > 0.0 && w.is_finite() && w > 0.0) {
        return None;
    }
    let first = points.first()?.0;
    // (NaN times fail these too.)
    if first.is_nan() || first < 0.0 || points.windows(2).any(|p| p[1].0.is_nan() || p[1].0 < p[0].0) {
        return None;
    }
    let t_end = points.last()?.0;
    let h = 1e-3 * d;
    let model: Vec<f64> = points.iter().map(|&(t, _)| confined_msd(d, t, a, b, l)).collect();
    let sens: Vec<f64> = points
        .iter()
        .map(|&(t, _)| (confined_msd(d + h, t, a, b, l) - confined_msd(d - h, t, a, b, l)) / (2.0 * h))
        .collect();
    if model.iter().chain(&sens).any(|x| !x.is_finite()) {
        return None;
    }
    let norm = sens.iter().map(|f| f * f).sum::<f64>();
    if norm.is_nan() || norm <= 0.0 {
        return None;
    }
    // Each whole window's residual slope (measured minus the solution's), in window order.
    let mut r = Vec::new();
    window_scatter(t_end, w, |lo, hi| {
        let tol = 1e-9 * hi;
        let measured = fit_line(points.iter().copied(), lo - tol, hi + tol)?.slope;
        let solution = fit_line(points.iter().zip(&model).map(|(p, &m)| (p.0, m)), lo - tol, hi + tol)?.slope;
        r.push(measured - solution);
        Some(measured - solution)
    })
    .map(|residuals| {
        let n = residuals.windows;
        // Each window's noise strength: a slope over w has variance 1.2 q / w.
        let q: Vec<f64> = r.iter().map(|x| w * x * x / 1.2).collect();
        // Σ_i q(t_i) Δt_i G_i², G_i the tail sums of g_i = f_D(t_i) / Σ f_D², from the end.
        let mut var = 0.0;
        let mut tail = 0.0;
        for i in (0..points.len()).rev() {
            tail += sens[i] / norm;
            let t = points[i].0;
            let prev = if i == 0 { 0.0 } else { points[i - 1].0 };
            // The window holding the interval's middle (the last one for points past it).
            let k = (0.5 * (t + prev) / w).floor().clamp(0.0, (n - 1) as f64) as usize;
            var += q[k] * (t - prev) * tail * tail;
        }
        let nf = n as f64;
        let rms_residual = 0.5 * (r.iter().map(|x| x * x).sum::<f64>() / nf).sqrt();
        FitError { windows: n, window: w, se: (var * nf / (nf - 1.0)).sqrt(), rms_residual }
    })
}

/// Writes a series as CSV: `t_s,mean_dz_m,msd_m2,corrected_var_m2`, atomically
/// ([`crate::fs::write_atomic_with`]: the file is complete or keeps its old contents).
pub fn write_csv(path: impl AsRef<std::path::Path>, series: &[Sample]) -> crate::error::Result<()> {
    crate::fs::write_atomic_with(path, |f| {
        writeln!(f, "t_s,mean_dz_m,msd_m2,corrected_var_m2")?;
        for s in series {
            writeln!(f, "{:e},{:e},{:e},{:e}", s.t, s.mean, s.msd, s.corrected)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confined_pulse_matches_scene_numbers() {
        // docs/model.md: D = 1.8e-6, 0.1 m pulse centred in 0.152 m: MSD/(2Dt) ≈ 0.96 at 100 s and
        // 0.81 at 300 s; and ≈ 1 at early times.
        let (d, l) = (1.8e-6, 0.152);
        let (a, b) = (0.026, 0.126);
        let r = |t: f64| confined_msd(d, t, a, b, l) / (2.0 * d * t);
        println!("ratio at 1 s {:.4}, 100 s {:.4}, 300 s {:.4}", r(1.0), r(100.0), r(300.0));
        assert!((r(1.0) - 1.0).abs() < 0.01);
        assert!((r(100.0) - 0.96).abs() < 0.01);
        assert!((r(300.0) - 0.81).abs() < 0.01);
    }

    /// V(w) of the OU model (no fast part) at the windows the report uses, over `total` s
    /// of drift: the closed form 2 D [w − τ (1 − e^(−w/τ))], written out here rather than
    /// taken from the fit's own `ou_g`.
    fn ou_points(d_slow: f64, tau: f64, total: f64) -> Vec<DriftIncrements> {
        [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0]
            .iter()
            .map(|&w| DriftIncrements {
                window: w,
                mean_square: 2.0 * d_slow * (w - tau * (1.0 - (-w / tau).exp())),
                count: (total / w) as usize,
            })
            .collect()
    }

    #[test]
    fn the_walk_fit_recovers_an_exact_model() {
        let f = fit_drift_walk(&ou_points(2e-7, 3.0, 900.0)).unwrap();
        assert!((f.d() / 2e-7 - 1.0).abs() < 1e-4 && (f.tau / 3.0 - 1.0).abs() < 1e-3, "{f:?}");
    }

    #[test]
    fn a_sampler_series_of_a_wrong_length_is_refused() {
        let mut w = crate::checkpoint::Writer::default();
        w.u32s(&[0, 1]);
        w.u64(1); // one sample seen
        w.u64(1); // one origin
        w.f64(0.0);
        w.f64s(&[0.0, 0.0]);
        w.f64s(&[0.0, 0.0, 0.0, 0.0, 0.01]); // not 4 per sample
        let mut s = AxialSampler::new(Tracked::All, 1, 1);
        let err = s.load(&w.finish()).unwrap_err();
        assert!(err.to_string().contains("4 per sample"), "{err}");
        // And more samples than were taken.
        let mut w = crate::checkpoint::Writer::default();
        w.u32s(&[0, 1]);
        w.u64(1);
        w.u64(1);
        w.f64(0.0);
        w.f64s(&[0.0, 0.0]);
        w.f64s(&[0.0; 8]);
        assert!(s.load(&w.finish()).is_err());
    }
}
