//! Reproduces Third et al. (2010): the reference drum with capped ends and with periodic ends
//! for several seeds, warm-up then measurement of axial dispersion.
//!
//! ```text
//! cargo run --release --example reproduce_third2010 -- [--warm S] [--measure S] [--full]
//!       [--seeds 1,2,3] [--threads N] [--dir DIR] [--checkpoint-every S] [--only capped|periodic]
//!       [--quiet] [--log] [--report-only] [--origin-every S] [--tangential explicit|midpoint]
//!       [--dt S] [--allow-large-dt] [--integrator ab3|verlet] [--length M] [--wall-mu MU]
//!       [--cap elastic|total] [--law linear|hertz]
//! ```
//! The study options (issue 35, `scripts/study.sh`) vary one thing of Table 1 each: `--dt`
//! the time step (s, default 1e-5; one that gives fewer than 30 steps per collision needs
//! `--allow-large-dt`), `--integrator` Adams–Bashforth 3 (default) or velocity Verlet (which
//! takes the explicit tangential update, the consistent one for it), `--length` the periodic
//! cell's length (m, default 0.152; the fill scales with it, 11 220 · L / 0.152 particles on
//! the paper's cross-section; periodic runs only), `--wall-mu` the shell's friction
//! coefficient (default μ = 0.7, the particles'), `--cap` the Coulomb limit (`elastic`,
//! μ k_n δ_n, the paper's; `total`, μ F_n with the damped normal force) and `--law hertz`
//! Hertz–Mindlin with the materials of `peers/liggghts/props_hertz.in` (E = 5e6 Pa, ν = 0.3,
//! e = 0.6, μ = 0.7).
//! `--tangential` picks the law's tangential-spring update ([`TangentialUpdate`]): `explicit`
//! (the default here: LAMMPS' first-order update, the one the campaign's checkpoints began
//! with, so that they restore and continue with the same scheme) or `midpoint` (the
//! second-order update, the default of `LinearSpringDashpot::table1`). It is printed on the first line of
//! `results.txt`; a checkpoint written with one scheme refuses to restore under the other.
//! `--origin-every S` spaces the 10 time origins of the dispersion statistics S seconds apart
//! (default: a tenth of the measurement); the campaign of `scripts/campaign.sh` uses 3 s for
//! every run, the spacing the first 30 s runs began with.
//! `--report-only` restores each run's checkpoint and reports what has been measured so far,
//! without advancing it (for long runs in progress).
//! On a terminal a progress bar shows the simulated time, the rate and the remaining wall
//! time; `--quiet` prints only the results, and `--log` adds one line per checkpoint (the
//! simulated time, and the wall and CPU seconds of this invocation) even with `--quiet`.
//! The report adds, for the periodic seeds, the drift at 100, 200 and 300 s, the mean bed
//! velocity over 120–124 s, how often the drift changed sense, the mean of their corrected
//! D_ax, and the drift read as a random walk (`drift_increments.csv`; see
//! `drumdem::dispersion::fit_drift_walk`).
//! Defaults (0.2 s + 0.3 s) show the pipeline in a few minutes; `--full` runs the paper's
//! 20 s + 300 s. Each run lives in `DIR/<ends>_seed<k>/`: it writes `run.ckpt` every
//! `--checkpoint-every` simulated seconds (default 1 s) and, when started again, resumes from
//! it, bitwise identically to an uninterrupted run. At the end of each run it writes
//! `series.csv` (t, ⟨Δz⟩, ⟨Δz²⟩, corrected variance), and at the end of all runs the three
//! figures of the paper (`fig1_msd.svg`, and `fig1_msd_<run>.svg` for further periodic seeds,
//! `fig2_mean_capped_vs_periodic.svg`,
//! `fig3_mean_seeds.svg`), the capped pulse's MSD with the confined-diffusion fit
//! (`fig4_capped_msd.svg`) and `results.txt`.

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;
#[path = "common/plot.rs"]
mod plot;

use std::path::{Path, PathBuf};
use std::time::Instant;

use drumdem::contact::{CoulombCap, TangentialUpdate};
use drumdem::dispersion::{
    AxialSampler, DriftIncrements, DriftWalk, FitError, Sample, Tracked, confined_fit_error, confined_msd,
    drift_increments, drift_sense, fit_confined, fit_drift_walk, fit_line, window_scatter, write_csv,
};
use drumdem::prelude::*;
use drumdem::simulation::Progress;
use drumdem::{ContactLaw, Ends, Geometry, Integrator, Observer};
use plotters::prelude::*;

const D_PAPER: f64 = 1.8e-6;
const PULSE: (f64, f64) = (0.026, 0.126);

/// The sampler, silent until the measurement starts.
struct Measure {
    start: f64,
    sampler: AxialSampler,
}

impl Observer for Measure {
    fn observe(&mut self, f: &Frame<'_>) {
        if f.time >= self.start - 0.5 * f.dt {
            self.sampler.record(f.time - self.start, f.particles);
        }
    }
    fn save(&self) -> Option<Vec<u8>> {
        self.sampler.save()
    }
    fn load(&mut self, b: &[u8]) -> drumdem::Result<()> {
        self.sampler.load(b)
    }
}

struct Opts {
    warm: f64,
    measure: f64,
    seeds: Vec<u64>,
    threads: usize,
    dir: PathBuf,
    every: f64,
    only: Option<String>,
    quiet: bool,
    /// Print one line per checkpoint (time, wall and CPU seconds), even with `quiet`.
    log: bool,
    report_only: bool,
    /// Spacing of the time origins (s); `None`: a tenth of the measurement.
    origin_every: Option<f64>,
    /// The law's tangential update.
    tangential: TangentialUpdate,
    /// The time step, s.
    dt: f64,
    allow_large_dt: bool,
    verlet: bool,
    /// Drum (periodic cell) length, m.
    length: f64,
    /// The shell's friction coefficient (`None`: the particles' μ).
    wall_mu: Option<f64>,
    cap: CoulombCap,
    hertz: bool,
}

/// The drum of Table 1 at the run's length.
const L_PAPER: f64 = 0.152;

/// Speeds of the top 10 % of the bed (the flowing layer) at the end of a run, m/s.
struct SurfaceSpeed {
    mean: f64,
    p90: f64,
    max: f64,
}

