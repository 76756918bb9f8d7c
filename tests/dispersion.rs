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
    let mut s = AxialSampler::new(Tracked::All, 100, 8);
    walk(&mut s, 2000, 1000, 0.1, D, 0.0, None, 1);
    let fit = s.diffusion(true, 0.0, 20.0).unwrap();
    println!("D = {:.4e} ± {:.2e} from {} origins (true {D:e})", fit.d, fit.se, fit.origins);
    assert!(fit.origins >= 8 && !fit.se_is_lower_bound);
    assert!((fit.d - D).abs() < 3.0 * fit.se + 0.01 * D, "{fit:?}");
    assert!(fit.se < 0.05 * D);
    // Without drift the raw MSD gives the same D.
    let raw = s.diffusion(false, 0.0, 20.0).unwrap();
    assert!((raw.d - fit.d).abs() < 0.02 * D);
    // A single origin reports its regression error, flagged as a lower bound.
    let one = AxialSampler::new(Tracked::All, 1000, 1);
    let mut one = one;
    walk(&mut one, 2000, 1000, 0.1, D, 0.0, None, 2);
    let f1 = one.diffusion(true, 0.0, 100.0).unwrap();
    assert!(f1.se_is_lower_bound && (f1.d - D).abs() < 0.1 * D, "{f1:?}");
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
    // The mean velocity over a window is the slope of <dz>.
    assert!(s.mean_velocity(0.0, 100.0).unwrap().is_finite());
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
