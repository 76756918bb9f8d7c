//! The bed's drift ⟨Δz⟩(t) read as a random walk: increments over windows, the walk's fit,
//! and how often the drift changes sense.

use super::Sample;
use super::fits::golden_section;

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
/// standard errors of no bias: `tests/suite/dispersion.rs`,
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