struct Outcome {
    label: String,
    /// Mean radius of the tracked particles, m (the capped pulse's centres stay this far
    /// from the end plates, on average).
    tracked_radius: f64,
    surface_speed: SurfaceSpeed,
    series: Vec<Sample>,
    sampler: AxialSampler,
    wall: f64,
    /// The run's time step, s, and particle count.
    dt: f64,
    particles: usize,
}

fn run<E: Ends>(o: &Opts, seed: u64) -> Result<Outcome, Box<dyn std::error::Error>>
where
    Drum<E>: Geometry,
{
    let label = format!("{}_seed{seed}", E::NAME);
    let dir = o.dir.join(&label);
    let ckpt = dir.join("run.ckpt");
    // A report of nothing would write empty series and "n/a" results over any there (and
    // the refusal creates no directory).
    if o.report_only && !ckpt.exists() {
        return Err(format!("{label}: --report-only, but there is no checkpoint {}", ckpt.display()).into());
    }
    cli::out_dir("--dir", &dir)?;
    let drum = Drum::<E> { length: o.length, ..Drum::<E>::table1() };
    let count = (Fill::table1().count as f64 * o.length / L_PAPER).round() as usize;
    let base = SimulationBuilder::table1(drum).fill(Fill::lattice(count)).dt(o.dt).seed(seed).threads(o.threads);
    let base = if o.allow_large_dt { base.allow_large_dt() } else { base };
    if o.hertz {
        let glass = Material::new("soft glass (peers/liggghts/props_hertz.in)", 5e6, 0.3, 0.6, 0.7);
        let law = HertzMindlin::mixed(&glass, &glass)?.with_tangential(o.tangential);
        let wall = match o.wall_mu {
            None => law,
            Some(mu) => {
                HertzMindlin::new(law.effective_youngs_modulus(), law.effective_shear_modulus(), law.restitution(), mu)
                    .with_tangential(o.tangential)
            }
        };
        let b = base.law(law).wall_law(wall);
        if o.verlet {
            measure_run(o, &label, b.integrator(VelocityVerlet::new()).build()?)
        } else {
            measure_run(o, &label, b.build()?)
        }
    } else {
        let law = LinearSpringDashpot { cap: o.cap, ..LinearSpringDashpot::table1().with_tangential(o.tangential) };
        let wall = LinearSpringDashpot { mu: o.wall_mu.unwrap_or(law.mu), ..law };
        let b = base.law(law).wall_law(wall);
        if o.verlet {
            measure_run(o, &label, b.integrator(VelocityVerlet::new()).build()?)
        } else {
            measure_run(o, &label, b.build()?)
        }
    }
}

/// The run of [`run`] once its simulation is built: attach the sampler, resume, advance with
/// checkpoints, and read out.
fn measure_run<L: ContactLaw, E: Ends, I: Integrator>(
    o: &Opts,
    label: &str,
    mut sim: Simulation<L, Drum<E>, I>,
) -> Result<Outcome, Box<dyn std::error::Error>>
where
    Drum<E>: Geometry,
{
    let label = label.to_string();
    let dir = o.dir.join(&label);
    let ckpt = dir.join("run.ckpt");
    let tracked = if E::PERIODIC { Tracked::All } else { Tracked::Pulse { lo: PULSE.0, hi: PULSE.1 } };
    let sample_every = (0.01 / sim.dt()).round() as u64; // 0.01 s
    // 10 origins, a tenth of the measurement apart unless --origin-every says otherwise.
    let origin_every = (o.origin_every.unwrap_or(o.measure / 10.0).max(0.01) / 0.01).round() as usize;
    let id =
        sim.attach(sample_every, Measure { start: o.warm, sampler: AxialSampler::new(tracked, origin_every, 10) })?;
    if ckpt.exists() {
        sim.restore_checkpoint(&ckpt)?;
        println!("{label}: resumed from {} at t = {:.3} s", ckpt.display(), sim.time());
    }
    let total = o.warm + o.measure;
    // A checkpoint past this run's end would be reported as if it were this run (and its
    // series written over the longer one): refuse it, naming what would fit.
    if sim.time() > total + 0.5 * sim.dt() {
        return Err(format!(
            "{label}: the checkpoint {} is at t = {:.3} s, past this run's end (warm-up {} s + measurement {} s = {total} s); \
             pass --measure {} or more, or another --dir",
            ckpt.display(),
            sim.time(),
            o.warm,
            o.measure,
            sim.time() - o.warm
        )
        .into());
    }
    let t0 = Instant::now();
    // The library's progress lines on stderr every 10 s of wall time (not with --quiet).
    let mut progress = Progress::new(total).label(label.clone()).every(10.0);
    while !o.report_only && sim.time() < total - 0.5 * sim.dt() {
        // Advance to the next checkpoint in slices small enough for a live progress bar.
        let target = (sim.time() + o.every).min(total);
        while sim.time() < target - 0.5 * sim.dt() {
            // At least one step per slice, so that rounding can never stall the loop.
            sim.run_for((target - sim.time()).min(0.01).max(sim.dt()))?;
            if let Some(line) = progress.line_due(sim.time(), sim.steps(), sim.particles().len())
                && !o.quiet
            {
                eprintln!("{line}");
            }
        }
        sim.save_checkpoint(&ckpt)?;
        let line = format!(
            "{label}: t = {:.2} / {total:.2} s, bed angle {:.1} deg (centroid; free surface {}), {:.0} s wall and {} CPU so far, checkpoint saved",
            sim.time(),
            drumdem::measure::bed_angle_degrees(sim.particles()),
            drumdem::measure::free_surface_angle_degrees(sim.particles())
                .map_or("n/a".into(), |a| format!("{a:.1} deg")),
            t0.elapsed().as_secs_f64(),
            cpu_seconds().map_or("n/a s".into(), |c| format!("{c:.0} s")),
        );
        if !o.quiet || o.log {
            println!("{line}");
        }
    }
    let sampler = sim.observer::<Measure>(id).expect("measure observer").sampler.clone();
    let series = sampler.origin_series(0).map(<[Sample]>::to_vec).unwrap_or_default();
    write_csv(dir.join("series.csv"), &series)?;
    let tracked_radius = {
        let p = sim.particles();
        let ids = sampler.tracked_ids();
        let sum: f64 = ids.iter().filter_map(|&id| p.index_of(id)).map(|i| p.radii()[i]).sum();
        sum / ids.len().max(1) as f64
    };
    let layer = drumdem::measure::surface_layer_speeds(sim.particles(), 0.1);
    let pct = |q: f64| layer.get(((layer.len() as f64 - 1.0) * q).round() as usize).copied().unwrap_or(0.0);
    let surface_speed =
        SurfaceSpeed { mean: layer.iter().sum::<f64>() / layer.len().max(1) as f64, p90: pct(0.9), max: pct(1.0) };
    Ok(Outcome {
        label,
        tracked_radius,
        surface_speed,
        series,
        sampler,
        wall: t0.elapsed().as_secs_f64(),
        dt: sim.dt(),
        particles: sim.particles().len(),
    })
}

