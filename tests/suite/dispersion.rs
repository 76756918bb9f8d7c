//! Dispersion statistics on synthetic data with known answers: independent random walks
//! with a known D, with and without a common drift; a drift without diffusion; a walk
//! confined between reflecting walls.

use drumdem::dispersion::{AxialSampler, Tracked, confined_msd, fit_confined, fit_line};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const D: f64 = 1.8e-6;

/// Runs `n` walkers for `steps` steps of `dt`, each step adding independent noise of
/// diffusion `d` plus a common noise of diffusion `d_common`; reflecting walls at 0 and `l`
/// when given. Feeds every sample to `sampler`.
#[allow(clippy::too_many_arguments)]
fn walk(
    sampler: &mut AxialSampler,
    n: usize,
    steps: usize,
    dt: f64,
    d: f64,
    d_common: f64,
    walls: Option<f64>,
    seed: u64,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let own = Normal::new(0.0, (2.0 * d * dt).sqrt()).unwrap();
    let common = Normal::new(0.0, (2.0 * d_common * dt).sqrt().max(1e-300)).unwrap();
    let ids: Vec<u32> = (0..n as u32).collect();
    let l = walls.unwrap_or(0.152);
    let mut z: Vec<f64> = (0..n).map(|i| l * (i as f64 + 0.5) / n as f64).collect();
    for k in 0..=steps {
        sampler.record_values(k as f64 * dt, &ids, &z).unwrap();
        let c = if d_common > 0.0 { common.sample(&mut rng) } else { 0.0 };
        for zi in z.iter_mut() {
            *zi += own.sample(&mut rng) + c;
            if let Some(l) = walls {
                if *zi < 0.0 {
                    *zi = -*zi;
                }
                if *zi > l {
                    *zi = 2.0 * l - *zi;
                }
            }
        }
    }
}

#[test]
fn independent_walks_recover_d_with_a_sound_error() {
    // Origins 10 s apart and a 10 s window: the windows do not overlap.
    let mut s = AxialSampler::new(Tracked::All, 100, 8);
    walk(&mut s, 2000, 1000, 0.1, D, 0.0, None, 1);
    let fit = s.diffusion(true, 0.0, 10.0).unwrap();
    println!("D = {:.4e} ± {:.2e} from {} origins (true {D:e})", fit.d, fit.se, fit.origins);
    assert!(fit.origins >= 8 && !fit.se_is_lower_bound);
    assert!((fit.d - D).abs() < 3.0 * fit.se + 0.01 * D, "{fit:?}");
    assert!(fit.se < 0.05 * D);
    // Without drift the raw MSD gives the same D.
    let raw = s.diffusion(false, 0.0, 10.0).unwrap();
    assert!((raw.d - fit.d).abs() < 0.02 * D);
    // A single origin reports its regression error, flagged as a lower bound.
    let one = AxialSampler::new(Tracked::All, 1000, 1);
    let mut one = one;
    walk(&mut one, 2000, 1000, 0.1, D, 0.0, None, 2);
    let f1 = one.diffusion(true, 0.0, 100.0).unwrap();
    assert!(f1.se_is_lower_bound && (f1.d - D).abs() < 0.1 * D, "{f1:?}");
}

/// The error bar against the scatter of independent replicas: sound (within the sampling
/// of 40 replicas) when the origins' windows do not overlap, and flagged as a lower bound
/// when they do, where it is several times too small.
#[test]
fn the_error_bar_matches_the_scatter_of_replicas_and_overlap_is_flagged() {
    let replicas = |origin_every: usize, hi: f64| {
        let (mut ds, mut ses, mut flagged) = (Vec::new(), Vec::new(), 0);
        for seed in 0..40 {
            let mut s = AxialSampler::new(Tracked::All, origin_every, 10);
            walk(&mut s, 200, 600, 0.1, D, 0.0, None, 100 + seed);
            let f = s.diffusion(true, 0.0, hi).unwrap();
            ds.push(f.d);
            ses.push(f.se);
            flagged += usize::from(f.se_is_lower_bound);
        }
        let m = ds.iter().sum::<f64>() / ds.len() as f64;
        let sd = (ds.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (ds.len() as f64 - 1.0)).sqrt();
        let se = ses.iter().sum::<f64>() / ses.len() as f64;
        (sd / se, flagged)
    };
    // 10 origins 5 s apart, 5 s windows: independent.
    let (ratio, flagged) = replicas(50, 5.0);
    println!("disjoint windows: replica sd / reported se = {ratio:.2}");
    assert!((0.7..1.4).contains(&ratio) && flagged == 0, "{ratio} {flagged}");
    // 10 origins 0.5 s apart, 5 s windows (the campaign's kind of spacing): flagged, and the
    // origins' spread understates the replicas' scatter.
    let (ratio, flagged) = replicas(5, 5.0);
    println!("overlapping windows: replica sd / reported se = {ratio:.2}");
    assert!(ratio > 2.0 && flagged == 40, "{ratio} {flagged}");
}

