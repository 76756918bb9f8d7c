//! The bed angle of the reference drum against the rolling friction coefficient.
//!
//! ```text
//! cargo run --release --example rolling_angle -- [--full] [--mu-r 0,0.05,0.1,0.2] [--settle S]
//!       [--measure S] [--length M] [--model cdt|epsd|epsd2] [--dt S] [--threads N] [--out DIR]
//! ```
//! Without arguments a short look (μ_r = 0 and 0.1, 0.5 s + 1 s each: about half a minute on
//! two cores); `--full` is the study of the user guide (μ_r = 0, 0.05, 0.1, 0.2, 2 s + 4 s
//! each, several minutes).
//! A periodic slice of the reference drum (radius 0.05 m, Table 1 particles at the paper's
//! fill level: 11 220 × length / 0.152 of them, length 0.03 m by default), Table 1's law with
//! rolling resistance (`ConstantRollingTorque`, LIGGGHTS' `cdt`; or `ElasticPlasticRolling`:
//! `--model epsd`, the spring 2.25 k_n μ_r² R*², or `--model epsd2`, the spring k_t R*²,
//! both undamped), 10 rpm. For each μ_r it turns the drum for `--settle` seconds
//! (default 0.5; 2 with `--full`), then samples the bed angle every 0.01 s for `--measure`
//! seconds (default 1; 4 with `--full`)
//! and reports the mean with its standard error by batch means (batches of 0.5 s, longer
//! than the angle's correlation time at 10 rpm). Writes `rolling_angle.csv` and
//! `rolling_angle.svg` to `DIR` (default `out/rolling_angle`). The time step is `--dt`
//! (default 1e-5 s); every μ_r is built, and so checked against it, before the first run
//! (under `epsd` the limit shrinks beyond μ_r = 0.60, where its spring becomes the fastest
//! contact; the default 1e-5 s builds up to about μ_r = 0.79).

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use std::fmt::Write;
use std::time::Instant;

use drumdem::contact::{ConstantRollingTorque, ElasticPlasticRolling};
use drumdem::prelude::*;
use plotters::prelude::*;