/// The study options that differ from Table 1, for the report's first line (empty for the
/// paper's scene, so that its report reads as before).
fn study_settings(o: &Opts) -> String {
    let mut s = String::new();
    if o.hertz {
        s.push_str(", law Hertz-Mindlin (E 5e6 Pa, nu 0.3, e 0.6, mu 0.7)");
    }
    if o.verlet {
        s.push_str(", integrator velocity Verlet");
    }
    if o.length != L_PAPER {
        s.push_str(&format!(", periodic cell L = {} m", cli::show(o.length)));
    }
    if let Some(mu) = o.wall_mu {
        s.push_str(&format!(", shell friction mu_w = {}", cli::show(mu)));
    }
    if o.cap == CoulombCap::TotalNormal {
        s.push_str(", Coulomb limit mu F_n (total normal force)");
    }
    s
}

/// A named line of (t, y) points in one colour.
type Curve = (String, Vec<(f64, f64)>, RGBColor);

/// Renders the chart into memory, then writes it atomically (complete or absent).
fn chart(path: &Path, title: &str, y_label: &str, curves: &[Curve]) -> Result<(), Box<dyn std::error::Error>> {
    let mut svg = String::new();
    draw_chart(&mut svg, title, y_label, curves)?;
    drumdem::fs::write_atomic(path, svg.as_bytes())?;
    Ok(())
}