#[test]
fn a_common_drift_inflates_the_msd_but_not_the_corrected_variance() {
    let mut s = AxialSampler::new(Tracked::All, 100, 8);
    walk(&mut s, 2000, 1000, 0.1, D, 30.0 * D, None, 3);
    let corrected = s.diffusion(true, 0.0, 20.0).unwrap();
    let raw = s.diffusion(false, 0.0, 20.0).unwrap();
    println!("corrected D = {:.3e} ± {:.1e}; raw MSD gives {:.3e}", corrected.d, corrected.se, raw.d);
    assert!((corrected.d - D).abs() < 3.0 * corrected.se + 0.01 * D);
    assert!(raw.d > 5.0 * D, "the drift must show in the raw MSD");
    // The mean velocity over a window is the least-squares slope of <dz> (from the first
    // origin) over that window.
    let first = s.origin_series(0).unwrap();
    let pts: Vec<(f64, f64)> = first.iter().filter(|x| x.t <= 10.0).map(|x| (x.t, x.mean)).collect();
    let n = pts.len() as f64;
    let (mt, mx) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let slope =
        pts.iter().map(|p| (p.0 - mt) * (p.1 - mx)).sum::<f64>() / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    let u = s.mean_velocity(0.0, 10.0).unwrap();
    assert!(slope != 0.0 && (u / slope - 1.0).abs() < 1e-9, "mean velocity {u:e}, slope of <dz> {slope:e}");
}

#[test]
fn drift_without_diffusion_has_zero_corrected_variance() {
    let mut s = AxialSampler::new(Tracked::All, 1000, 1);
    walk(&mut s, 500, 500, 0.1, 0.0, D, None, 4);
    let series = s.series();
    let worst = series.iter().map(|x| x.corrected.abs() / x.msd.max(1e-300)).fold(0.0, f64::max);
    let drift = series.last().unwrap().mean;
    println!("bed moved {drift:.3e} m; largest |corrected| / MSD = {worst:.2e}");
    assert!(drift.abs() > 0.0);
    assert!(worst < 1e-9);
}

#[test]
fn a_pulse_between_reflecting_walls_is_fitted_by_the_confined_solution() {
    // The paper's capped case: a 0.1 m pulse centred in a 0.152 m drum.
    let (l, a, b) = (0.152, 0.026, 0.126);
    let mut s = AxialSampler::new(Tracked::Pulse { lo: a, hi: b }, 100_000, 1);
    walk(&mut s, 3000, 600, 0.5, D, 0.0, Some(l), 5);
    let n_tracked = s.tracked_ids().len();
    assert!(n_tracked > 1900 && n_tracked < 2050, "pulse holds {n_tracked}");
    let series = s.origin_series(0).unwrap().to_vec();
    let points: Vec<(f64, f64)> = series.iter().map(|x| (x.t, x.msd)).collect();
    let d_conf = fit_confined(&points, a, b, l, 1e-7, 1e-4).expect("a fit inside the bracket");
    let linear = fit_line(points.iter().copied(), 0.0, 300.0).unwrap().slope / 2.0;
    let early = fit_line(points.iter().copied(), 0.0, 50.0).unwrap().slope / 2.0;
    println!("confined fit D = {d_conf:.4e}; linear over 0–300 s {linear:.4e}; linear over 0–50 s {early:.4e}");
    assert!((d_conf - D).abs() < 0.05 * D, "confined fit {d_conf}");
    assert!(linear < 0.92 * D, "a linear fit over the whole window is biased low");
    assert!((early - D).abs() < 0.1 * D);
    // The model itself: about 2Dt early, bounded late.
    assert!((confined_msd(D, 1.0, a, b, l) / (2.0 * D) - 1.0).abs() < 0.01);
}

