//! The axial sampler: each tracked particle's axial displacement from its time origins,
//! recorded as an observer and saved with a checkpoint.

use std::collections::HashMap;

use super::fits::fit_line;
use super::{Sample, Tracked};
use crate::particles::Particles;
use crate::simulation::{Frame, Observer};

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
    /// `tests/suite/dispersion.rs` the replicas' spread exceeds the reported `se` more than twice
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
        self.record(frame.time, frame.grains);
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