fn draw_chart(
    svg: &mut String,
    title: &str,
    y_label: &str,
    curves: &[Curve],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::with_string(svg, (760, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let xmax = curves.iter().flat_map(|c| c.1.iter().map(|p| p.0)).fold(1e-9, f64::max);
    let (ymin, ymax) =
        curves.iter().flat_map(|c| c.1.iter().map(|p| p.1)).fold((0.0f64, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    let pad = 0.05 * (ymax - ymin).max(1e-12);
    let mut ch = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..xmax, (ymin - pad)..(ymax + pad))?;
    ch.configure_mesh().x_desc("t (s)").y_desc(y_label).y_label_formatter(&plot::tick_label).draw()?;
    for (name, pts, c) in curves {
        let c = *c;
        ch.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
    }
    ch.configure_series_labels().border_style(BLACK).background_style(WHITE).draw()?;
    root.present()?;
    Ok(())
}

/// CPU time of this process so far, s: the sum over its threads of the time on a CPU
/// (`/proc/self/task/*/schedstat`, nanoseconds; Linux only, `None` elsewhere).
fn cpu_seconds() -> Option<f64> {
    let mut ns = 0u64;
    for t in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok()?;
        ns += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// The complementary error function (Numerical Recipes' Chebyshev fit, relative error
/// below 1.2e-7), for the chance of a drift as large as the paper's.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let c = [
        -1.26551223,
        1.00002368,
        0.37409196,
        0.09678418,
        -0.18628806,
        0.27886807,
        -1.13520398,
        1.48851587,
        -0.82215223,
        0.17087277,
    ];
    let poly = c.iter().rev().fold(0.0, |acc, &k| acc * t + k);
    let r = t * (-z * z + poly).exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// The sample of a series nearest to `t`, if the series reaches `t` (to half a sample).
fn sample_at(series: &[Sample], t: f64) -> Option<Sample> {
    let last = series.last()?;
    if last.t + 0.005 < t {
        return None;
    }
    series.iter().min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs())).copied()
}

/// Windows of the drift's increment variance (s).
const DRIFT_WINDOWS: [f64; 7] = [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0];
/// Fewest windows for a point of V(w) (its relative error is about √(2/count): 63 % at 5).
const MIN_WINDOWS: usize = 5;
/// Hysteresis for counting the drift's changes of sense: a third of a particle diameter, m.
const SENSE_H: f64 = 1e-3;

/// The "what drives the drift" part of the report: the drift ⟨Δz⟩(t) of each periodic seed
/// read as a random walk (increments over windows, pooled over the seeds and per time half),
/// the chance of the paper's 0.04 m at 300 s, and the MSD inflation it predicts.
fn drift_report(periodic: &[Outcome], d_ax: Option<f64>, dir: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let mut r = String::new();
    let all: Vec<&[Sample]> = periodic.iter().map(|p| p.series.as_slice()).collect();
    if all.iter().all(|s| s.is_empty()) {
        return Ok(r);
    }
    let lengths: Vec<String> = all.iter().map(|s| format!("{:.0} s", s.last().map_or(0.0, |l| l.t))).collect();
    let curve = |series: &[&[Sample]]| -> Vec<DriftIncrements> {
        DRIFT_WINDOWS.iter().filter_map(|&w| drift_increments(series, w)).filter(|v| v.count >= MIN_WINDOWS).collect()
    };
    let pooled = curve(&all);
    let mut csv = String::from("window_s,mean_square_m2,windows,d_window_m2_per_s\n");
    for v in &pooled {
        csv.push_str(&format!("{},{:e},{},{:e}\n", v.window, v.mean_square, v.count, v.mean_square / (2.0 * v.window)));
    }
    drumdem::fs::write_atomic(dir.join("drift_increments.csv"), csv.as_bytes())?;
    r.push_str(&format!(
        "drift as a random walk ({} periodic seeds, {} of measurement; V(w) = <(X(t+w) - X(t))²> of X = <dz> over consecutive windows, pooled): {}\n",
        periodic.len(),
        lengths.join(", "),
        pooled
            .iter()
            .map(|v| format!("w = {} s: V/(2w) = {:.2e} m²/s ({} windows)", v.window, v.mean_square / (2.0 * v.window), v.count))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    let describe = |name: &str, fit: Option<DriftWalk>| match fit {
        Some(f) => format!(
            "{name}: D_bulk = {:.2e} m²/s, velocity autocorrelation time {:.2} s{} (rms relative residual {:.2}; fast part {:.1e}, slow part {:.1e} m²/s)",
            f.d(),
            f.tau,
            if f.tau_resolved { "" } else { " (not resolved by these windows)" },
            f.rms_relative_residual,
            f.d_fast,
            f.d_slow
        ),
        None => format!("{name}: n/a"),
    };
    let pooled_fit = fit_drift_walk(&pooled);
    let mut parts = vec![describe("all seeds", pooled_fit)];
    for p in periodic {
        parts.push(describe(&p.label, fit_drift_walk(&curve(&[p.series.as_slice()]))));
    }
    // Time windows: the first and the second half of every run, each its own series.
    let halves: [Vec<&[Sample]>; 2] = [0, 1].map(|h| {
        all.iter()
            .map(|s| {
                let cut = s.partition_point(|x| x.t < 0.5 * s.last().map_or(0.0, |l| l.t));
                if h == 0 { &s[..cut] } else { &s[cut..] }
            })
            .collect()
    });
    parts.push(describe("first halves", fit_drift_walk(&curve(&halves[0]))));
    parts.push(describe("second halves", fit_drift_walk(&curve(&halves[1]))));
    r.push_str(&format!("drift walk fits: {}\n", parts.join("; ")));
    if let (Some(f), Some(d_ax)) = (pooled_fit, d_ax) {
        let t = 300.0;
        let var = f.variance(t);
        let p_paper = erfc(0.04 / (2.0 * var).sqrt());
        let inflation = |q: f64| 1.0 + q * var / (2.0 * d_ax * t);
        r.push_str(&format!(
            "prediction at 300 s from D_bulk = {:.2e} m²/s{}: rms drift {:.1} mm; chance of |<dz>| >= 0.04 m for one seed {:.1e}, for at least one of three {:.1e} (the paper saw it in one of its seeds); MSD / corrected variance expected {:.3}, 10–90 % range over seeds {:.3}–{:.3} (with the periodic seeds' corrected D_ax = {d_ax:.3e})\n",
            f.d(),
            if f.tau_resolved {
                " (the fit's own scatter for three 300 s runs of an OU drift is ±15–21 %, more for shorter runs: tests/suite/dispersion.rs)"
            } else {
                " (the correlation time is not resolved by these windows: D_bulk is only a bound)"
            },
            var.sqrt() * 1e3,
            p_paper,
            1.0 - (1.0 - p_paper).powi(3),
            inflation(1.0),
            inflation(0.0158),
            inflation(2.706),
        ));
    }
    Ok(r)
}

/// Longest window of the capped pulse's straight-line fit, s (the plates lower the slope of
/// the MSD by about 0.15 % over 0–30 s, which the report prints, and 4.5 % over 0–100 s,
/// for D = 1.8e-6 m²/s and the pulse's mean radius of 1.5 mm).
const LINEAR_WINDOW: f64 = 30.0;

/// Length of the consecutive windows that give each run its own error of D_ax, s: long
/// against the drift's velocity autocorrelation time (about 1 s), ten of them in 300 s.
const ERROR_WINDOW: f64 = 30.0;

/// Half the slope of origin 0's corrected variance over `lo..=hi` s: D_ax of a window.
fn corrected_half_slope(series: &[Sample], lo: f64, hi: f64) -> Option<f64> {
    fit_line(series.iter().map(|s| (s.t, s.corrected)), lo - 0.005, hi + 0.005).map(|f| 0.5 * f.slope)
}

/// The capped pulse's confined-diffusion fit. A centre reflects a radius from each plate, so
/// the centres diffuse in [r̄, L − r̄] (r̄ the pulse's mean radius): the pulse and the length
/// in the fit are shifted and shortened by it. With the plates at 0 and L the fit comes out
/// about 1.5 % lower (a synthetic check: points of D = 1.8e-6 in the shortened interval
/// fitted so give 1.774e-6).
struct CappedFit<'a> {
    run: &'a Outcome,
    points: Vec<(f64, f64)>,
    /// The pulse and the interval its centres move in: (a, b, l), m.
    geometry: (f64, f64, f64),
    /// D over the whole measurement, m²/s.
    d: Option<f64>,
    /// D with the plates at 0 and L (the radius ignored), m²/s.
    at_walls: Option<f64>,
}

impl<'a> CappedFit<'a> {
    fn new(run: &'a Outcome, length: f64) -> Self {
        let points: Vec<(f64, f64)> = run.series.iter().map(|s| (s.t, s.msd)).collect();
        let r = run.tracked_radius;
        let geometry = (PULSE.0 - r, PULSE.1 - r, length - 2.0 * r);
        let at_walls = fit_confined(&points, PULSE.0, PULSE.1, length, 1e-9, 1e-3);
        let mut f = CappedFit { run, points, geometry, d: None, at_walls };
        f.d = f.fit_until(f64::INFINITY);
        f
    }

    /// D from the points up to `hi` (s).
    fn fit_until(&self, hi: f64) -> Option<f64> {
        let p: Vec<(f64, f64)> = self.points.iter().copied().filter(|q| q.0 <= hi + 0.005).collect();
        let (a, b, l) = self.geometry;
        fit_confined(&p, a, b, l, 1e-9, 1e-3)
    }

    /// The fit's own error from the run's windows ([`confined_fit_error`]).
    fn error(&self) -> Option<FitError> {
        let (a, b, l) = self.geometry;
        confined_fit_error(&self.points, self.d?, a, b, l, ERROR_WINDOW)
    }

    /// Half the slope of the confined solution with `d` over 0–`w` s, over `d`: what the
    /// plates alone do to a straight-line fit of that window.
    fn linear_bias(&self, d: f64, w: f64) -> Option<f64> {
        let (a, b, l) = self.geometry;
        let f = fit_line(self.points.iter().map(|&(t, _)| (t, confined_msd(d, t, a, b, l))), 0.0, w)?;
        Some(0.5 * f.slope / d)
    }
}

/// Each run's own error of D_ax from its consecutive windows, and the capped run against the
/// periodic seeds' mean by the whole-curve fits with those errors (the seeds' sd, from three
/// values, is itself uncertain by about ±50 %; one run's error from n windows by about
/// 1/√(2(n − 1))).
fn own_errors(capped: Option<&CappedFit<'_>>, periodic: &[Outcome]) -> String {
    let mut parts = Vec::new();
    let capped_error = capped.and_then(CappedFit::error);
    if let (Some(f), Some(e)) = (capped, &capped_error) {
        parts.push(format!(
            "{} confined fit: se {:.1e} m²/s from {} windows of {:.0} s (their half-slopes stray from the fitted solution's by {:.1e} m²/s rms)",
            f.run.label, e.se, e.windows, e.window, e.rms_residual
        ));
    }
    // Per seed: origin 0's whole-curve fit and its error from the windows, scaled from the
    // windows' span to the fit's (a line's slope error goes as 1/√length).
    let mut seeds = Vec::new();
    let mut missing = Vec::new();
    for p in periodic {
        let m = measured(p);
        let whole = corrected_half_slope(&p.series, 0.0, m);
        let w = window_scatter(m, ERROR_WINDOW, |lo, hi| corrected_half_slope(&p.series, lo, hi));
        match (whole, w) {
            (Some(d), Some(w)) => {
                let se = w.se * (w.windows as f64 * w.window / m).sqrt();
                parts.push(format!(
                    "{} whole-curve fit: se {se:.1e} m²/s from {} windows of {:.0} s (their D: mean {:.3e}, sd {:.1e} m²/s)",
                    p.label, w.windows, w.window, w.mean, w.sd
                ));
                seeds.push((d, se));
            }
            _ => missing.push(p.label.clone()),
        }
    }
    if parts.is_empty() {
        return String::new();
    }
    let mut r = format!("own errors of D_ax from consecutive windows: {}\n", parts.join("; "));
    let capped_d = capped.and_then(|f| f.d);
    match (capped_d, &capped_error) {
        (Some(c), Some(ce)) if missing.is_empty() && seeds.len() >= 2 => {
            let n = seeds.len() as f64;
            let (mean, sd) = mean_sd(&seeds.iter().map(|s| s.0).collect::<Vec<_>>());
            let mean_se = seeds.iter().map(|s| s.1 * s.1).sum::<f64>().sqrt() / n;
            let combined = (ce.se * ce.se + mean_se * mean_se).sqrt();
            r.push_str(&format!(
                "capped against the periodic seeds (whole-curve fits, errors from the windows): capped {c:.3e} m²/s (± {:.1e}), periodic mean {mean:.3e} m²/s (± {mean_se:.1e}; the seeds' sd / √{} gives {:.1e}); difference {:+.2e} ± {combined:.1e} m²/s, {:.1} standard errors\n",
                ce.se,
                seeds.len(),
                sd / n.sqrt(),
                c - mean,
                (c - mean).abs() / combined.max(f64::MIN_POSITIVE),
            ));
        }
        _ => r.push_str(&format!(
            "capped against the periodic seeds by their own errors: not compared ({})\n",
            if !missing.is_empty() {
                format!("fewer than three {ERROR_WINDOW:.0} s windows or no fit: {}", missing.join(", "))
            } else if capped_error.is_none() {
                "no capped fit with an error".to_string()
            } else {
                "fewer than two periodic seeds".to_string()
            }
        )),
    }
    r
}

/// Mean and sample standard deviation (n − 1) of at least two values.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (mean, (x.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// The measurement a run has reached, s: its last sample's time.
fn measured(x: &Outcome) -> f64 {
    x.series.last().map_or(0.0, |s| s.t)
}

fn main() {
    // Errors as their messages (a `main` returning `Result` would print their Debug form).
    if let Err(e) = run_main() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run_main() -> Result<(), Box<dyn std::error::Error>> {
    let mut o = Opts {
        warm: 0.2,
        measure: 0.3,
        seeds: vec![1, 2, 3],
        threads: 0,
        dir: "out/reproduce".into(),
        every: 1.0,
        only: None,
        quiet: false,
        log: false,
        report_only: false,
        origin_every: None,
        tangential: TangentialUpdate::Explicit,
        dt: 1e-5,
        allow_large_dt: false,
        verlet: false,
        length: L_PAPER,
        wall_mu: None,
        cap: CoulombCap::Elastic,
        hertz: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut v = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--warm" => o.warm = cli::number("--warm", &v()?)?,
            "--measure" => o.measure = cli::number("--measure", &v()?)?,
            "--full" => {
                o.warm = 20.0;
                o.measure = 300.0;
            }
            "--seeds" => o.seeds = v()?.split(',').map(|s| cli::whole("--seeds", s)).collect::<Result<_, _>>()?,
            "--threads" => o.threads = cli::whole("--threads", &v()?)?,
            "--dir" => o.dir = v()?.into(),
            "--checkpoint-every" => o.every = cli::number("--checkpoint-every", &v()?)?,
            "--only" => {
                let w = v()?;
                if w != "capped" && w != "periodic" {
                    return Err(format!("--only must be capped or periodic, not {w}").into());
                }
                o.only = Some(w);
            }
            "--quiet" => o.quiet = true,
            "--log" => o.log = true,
            "--report-only" => o.report_only = true,
            "--origin-every" => {
                let s = cli::number("--origin-every", &v()?)?;
                if !(s >= 0.01 && s.is_finite()) {
                    return Err("--origin-every must be finite and at least the sampling interval, 0.01 s".into());
                }
                o.origin_every = Some(s);
            }
            "--tangential" => {
                o.tangential = match v()?.as_str() {
                    "explicit" => TangentialUpdate::Explicit,
                    "midpoint" => TangentialUpdate::Midpoint,
                    t => return Err(format!("--tangential must be explicit or midpoint, not {t}").into()),
                }
            }
            "--dt" => o.dt = cli::number("--dt", &v()?)?,
            "--allow-large-dt" => o.allow_large_dt = true,
            "--integrator" => {
                o.verlet = match v()?.as_str() {
                    "ab3" => false,
                    "verlet" => true,
                    t => return Err(format!("--integrator must be ab3 or verlet, not {t}").into()),
                }
            }
            "--length" => o.length = cli::number("--length", &v()?)?,
            "--wall-mu" => o.wall_mu = Some(cli::number("--wall-mu", &v()?)?),
            "--cap" => {
                o.cap = match v()?.as_str() {
                    "elastic" => CoulombCap::Elastic,
                    "total" => CoulombCap::TotalNormal,
                    t => return Err(format!("--cap must be elastic or total, not {t}").into()),
                }
            }
            "--law" => {
                o.hertz = match v()?.as_str() {
                    "linear" => false,
                    "hertz" => true,
                    t => return Err(format!("--law must be linear or hertz, not {t}").into()),
                }
            }
            "-h" | "--help" => cli::help(
                "Reproduces Third et al. (2010): axial dispersion with capped and periodic ends (docs/reproduction.md).",
                "reproduce_third2010 [--warm S] [--measure S] [--full] [--seeds 1,2,3] [--threads N] [--dir DIR] \
                 [--checkpoint-every S] [--only capped|periodic] [--quiet] [--log] [--report-only] [--origin-every S] \
                 [--tangential explicit|midpoint] [--dt S] [--allow-large-dt] [--integrator ab3|verlet] \
                 [--length M] [--wall-mu MU] [--cap elastic|total] [--law linear|hertz]",
                &[
                    ("--warm S", "warm-up before the measurement, s (default 0.2)"),
                    ("--measure S", "measurement, s (default 0.3)"),
                    ("--full", "the paper's lengths: --warm 20 --measure 300"),
                    ("--seeds A,B,...", "seeds of the periodic runs (default 1,2,3)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--dir DIR", "where the runs, figures and results.txt go (default out/reproduce)"),
                    ("--checkpoint-every S", "simulated time between checkpoints, s (default 1)"),
                    ("--only capped|periodic", "run only the capped drum or only the periodic seeds (default both)"),
                    ("--quiet", "print only the results"),
                    ("--log", "one line per checkpoint (simulated, wall and CPU seconds), also with --quiet"),
                    ("--report-only", "report from the runs' checkpoints without advancing them"),
                    ("--origin-every S", "spacing of the 10 time origins, s, >= 0.01 (default: a tenth of --measure)"),
                    ("--tangential explicit|midpoint", "tangential spring update (default explicit)"),
                    ("--dt S", "time step, s (default 1e-5)"),
                    ("--allow-large-dt", "accept fewer than 30 steps per collision"),
                    (
                        "--integrator ab3|verlet",
                        "Adams-Bashforth 3 (default) or velocity Verlet (with --tangential explicit)",
                    ),
                    (
                        "--length M",
                        "periodic cell length, m, fill scaled with it (default 0.152; with --only periodic)",
                    ),
                    ("--wall-mu MU", "the shell's friction coefficient (default: the particles' 0.7)"),
                    ("--cap elastic|total", "Coulomb limit mu k_n delta_n (default, the paper's) or mu F_n"),
                    ("--law linear|hertz", "Table 1's law (default) or Hertz-Mindlin (E 5e6 Pa, nu 0.3, e 0.6)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    if !(o.dt > 0.0 && o.dt <= 1e-3) {
        return Err(format!("--dt must lie in (0, 1e-3] s, got {} s", cli::show(o.dt)).into());
    }
    if !(o.length >= 0.01 && o.length <= 1.0) {
        return Err(format!("--length must lie in [0.01, 1] m, got {} m", cli::show(o.length)).into());
    }
    if o.length != L_PAPER && o.only.as_deref() != Some("periodic") {
        return Err("--length other than 0.152 m needs --only periodic (the capped pulse is the paper's 0.1 m)".into());
    }
    if let Some(mu) = o.wall_mu.filter(|m| !(m.is_finite() && *m >= 0.0 && *m <= 10.0)) {
        return Err(format!("--wall-mu must lie in [0, 10], got {}", cli::show(mu)).into());
    }
    if o.verlet && o.tangential == TangentialUpdate::Midpoint {
        return Err("--integrator verlet takes --tangential explicit (the midpoint update is AB3's)".into());
    }
    if o.hertz && o.cap != CoulombCap::Elastic {
        return Err("--cap is an option of the linear law, not of --law hertz".into());
    }
    // Each seed has its own run directory: a seed given twice would resume the first one's
    // checkpoint and count the same run twice in the spread.
    let mut seen = std::collections::HashSet::new();
    if let Some(s) = o.seeds.iter().find(|&&s| !seen.insert(s)) {
        return Err(format!("--seeds: seed {s} is given twice").into());
    }
    if o.seeds.is_empty() {
        return Err("--seeds: at least one seed".into());
    }
    if !(o.warm >= 0.0 && o.measure > 0.0 && o.warm.is_finite() && o.measure.is_finite()) {
        return Err("--warm must be finite and >= 0, --measure finite and > 0 (seconds)".into());
    }
    // In whole steps of Table 1's dt, at most 2^53 (a huge value would saturate the step
    // count and never end); time origins no further apart than the measurement is long.
    cli::steps("--warm", o.warm, o.dt)?;
    cli::steps("--measure", o.measure, o.dt)?;
    if let Some(s) = o.origin_every.filter(|&s| s > o.measure) {
        return Err(
            format!("--origin-every {} s is longer than --measure {} s", cli::show(s), cli::show(o.measure)).into()
        );
    }
    // Table 1's time step: a checkpoint interval below it would never advance the run.
    if !(o.every >= o.dt && o.every.is_finite()) {
        return Err(
            format!("--checkpoint-every must be finite and at least the time step, {} s", cli::show(o.dt)).into()
        );
    }
    cli::out_dir("--dir", &o.dir)?;
    let mut report = String::new();
    let mut capped = None;
    if o.only.as_deref() != Some("periodic") {
        capped = Some(run::<Capped>(&o, o.seeds[0])?);
    }
    let mut periodic = Vec::new();
    if o.only.as_deref() != Some("capped") {
        for &s in &o.seeds {
            periodic.push(run::<Periodic>(&o, s)?);
        }
    }
    let tangential = match o.tangential {
        TangentialUpdate::Explicit => "explicit (first order)",
        _ => "midpoint (second order)",
    };
    // Each run's measured length against the requested one: until every run has it, the
    // report is interim and says so on its second line.
    let runs: Vec<&Outcome> = capped.iter().chain(periodic.iter()).collect();
    let complete = runs.iter().all(|x| measured(x) >= o.measure - 0.005);
    // The runs' own time step and particle count: one value when all runs agree, else each
    // run's, named.
    let list = |f: &dyn Fn(&Outcome) -> String| {
        let v: Vec<String> = runs.iter().map(|x| f(x)).collect();
        if v.iter().all(|s| *s == v[0]) {
            v[0].clone()
        } else {
            runs.iter().zip(&v).map(|(x, s)| format!("{} {s}", x.label)).collect::<Vec<_>>().join(", ")
        }
    };
    report.push_str(&format!(
        "warm-up {} s, measurement {} s requested, dt {} s, {} particles, tangential update {tangential}{}\n",
        o.warm,
        o.measure,
        list(&|x| format!("{:e}", x.dt)),
        list(&|x| x.particles.to_string()),
        study_settings(&o),
    ));
    report.push_str(&format!(
        "{}: {}\n",
        if complete { "complete" } else { "INTERIM (not every run has measured the requested length)" },
        runs.iter()
            .map(|x| format!("{} measured {:.2} of {} s", x.label, measured(x), o.measure))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let wall = |x: &Outcome| {
        if o.report_only {
            "report from the checkpoint".to_string()
        } else {
            format!("wall {:.0} s this invocation", x.wall)
        }
    };
    // The capped pulse's MSD and its confined-diffusion fit, for the report and Fig. 4.
    let length = Drum::<Capped>::table1().length;
    let capped_fit = capped.as_ref().map(|c| CappedFit::new(c, length));
    if let Some(f) = &capped_fit {
        let c = f.run;
        let m = measured(c);
        let d_text = |d: Option<f64>| {
            d.map_or("n/a (no fit inside 1e-9 to 1e-3 m²/s)".to_string(), |d| format!("{d:.3e} m²/s"))
        };
        // Sub-windows of the whole, for how much the fit depends on its length.
        let parts: Vec<String> = [100.0, 200.0]
            .into_iter()
            .filter(|&w| w < m - 1.0)
            .map(|w| format!("0–{w:.0} s {}", d_text(f.fit_until(w))))
            .collect();
        // The linear fit over an early window, where the plates are barely felt yet (30 s at
        // most: over 0–100 s they would lower its slope by 4 %).
        let w = (m / 3.0).min(LINEAR_WINDOW);
        let early = c.sampler.diffusion(false, 0.0, w);
        let plate_bias = f.d.and_then(|d| f.linear_bias(d, w));
        report.push_str(&format!(
            "{}: measured {m:.2} of {} s; pulse of {} particles, mean radius {:.3} mm; D_ax (confined-diffusion fit, 0–{m:.2} s, centres between plates at r̄ and L − r̄) = {}{}; with the plates at 0 and L instead {}; linear MSD fit 0–{w:.2} s: {}{}; {}\n",
            c.label,
            o.measure,
            c.sampler.tracked_ids().len(),
            c.tracked_radius * 1e3,
            d_text(f.d),
            if parts.is_empty() { String::new() } else { format!(" (the same fit over {})", parts.join(", ")) },
            d_text(f.at_walls),
            early.map_or("n/a".into(), |d| format!("{} ({} origins)", with_error(&d), d.origins)),
            plate_bias.map_or(String::new(), |b| format!(" (the plates alone lower a straight line's slope by {:.2} % over this window)", 100.0 * (1.0 - b))),
            wall(c),
        ));
    }
    // The periodic seeds' corrected D_ax, for their mean and spread below.
    let (mut corrected, mut whole_curve) = (Vec::new(), Vec::new());
    for p in &periodic {
        let m = measured(p);
        let corr = p.sampler.diffusion(true, 0.0, m / 3.0);
        // Origin 0's corrected variance over the whole measurement, as the paper fitted it.
        let whole = fit_line(p.series.iter().map(|s| (s.t, s.corrected)), 0.0, m + 0.005);
        whole_curve.extend(whole.map(|f| 0.5 * f.slope));
        corrected.extend(corr.map(|d| d.d));
        let raw = p.sampler.diffusion(false, 0.0, m / 3.0);
        let last = p.series.last().copied().unwrap_or_default();
        let w = 4.0f64.min(m);
        let v = p.sampler.mean_velocity(m - w, m);
        report.push_str(&format!(
            "{}: measured {m:.2} of {} s; drift <dz>(end) = {:.3e} m; at the end MSD = {:.3e} m², corrected variance = {:.3e} m² (ratio {:.3}); D_ax corrected (0–{:.2} s) = {}; from raw MSD = {}; corrected, origin 0 over the whole 0–{m:.2} s (the paper's fit) = {}; mean bed velocity over the last {w:.2} s = {}; surface layer (top 10 %) speed mean {:.3}, 90th percentile {:.3}, max {:.3} m/s; {}\n",
            p.label,
            o.measure,
            last.mean,
            last.msd,
            last.corrected,
            last.msd / last.corrected.max(f64::MIN_POSITIVE),
            m / 3.0,
            corr.map_or("n/a".into(), |d| with_error(&d)),
            raw.map_or("n/a".into(), |d| with_error(&d)),
            whole.map_or("n/a".into(), |f| format!(
                "{:.3e} m²/s (± {:.1e} from the regression, a lower bound: the samples are correlated)",
                0.5 * f.slope,
                0.5 * f.slope_se
            )),
            v.map_or("n/a".into(), |v| format!("{v:.2e} m/s")),
            p.surface_speed.mean,
            p.surface_speed.p90,
            p.surface_speed.max,
            wall(p),
        ));
        let at = |t: f64| match sample_at(&p.series, t) {
            Some(s) => format!(
                "{t:.0} s: <dz> = {:.2} mm, MSD / corrected {:.3}",
                s.mean * 1e3,
                s.msd / s.corrected.max(f64::MIN_POSITIVE)
            ),
            None => format!("{t:.0} s: not reached"),
        };
        let sense = drift_sense(&p.series, SENSE_H);
        report.push_str(&format!(
            "{}: drift at {}; {}; mean bed velocity over 120–124 s = {}; changes of sense (hysteresis {} mm): {} reversals, {} changes of sign\n",
            p.label,
            at(100.0),
            [at(200.0), at(300.0)].join("; "),
            if m >= 124.0 - 0.005 { p.sampler.mean_velocity(120.0, 124.0).map_or("n/a".into(), |v| format!("{v:.2e} m/s")) } else { "not reached".into() },
            SENSE_H * 1e3,
            sense.reversals,
            sense.sign_changes,
        ));
    }
    // The periodic seeds' corrected D_ax: mean and spread, against the capped pulse's.
    let capped_d = capped_fit.as_ref().and_then(|c| c.d);
    // Both estimates of the seeds: the origin-averaged first third, and origin 0's whole curve.
    for (what, values) in [("origins, first third", &corrected), ("origin 0, whole curve", &whole_curve)] {
        if values.len() < 2 {
            continue;
        }
        let (mean, sd) = mean_sd(values);
        report.push_str(&format!(
            "periodic seeds, corrected D_ax ({what}): mean {mean:.3e} m²/s, spread (sd) {sd:.1e} over {} seeds{}\n",
            values.len(),
            capped_d.map_or(String::new(), |c| format!(
                "; capped {c:.3e} m²/s, {:.1} sd from the mean (the seeds' sd; for the run's own errors see the windows below); against the paper's 1.8e-6: capped {:+.1} %, periodic mean {:+.1} %",
                (c - mean).abs() / sd.max(f64::MIN_POSITIVE),
                100.0 * (c / D_PAPER - 1.0),
                100.0 * (mean / D_PAPER - 1.0)
            )),
        ));
    }
    report.push_str(&own_errors(capped_fit.as_ref(), &periodic));
    // The inflation is MSD over the periodic seeds' corrected variance: their D_ax.
    let d_ax = (!corrected.is_empty()).then(|| corrected.iter().sum::<f64>() / corrected.len() as f64).or(capped_d);
    report.push_str(&drift_report(&periodic, d_ax, &o.dir)?);
    print!("{report}");
    drumdem::fs::write_atomic(o.dir.join("results.txt"), report.as_bytes())?;

    // Figures.
    for (k, p) in periodic.iter().enumerate() {
        // Fig. 1 for every periodic seed (the first under the paper's name).
        let name = if k == 0 { "fig1_msd.svg".to_string() } else { format!("fig1_msd_{}.svg", p.label) };
        let eq3: Vec<(f64, f64)> = p.series.iter().map(|s| (s.t, 2.0 * D_PAPER * s.t)).collect();
        chart(
            &o.dir.join(name),
            &format!("Periodic ends ({}): MSD and Eq. 4", p.label),
            "m²",
            &[
                ("<dz²>".into(), p.series.iter().map(|s| (s.t, s.msd)).collect(), BLACK),
                ("<dz>²".into(), p.series.iter().map(|s| (s.t, s.mean * s.mean)).collect(), RGBColor(150, 150, 150)),
                ("<dz²> - <dz>² (Eq. 4)".into(), p.series.iter().map(|s| (s.t, s.corrected)).collect(), BLUE),
                ("2 D t, the paper's D = 1.8e-6 (Eq. 3)".into(), eq3, RED),
            ],
        )?;
    }
    if let Some(p) = periodic.first() {
        let mut curves =
            vec![(format!("periodic {}", p.label), p.series.iter().map(|s| (s.t, s.mean)).collect(), BLUE)];
        if let Some(c) = &capped {
            curves.push(("capped (pulse)".into(), c.series.iter().map(|s| (s.t, s.mean)).collect(), BLACK));
        }
        chart(&o.dir.join("fig2_mean_capped_vs_periodic.svg"), "Mean axial displacement", "<dz> (m)", &curves)?;
        let colours = [RED, GREEN, MAGENTA, CYAN];
        let curves: Vec<_> = periodic
            .iter()
            .skip(1)
            .zip(colours)
            .map(|(p, c)| (p.label.clone(), p.series.iter().map(|s| (s.t, s.mean)).collect(), c))
            .collect();
        if !curves.is_empty() {
            chart(&o.dir.join("fig3_mean_seeds.svg"), "Mean axial displacement, other seeds", "<dz> (m)", &curves)?;
        }
    }
    if let Some(f @ CappedFit { d: Some(d), .. }) = &capped_fit {
        let (c, pts, (a, b, l)) = (f.run, &f.points, f.geometry);
        chart(
            &o.dir.join("fig4_capped_msd.svg"),
            &format!("Capped ends ({}): MSD of the central pulse", c.label),
            "m²",
            &[
                ("<dz²> (pulse)".into(), pts.clone(), BLACK),
                (
                    "2 D t, the paper's D = 1.8e-6 (Eq. 3)".into(),
                    pts.iter().map(|&(t, _)| (t, 2.0 * D_PAPER * t)).collect(),
                    RED,
                ),
                (
                    format!("confined diffusion, fitted D = {d:.3e}"),
                    pts.iter().map(|&(t, _)| (t, confined_msd(*d, t, a, b, l))).collect(),
                    BLUE,
                ),
            ],
        )?;
    }
    println!("wrote {}", o.dir.display());
    Ok(())
}

/// D ± se, the error marked when it is a lower bound (a single origin, or origins whose fit
/// windows overlap: then the seeds' spread is the error).
fn with_error(d: &drumdem::dispersion::Diffusion) -> String {
    if d.se_is_lower_bound && d.origins == 1 {
        format!(
            "{:.3e} m²/s (± {:.1e} from one origin's regression, a lower bound: its samples are correlated)",
            d.d, d.se
        )
    } else if d.se_is_lower_bound {
        format!("{:.3e} m²/s (± {:.1e} from the origins, a lower bound: their windows overlap)", d.d, d.se)
    } else {
        format!("{:.3e} ± {:.1e} m²/s", d.d, d.se)
    }
}