#[test]
fn missing_ids_are_an_error_not_a_panic() {
    let mut s = AxialSampler::new(Tracked::All, 1, 1);
    s.record_values(0.0, &[1, 2, 3], &[0.0, 0.1, 0.2]).unwrap();
    assert!(s.record_values(0.1, &[1, 2], &[0.0, 0.1]).is_err());
    assert!(s.record_values(0.1, &[1, 2, 3], &[0.0]).is_err());
    s.record_values(0.2, &[3, 2, 1], &[0.2, 0.1, 0.0]).unwrap();
    assert_eq!(s.origin_series(0).unwrap().len(), 2);
    assert!(s.origin_series(1).is_none());
}

#[test]
fn nothing_tracked_or_nothing_to_fit_gives_none() {
    // A pulse band that holds no particle at the first sample.
    let mut s = AxialSampler::new(Tracked::Pulse { lo: 1.0, hi: 2.0 }, 1, 3);
    for k in 0..20 {
        s.record_values(k as f64, &[0, 1], &[0.1 * k as f64, -0.1 * k as f64]).unwrap();
    }
    assert!(s.tracked_ids().is_empty());
    assert!(s.diffusion(false, 0.0, 10.0).is_none());
    assert!(s.diffusion(true, 0.0, 10.0).is_none());
    assert!(s.mean_velocity(0.0, 10.0).is_none());
    assert!(AxialSampler::new(Tracked::All, 1, 1).origin_series(0).is_none());
    // The confined fit refuses what it cannot fit.
    let (l, a, b) = (0.152, 0.026, 0.126);
    let pts: Vec<(f64, f64)> = (1..50).map(|k| (k as f64, confined_msd(D, k as f64, a, b, l))).collect();
    let d = fit_confined(&pts, a, b, l, 1e-9, 1e-3).unwrap();
    assert!((d - D).abs() < 1e-3 * D, "{d}");
    assert!(fit_confined(&[], a, b, l, 1e-9, 1e-3).is_none(), "no points");
    assert!(fit_confined(&pts, b, a, l, 1e-9, 1e-3).is_none(), "a > b");
    assert!(fit_confined(&pts, a, b, l, 0.0, 1e-3).is_none(), "d_lo = 0");
    assert!(fit_confined(&pts, a, b, l, 1e-3, 1e-9).is_none(), "d_lo > d_hi");
    assert!(fit_confined(&pts, a, b, l, 1e-4, 1e-3).is_none(), "the minimum below the bracket");
    assert!(fit_confined(&[(1.0, f64::NAN)], a, b, l, 1e-9, 1e-3).is_none(), "a NaN point");
}

mod drift_walk {
    //! The bed's drift read as a random walk: synthetic drifts with a known diffusion
    //! coefficient and velocity autocorrelation time, a steady drift, and the counting of
    //! its changes of sense.

    use drumdem::dispersion::{DriftIncrements, Sample, drift_increments, drift_sense, fit_drift_walk};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// The replica scatter (one standard deviation) of D / D_true that the docs quote for
    /// three runs of 300 s: `fit_drift_walk`'s docs and docs/reproduction.md.
    const SD_AT_TAU_1: f64 = 0.145;
    const SD_AT_TAU_3: f64 = 0.21;

    const WINDOWS: [f64; 8] = [0.02, 0.05, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0];

