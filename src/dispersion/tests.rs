//! Unit tests of the dispersion statistics: closed forms of the confined solution, fits on
//! synthetic series.

use super::*;
use crate::simulation::Observer;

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
