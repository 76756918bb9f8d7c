//! Fits of a dispersion series: least-squares lines, the confined-diffusion solution and its
//! fit with that fit's own error, and a quantity's scatter over consecutive windows of one run.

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
pub(super) fn golden_section(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, iters: usize) -> (f64, f64, f64, f64) {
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
/// whole run, `T = windows · w` (checked by Monte Carlo in `tests/suite/dispersion.rs`), in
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
/// window take its q. Over 400 synthetic runs of 240 s in 30 s windows (`tests/suite/dispersion.rs`) the fits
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