    /// ⟨Δz⟩ sampled every `dt` for `t_end`, its velocity an Ornstein–Uhlenbeck process with
    /// autocorrelation time `tau` and ⟨U²⟩ = d / tau (exact update), positions by the
    /// trapezoidal rule.
    fn ou_drift(d: f64, tau: f64, dt: f64, t_end: f64, seed: u64) -> Vec<Sample> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sigma = (d / tau).sqrt();
        let a = (-dt / tau).exp();
        let kick = Normal::new(0.0, sigma * (1.0 - a * a).sqrt()).unwrap();
        let mut u = Normal::new(0.0, sigma).unwrap().sample(&mut rng);
        let mut x = 0.0;
        let n = (t_end / dt).round() as usize;
        let mut out = Vec::with_capacity(n + 1);
        for k in 0..=n {
            out.push(Sample { t: k as f64 * dt, mean: x, msd: 0.0, corrected: 0.0 });
            let u_next = a * u + kick.sample(&mut rng);
            x += 0.5 * (u + u_next) * dt;
            u = u_next;
        }
        out
    }

    fn curve(series: &[&[Sample]]) -> Vec<DriftIncrements> {
        WINDOWS.iter().filter_map(|&w| drift_increments(series, w)).collect()
    }

    #[test]
    fn an_ou_drift_gives_back_its_diffusion_coefficient_and_correlation_time() {
        // Three "seeds" of 1000 s each, sampled every 0.01 s as the reproduction samples.
        let (d, tau) = (1.0e-6, 0.5);
        for base in [1u64, 10, 20] {
            let runs: Vec<Vec<Sample>> = (0..3).map(|k| ou_drift(d, tau, 0.01, 1000.0, base + k)).collect();
            let refs: Vec<&[Sample]> = runs.iter().map(Vec::as_slice).collect();
            let fit = fit_drift_walk(&curve(&refs)).expect("a fit");
            println!("seeds {base}..: D = {:.3e}, tau = {:.3} s, resolved {}", fit.d(), fit.tau, fit.tau_resolved);
            assert!((fit.d() / d - 1.0).abs() < 0.15, "D {:.3e} against {d:.1e}", fit.d());
            assert!((fit.tau / tau - 1.0).abs() < 0.3, "tau {:.3} against {tau}", fit.tau);
            assert!(fit.tau_resolved);
            assert!(fit.d_fast < 0.1 * d, "no fast part was put in: {:.2e}", fit.d_fast);
            assert!(fit.rms_relative_residual < 0.2);
        }
    }

    #[test]
    fn three_runs_of_300_s_give_d_within_the_replica_scatter() {
        // The campaign's case: three seeds of 300 s, windows 0.1–100 s with at least 5
        // windows each. Over 200 replicas of an OU drift the fitted D is unbiased (within
        // three standard errors of the mean: 3 % at τ = 1 s, 4.5 % at 3 s) and scatters by
        // the figure fit_drift_walk's docs and docs/reproduction.md give, to within three
        // standard errors of a standard deviation from 200 draws (about 15 %, by normal
        // theory; the ratios are somewhat skewed, and the seeds fixed).
        let (d, reps) = (2e-7, 200u64);
        for (tau, documented_sd) in [(1.0, SD_AT_TAU_1), (3.0, SD_AT_TAU_3)] {
            let ratios: Vec<f64> = (0..reps)
                .filter_map(|rep| {
                    let runs: Vec<Vec<Sample>> =
                        (0..3).map(|k| ou_drift(d, tau, 0.01, 300.0, 1000 * rep + k)).collect();
                    let refs: Vec<&[Sample]> = runs.iter().map(Vec::as_slice).collect();
                    let points: Vec<DriftIncrements> = [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0]
                        .iter()
                        .filter_map(|&w| drift_increments(&refs, w))
                        .filter(|v| v.count >= 5)
                        .collect();
                    fit_drift_walk(&points).map(|f| f.d() / d)
                })
                .collect();
            assert_eq!(ratios.len() as u64, reps, "every replica fits");
            let n = ratios.len() as f64;
            let mean = ratios.iter().sum::<f64>() / n;
            let sd = (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            println!("tau = {tau} s: D / D_true over {reps} replicas: mean {mean:.4}, sd {sd:.4}");
            assert!((mean - 1.0).abs() < 3.0 * sd / n.sqrt(), "tau = {tau} s: biased, mean {mean:.4} (sd {sd:.4})");
            let sd_tolerance = 3.0 / (2.0 * (n - 1.0)).sqrt();
            assert!(
                (sd / documented_sd - 1.0).abs() < sd_tolerance,
                "tau = {tau} s: scatter {sd:.4} is not the documented {documented_sd}"
            );
        }
    }

    #[test]
    fn fast_rattle_and_slow_drift_are_told_apart() {
        // A fast, white part (D 3e-8) and a slow OU part (D 1.5e-7, tau 3 s), three runs
        // of 3000 s: the parts and tau come back, and D at the longest windows is their sum.
        let (d_fast, d_slow, tau) = (3e-8, 1.5e-7, 3.0);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let white = Normal::new(0.0, (2.0 * d_fast * 0.01f64).sqrt()).unwrap();
        let runs: Vec<Vec<Sample>> = (0..3)
            .map(|k| {
                let mut s = ou_drift(d_slow, tau, 0.01, 3000.0, 100 + k);
                let mut x = 0.0;
                for p in &mut s {
                    p.mean += x;
                    x += white.sample(&mut rng);
                }
                s
            })
            .collect();
        let refs: Vec<&[Sample]> = runs.iter().map(Vec::as_slice).collect();
        let fit = fit_drift_walk(&curve(&refs)).expect("a fit");
        println!("{fit:?}");
        assert!((fit.d() / (d_fast + d_slow) - 1.0).abs() < 0.15, "D {:.3e}", fit.d());
        assert!((fit.d_fast / d_fast - 1.0).abs() < 0.25, "D_fast {:.3e}", fit.d_fast);
        assert!((fit.tau / tau - 1.0).abs() < 0.3, "tau {:.3}", fit.tau);
        assert!(fit.tau_resolved);
    }

    #[test]
    fn a_steady_drift_is_not_a_random_walk() {
        // X = u t: V(w) = u² w² exactly, and the fit puts τ beyond every window.
        let u = 2e-4;
        let s: Vec<Sample> = (0..=30_000)
            .map(|k| Sample { t: k as f64 * 0.01, mean: u * k as f64 * 0.01, ..Default::default() })
            .collect();
        let v = drift_increments(&[&s], 10.0).unwrap();
        assert_eq!(v.count, 30);
        assert!((v.mean_square / (u * u * 100.0) - 1.0).abs() < 1e-9);
        let fit = fit_drift_walk(&curve(&[&s])).unwrap();
        assert!(!fit.tau_resolved, "tau {} s", fit.tau);
        assert!(fit.tau > 30.0);
    }

    #[test]
    fn windows_that_do_not_fit_give_none() {
        let s: Vec<Sample> = (0..=100).map(|k| Sample { t: k as f64 * 0.01, ..Default::default() }).collect();
        assert!(drift_increments(&[&s], 2.0).is_none());
        assert!(drift_increments(&[&s], 0.0).is_none());
        assert!(drift_increments(&[&s], f64::NAN).is_none());
        assert!(drift_increments(&[], 0.1).is_none());
        // Windows finer than the samples are refused at once (1e-10 s ran 2^31 windows and
        // wrapped the counter); one window per sampling interval is the finest.
        assert!(drift_increments(&[&s], 1e-10).is_none());
        assert!(drift_increments(&[&s], 0.009).is_none());
        assert_eq!(drift_increments(&[&s], 0.01).map(|v| v.count), Some(100));
        // A flat drift has V = 0 everywhere: nothing to fit.
        assert!(fit_drift_walk(&curve(&[&s])).is_none());
    }

    #[test]
    fn changes_of_sense_are_counted_with_hysteresis() {
        // Three periods of a 5 mm sine, with 0.2 mm of fast jitter on top: six turning
        // points and five changes of sign at h = 1 mm; the jitter counts nothing.
        let s: Vec<Sample> = (0..=30_000)
            .map(|k| {
                let t = k as f64 * 0.01;
                let x = 5e-3 * (2.0 * std::f64::consts::PI * t / 100.0).sin() + 2e-4 * (7.3 * t).sin();
                Sample { t, mean: x, ..Default::default() }
            })
            .collect();
        let c = drift_sense(&s, 1e-3);
        assert_eq!((c.reversals, c.sign_changes), (6, 5));
        // With h below the jitter, the jitter's own turns count too.
        assert!(drift_sense(&s, 1e-5).reversals > 100);
        assert_eq!(drift_sense(&s, 0.0).reversals, 0);
        assert_eq!(drift_sense(&s, f64::NAN).sign_changes, 0);
    }
}