struct Args {
    mu_r: Vec<f64>,
    settle: f64,
    measure: f64,
    length: f64,
    model: &'static str,
    dt: f64,
    threads: usize,
    out: std::path::PathBuf,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        mu_r: vec![0.0, 0.1],
        settle: 0.5,
        measure: 1.0,
        length: 0.03,
        model: "cdt",
        dt: 1e-5,
        threads: 0,
        out: "out/rolling_angle".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |v: String, what: &str| cli::number(what, &v);
        match flag.as_str() {
            "--full" => {
                a.mu_r = vec![0.0, 0.05, 0.1, 0.2];
                a.settle = 2.0;
                a.measure = 4.0;
            }
            "--mu-r" => a.mu_r = value()?.split(',').map(|x| num(x.to_string(), "--mu-r")).collect::<Result<_, _>>()?,
            "--settle" => a.settle = num(value()?, "--settle")?,
            "--measure" => a.measure = num(value()?, "--measure")?,
            "--length" => a.length = num(value()?, "--length")?,
            "--model" => {
                a.model = match value()?.as_str() {
                    "cdt" => "cdt",
                    "epsd" => "epsd",
                    "epsd2" => "epsd2",
                    other => return Err(format!("--model: {other}: expected cdt, epsd or epsd2")),
                }
            }
            "--dt" => a.dt = num(value()?, "--dt")?,
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--out" => a.out = value()?.into(),
            "-h" | "--help" => cli::help(
                "The bed angle against the rolling friction coefficient.",
                "rolling_angle [--full] [--mu-r A,B,...] [--settle S] [--measure S] [--length M] [--model cdt|epsd|epsd2] [--dt S] \
                 [--threads N] [--out DIR]",
                &[
                    ("--full", "the study: --mu-r 0,0.05,0.1,0.2 --settle 2 --measure 4 (several minutes)"),
                    ("--mu-r A,B,...", "rolling friction coefficients, one run each (default 0,0.1)"),
                    ("--settle S", "simulated time before measuring, s (default 0.5)"),
                    ("--measure S", "simulated time of the measurement, s (default 1)"),
                    ("--length M", "periodic drum length, m (default 0.03)"),
                    ("--model cdt|epsd|epsd2", "rolling resistance model (default cdt)"),
                    ("--dt S", "time step, s (default 1e-5)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--out DIR", "where rolling_angle.csv and .svg go (default out/rolling_angle)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    let finite = a.settle.is_finite() && a.measure.is_finite() && a.length.is_finite();
    if !(finite && a.settle >= 0.0 && a.measure >= 1.0 && a.length > 0.0) {
        return Err("--settle must be finite and >= 0, --measure finite and >= 1 s (two batches of 0.5 s), --length finite and > 0".into());
    }
    if !(a.dt.is_finite() && a.dt > 0.0 && a.dt <= 0.01) {
        return Err(format!("--dt: {:e} s: expected a time step in (0, 0.01] s (samples are 0.01 s apart)", a.dt));
    }
    // Each coefficient through the law's own check, before the first of the runs.
    for &m in &a.mu_r {
        ConstantRollingTorque::new(LinearSpringDashpot::table1(), m).validate().map_err(|e| format!("--mu-r: {e}"))?;
    }
    // Whole steps of dt, at most 2^53: a huge duration is refused here, not run as a loop
    // that never ends; the output directory before any run.
    cli::steps("--settle", a.settle, a.dt)?;
    cli::steps("--measure", a.measure, a.dt)?;
    cli::out_dir("--out", &a.out)?;
    Ok(a)
}

/// The slice under `law`, settled by nothing yet.
fn build<L: ContactLaw>(a: &Args, law: L) -> drumdem::Result<Simulation<L, Drum<drumdem::geometry::Periodic>>> {
    let count = (11_220.0 * a.length / 0.152).round() as usize;
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.05, a.length, rpm(10.0)))
        .law(law)
        .fill(Fill::lattice(count))
        .dt(a.dt)
        .seed(1)
        .threads(a.threads)
        .build()
}

/// `body` with `law` bound to Table 1's law with the model's rolling resistance of `mu_r`
/// (each model is its own type, so the body is monomorphised for each).
macro_rules! with_model {
    ($a:expr, $mu_r:expr, |$law:ident| $body:expr) => {{
        let table1 = LinearSpringDashpot::table1();
        match $a.model {
            "epsd" => {
                let $law = ElasticPlasticRolling::new(table1, $mu_r);
                $body
            }
            "epsd2" => {
                let $law = ElasticPlasticRolling::epsd2(table1, $mu_r);
                $body
            }
            _ => {
                let $law = ConstantRollingTorque::new(table1, $mu_r);
                $body
            }
        }
    }};
}

/// Mean bed angle (°) and its standard error by batch means, from samples every 0.01 s.
fn run<L: ContactLaw>(a: &Args, law: L) -> drumdem::Result<(f64, f64, f64)> {
    let mut sim = build(a, law)?;
    let t = Instant::now();
    sim.run_for(a.settle)?;
    let mut angles = Vec::new();
    let end = sim.time() + a.measure;
    while sim.time() < end - 1e-9 {
        sim.run_for(0.01)?;
        angles.push(bed_angle_degrees(sim.particles()));
    }
    let batch = 50; // 0.5 s
    let means: Vec<f64> = angles.chunks_exact(batch).map(|c| c.iter().sum::<f64>() / batch as f64).collect();
    let k = means.len() as f64;
    let mean = means.iter().sum::<f64>() / k;
    let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (k - 1.0);
    Ok((mean, (var / k).sqrt(), t.elapsed().as_secs_f64()))
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    // Errors as their messages (a `main` returning `Result` would print their Debug form).
    if let Err(e) = run_all(a) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run_all(a: Args) -> Result<(), Box<dyn std::error::Error>> {
    let model = a.model;
    let mut csv = String::new();
    writeln!(csv, "model,mu_r,bed_angle_deg,standard_error_deg,wall_s")?;
    println!("| model | μ_r | bed angle (°) | standard error (°) | wall time (s) |");
    println!("|---|---|---|---|---|");
    // Every coefficient built (the time-step check included) before the first run.
    for &mu_r in &a.mu_r {
        with_model!(a, mu_r, |law| build(&a, law).map(|_| ())).map_err(|e| format!("--mu-r {mu_r}: {e}"))?;
    }
    let mut pts = Vec::new();
    for &mu_r in &a.mu_r {
        let (m, se, wall) = with_model!(a, mu_r, |law| run(&a, law))?;
        println!("| {model} | {mu_r} | {m:.2} | {se:.2} | {wall:.0} |");
        writeln!(csv, "{model},{mu_r},{m},{se},{wall}")?;
        pts.push((mu_r, m, se));
    }
    drumdem::fs::write_atomic(a.out.join("rolling_angle.csv"), csv.as_bytes())?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        root.fill(&WHITE)?;
        let x_max = pts.iter().map(|p| p.0).fold(0.0, f64::max).max(0.01) * 1.1;
        let y_lo = pts.iter().map(|p| p.1 - 2.0 * p.2).fold(f64::INFINITY, f64::min) - 1.0;
        let y_hi = pts.iter().map(|p| p.1 + 2.0 * p.2).fold(f64::NEG_INFINITY, f64::max) + 1.0;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Bed angle against rolling friction ({model}), reference drum slice, 10 rpm"),
                ("sans-serif", 16),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..x_max, y_lo..y_hi)?;
        chart
            .configure_mesh()
            .x_desc("rolling friction coefficient μ_r")
            .y_desc("dynamic bed angle (°)")
            .x_label_formatter(&|x| format!("{x:.2}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()?;
        chart
            .draw_series(pts.iter().map(|&(x, y, se)| {
                PathElement::new(vec![(x, y - 2.0 * se), (x, y + 2.0 * se)], BLACK.stroke_width(1))
            }))?;
        chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), BLUE.stroke_width(2)))?;
        chart.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 4, BLUE.filled())))?;
        root.present()?;
    }
    drumdem::fs::write_atomic(a.out.join("rolling_angle.svg"), svg.as_bytes())?;
    println!("error bars: ±2 standard errors (batch means of 0.5 s); wrote {}", a.out.display());
    Ok(())
}