#[test]
fn the_confined_msd_is_free_diffusion_before_the_walls_are_felt() {
    // d t = 1e-13 m²: the series would need 5.6e5 terms; the sum cut at its cap was about
    // 14 % off. The pulse lies 0.026 m (8e4 σ) from the walls: 2 d t exactly.
    let (d, t) = (1e-9, 1e-4);
    let m = confined_msd(d, t, 0.026, 0.126, 0.152);
    assert!((m / (2.0 * d * t) - 1.0).abs() < 1e-12, "{m:e}");
    // A pulse that touches a wall feels it at once: no converged value, NaN.
    assert!(confined_msd(d, t, 0.0, 0.1, 0.152).is_nan());
    // Continuous where the series takes over: just above the cut (1.6e5 terms), the same
    // 2 d t to the 4e-8 its cancellation leaves.
    let t2 = 3e-3;
    let r = confined_msd(d, t2, 0.026, 0.126, 0.152) / (2.0 * d * t2);
    println!("series at d t = 3e-12 m²: {r}");
    assert!((r - 1.0).abs() < 1e-6, "{r}");
}

mod window_scatter {
    //! A run's own error from its consecutive windows, against the scatter of replicas.

    use drumdem::dispersion::{confined_fit_error, confined_msd, fit_confined, fit_line, window_scatter};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// A curve 2 D t plus a random walk growing its variance by `q` per second, sampled every
    /// `dt` from 0 to `t_end`: a stand-in for one run's corrected variance.
    fn noisy_line(d: f64, q: f64, dt: f64, t_end: f64, seed: u64) -> Vec<(f64, f64)> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let kick = Normal::new(0.0, (q * dt).sqrt()).unwrap();
        let n = (t_end / dt).round() as usize;
        let mut y = 0.0;
        (0..=n)
            .map(|k| {
                let p = (k as f64 * dt, y);
                y += 2.0 * d * dt + kick.sample(&mut rng);
                p
            })
            .collect()
    }

    fn half_slope(p: &[(f64, f64)], lo: f64, hi: f64) -> Option<f64> {
        fit_line(p.iter().copied(), lo - 1e-9, hi + 1e-9).map(|f| 0.5 * f.slope)
    }

    #[test]
    fn the_windows_error_is_the_scatter_of_whole_run_fits() {
        // 1000 replicas of a 300 s run cut into ten 30 s windows. The replicas' scatter of the
        // least-squares D over the whole run against the windows' standard error (root mean
        // square over replicas): the same by theory, here to within the sampling (2.3 % for
        // this many replicas; 6 % allowed). Taking the windows' sd itself for the whole run's
        // error (no √windows) would give 0.32.
        let (d, q, reps) = (1.8e-6, 8e-14, 1000u64);
        let (mut whole, mut se2, mut means) = (Vec::new(), 0.0, 0.0);
        for seed in 0..reps {
            let p = noisy_line(d, q, 0.1, 300.0, seed);
            whole.push(half_slope(&p, 0.0, 300.0).unwrap());
            let s = window_scatter(300.0, 30.0, |lo, hi| half_slope(&p, lo, hi)).expect("ten windows");
            assert_eq!(s.windows, 10);
            se2 += s.se * s.se / reps as f64;
            means += s.mean / reps as f64;
        }
        let n = reps as f64;
        let m = whole.iter().sum::<f64>() / n;
        let sd = (whole.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let ratio = sd / se2.sqrt();
        // Theory: the whole run's half-slope has variance 1.2 q / T / 4.
        let theory = (1.2 * q / 300.0 / 4.0).sqrt();
        println!("whole-run sd {sd:.3e} (theory {theory:.3e}), windows' rms se {:.3e}, ratio {ratio:.3}", se2.sqrt());
        assert!((ratio - 1.0).abs() < 0.06, "ratio {ratio:.3}");
        assert!((sd / theory - 1.0).abs() < 0.07, "whole-run sd {sd:.3e} against {theory:.3e}");
        // The windows' mean is unbiased: within three standard errors of the replicas' mean.
        assert!((means - d).abs() < 3.0 * se2.sqrt() / n.sqrt(), "mean {means:.4e}");
        assert!((m - d).abs() < 3.0 * sd / n.sqrt(), "whole-run mean {m:.4e}");
    }

    #[test]
    fn the_windows_statistics_are_the_sample_mean_sd_and_se() {
        // Values 1, 2, 3, 4 in four windows: mean 2.5, sd √(5/3) (n − 1 in the denominator),
        // se sd / 2.
        let s = window_scatter(4.0, 1.0, |lo, _| Some(lo + 1.0)).unwrap();
        assert_eq!((s.windows, s.window, s.mean), (4, 1.0, 2.5));
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15, "sd {}", s.sd);
        assert!((s.se - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15, "se {}", s.se);
    }

    /// The capped pulse of the reproduction: centres between walls a radius in, the pulse
    /// the central 0.1 m of the 0.152 m drum, both shifted by that radius.
    const PULSE: (f64, f64, f64) = (0.026 - 1.5e-3, 0.126 - 1.5e-3, 0.152 - 3e-3);

    /// Replicas of a 240 s confined-pulse MSD (D = 1.8e-6, sampled every second) plus a
    /// random walk whose variance grows at `q(t)` per second: the whole-run confined fits'
    /// scatter over the rms of their estimated se.
    fn confined_replicas(q: impl Fn(f64) -> f64, reps: u64) -> f64 {
        let (d, (a, b, l)) = (1.8e-6, PULSE);
        let (mut fits, mut se2) = (Vec::new(), 0.0);
        for seed in 0..reps {
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
            let unit = Normal::new(0.0, 1.0).unwrap();
            let mut noise = 0.0;
            let p: Vec<(f64, f64)> = (0..=240)
                .map(|k| {
                    let t = k as f64;
                    let y = confined_msd(d, t, a, b, l) + noise;
                    noise += q(t).sqrt() * unit.sample(&mut rng);
                    (t, y)
                })
                .collect();
            let fit = fit_confined(&p, a, b, l, 1e-7, 1e-4).expect("a fit");
            let e = confined_fit_error(&p, fit, a, b, l, 30.0).expect("eight windows");
            assert_eq!(e.windows, 8);
            fits.push(fit);
            se2 += e.se * e.se / reps as f64;
        }
        let n = reps as f64;
        let m = fits.iter().sum::<f64>() / n;
        let sd = (fits.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        println!("fits: mean {m:.4e}, sd {sd:.3e}; rms se {:.3e}", se2.sqrt());
        // The fit is unbiased at this noise: its mean within three standard errors of D.
        assert!((m - d).abs() < 3.0 * sd / n.sqrt(), "fit mean {m:.4e}");
        sd / se2.sqrt()
    }

    #[test]
    fn the_confined_fit_error_is_the_scatter_of_whole_run_fits() {
        // confined_fit_error's docs quote these ratios: 400 replicas, noise of steady
        // strength and noise growing in proportion to t (the same on average over the run).
        // Sampling alone moves the ratio by about 4 %; 12 % allowed. An equal-weight mean of
        // the windows' D (se = sd / √windows) gave 0.74 and 0.51 here: the fit leans on the
        // early windows, where the solution is most sensitive to D, and the late ones scatter.
        let reps = 400;
        for (what, steady) in [("steady", true), ("growing", false)] {
            let ratio = if steady {
                confined_replicas(|_| 2e-12, reps)
            } else {
                confined_replicas(|t| 2e-12 * t / 120.0, reps)
            };
            println!("{what} noise: whole fits' sd / rms se = {ratio:.3}");
            assert!((ratio - 1.0).abs() < 0.12, "{what}: ratio {ratio:.3}");
        }
    }

    #[test]
    fn the_confined_fit_error_follows_its_formula() {
        // The solution plus a continuous ramp of known slope ρ_k in each of three 30 s
        // windows, fitted with the true D: the residual slopes are the ρ_k, so
        // q_k = 30 ρ_k² / 1.2 and Var D = 3/2 Σ_i q_k(i) Δt_i G_i² (G_i the tail sums of
        // f_D / Σ f_D², f_D by the same central difference), evaluated here on its own.
        let (d, (a, b, l)) = (1.8e-6, PULSE);
        let rho = [2e-8, -5e-8, 1e-7];
        let ramp = |t: f64| (0..3).map(|k| rho[k] * (t - 30.0 * k as f64).clamp(0.0, 30.0)).sum::<f64>();
        let p: Vec<(f64, f64)> =
            (0..=90).map(|k| k as f64).map(|t| (t, confined_msd(d, t, a, b, l) + ramp(t))).collect();
        let e = confined_fit_error(&p, d, a, b, l, 30.0).expect("three windows");
        let h = 1e-3 * d;
        let f_d: Vec<f64> = p
            .iter()
            .map(|&(t, _)| (confined_msd(d + h, t, a, b, l) - confined_msd(d - h, t, a, b, l)) / (2.0 * h))
            .collect();
        let norm: f64 = f_d.iter().map(|f| f * f).sum();
        let mut var = 0.0;
        for i in 1..p.len() {
            let g_tail: f64 = f_d[i..].iter().sum::<f64>() / norm;
            let q = 30.0 * rho[(i - 1) / 30].powi(2) / 1.2;
            var += q * (p[i].0 - p[i - 1].0) * g_tail * g_tail;
        }
        let se = (1.5 * var).sqrt();
        assert!((e.se / se - 1.0).abs() < 1e-9, "se {:e} against {se:e}", e.se);
        let rms = (rho.iter().map(|r| (0.5 * r).powi(2)).sum::<f64>() / 3.0).sqrt();
        assert!((e.rms_residual / rms - 1.0).abs() < 1e-6, "rms residual {:e} against {rms:e}", e.rms_residual);
    }

    #[test]
    fn the_confined_fit_error_refuses_bad_input() {
        let (a, b, l) = PULSE;
        let p: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64, confined_msd(1.8e-6, k as f64, a, b, l))).collect();
        let e = confined_fit_error(&p, 1.8e-6, a, b, l, 30.0).expect("three windows");
        assert_eq!(e.windows, 3);
        assert!(e.se < 1e-12 && e.rms_residual < 1e-12, "exact points: {e:?}");
        assert!(confined_fit_error(&p[..80], 1.8e-6, a, b, l, 30.0).is_none(), "two windows");
        for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(confined_fit_error(&p, d, a, b, l, 30.0).is_none(), "d {d}");
        }
        assert!(confined_fit_error(&p, 1.8e-6, b, a, l, 30.0).is_none(), "a pulse inside out");
        let mut unsorted = p.clone();
        unsorted.swap(3, 4);
        assert!(confined_fit_error(&unsorted, 1.8e-6, a, b, l, 30.0).is_none());
        assert!(confined_fit_error(&[], 1.8e-6, a, b, l, 30.0).is_none());
    }

    #[test]
    fn too_few_windows_or_bad_input_give_none() {
        let ok = |_: f64, _: f64| Some(1.0);
        assert!(window_scatter(89.0, 30.0, ok).is_none(), "two whole windows");
        assert_eq!(window_scatter(90.0, 30.0, ok).map(|s| s.windows), Some(3));
        assert_eq!(window_scatter(90.0, 30.0, ok).map(|s| s.sd), Some(0.0));
        for (t, w) in
            [(f64::NAN, 1.0), (10.0, 0.0), (10.0, -1.0), (f64::INFINITY, 1.0), (10.0, f64::NAN), (1e300, 1e-300)]
        {
            assert!(window_scatter(t, w, ok).is_none(), "t_end {t}, w {w}");
        }
        assert!(window_scatter(90.0, 30.0, |lo, _| (lo < 30.0).then_some(1.0)).is_none(), "a window without a value");
        assert!(window_scatter(90.0, 30.0, |lo, _| Some(if lo > 50.0 { f64::NAN } else { 1.0 })).is_none());
        // The windows are consecutive and whole: [0, 30], [30, 60], [60, 90].
        let mut seen = Vec::new();
        window_scatter(100.0, 30.0, |lo, hi| {
            seen.push((lo, hi));
            Some(lo)
        });
        assert_eq!(seen, [(0.0, 30.0), (30.0, 60.0), (60.0, 90.0)]);
    }
}
