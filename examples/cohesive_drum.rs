//! The bed angle of the reference drum against the Bond number (cohesive force over weight).
//!
//! ```text
//! cargo run --release --example cohesive_drum -- [--bo 0,0.5,1,2,4] [--model bridge|sjkr]
//!       [--volume M3] [--contact-angle RAD] [--overlap M] [--settle S] [--measure S]
//!       [--batch S] [--length M] [--dt S] [--seed N] [--threads N] [--out DIR]
//! ```
//! A periodic slice of the reference drum (radius 0.05 m, Table 1 particles, 2.85–3.15 mm,
//! 2500 kg/m³, at the paper's fill level: 11 220 × length / 0.152 of them, length 0.02 m by
//! default) at 10 rpm, Table 1's law with an adhesion part. The Bond number is the largest
//! cohesive force between two particles of the mean radius r̄ over the mean particle weight
//! m̄ g (m̄ from the mean of d³ over the uniform size distribution):
//!
//! * `--model bridge` (the default): Willet's liquid bridge (`LiquidBridge`), whose largest
//!   force, at contact, is 2π r̄ γ cos θ (R = 2 R* = r̄ for twins): the surface tension is
//!   γ = Bo m̄ g / (2π r̄ cos θ), with the bridge volume `--volume` (default 1e-12 m³, rupture
//!   at (1 + θ/2) V^(1/3)) and contact angle `--contact-angle` (default 0 rad) fixed;
//! * `--model sjkr`: LIGGGHTS' simplified JKR (`Sjkr`), F = k_c A, which grows with the
//!   overlap, so Bo is taken at a reference overlap δ (`--overlap`, default 1e-5 m; a nominal
//!   choice, the overlaps in the bed vary): A = π (r̄ δ − δ²/4)
//!   and k_c = Bo m̄ g / A. A k_c with π k_c r̄ ≥ k_n (attraction beyond the linear spring's
//!   repulsion at every overlap: the bed would collapse into itself) is refused.
//!
//! For each Bo it turns the drum for `--settle` seconds (default 0.5), then samples the bed
//! angle (`bed_angle_degrees`, the angle of the bed's centre of mass about the axis, and
//! `free_surface_angle_degrees`, the fitted surface line) every 0.01 s for `--measure`
//! seconds (default 1), and reports each mean with its standard error from batch means of
//! `--batch` seconds (default 0.2, at least two batches), with the cost in CPU seconds
//! (user + system, from /proc/self/stat; wall time × threads where that cannot be read) per
//! simulated second. Writes `cohesive_bed_angle.csv` and `cohesive_bed_angle.svg` (error
//! bars ±2 standard errors) to `DIR` (default `out/cohesive_drum`).

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;
#[allow(dead_code)]
#[path = "common/plot.rs"]
mod plot;
#[allow(dead_code)]
#[path = "common/stats.rs"]
mod stats;

use std::f64::consts::PI;
use std::fmt::Write;
use std::time::Instant;

use drumdem::contact::adhesion::{LiquidBridge, Sjkr};
use drumdem::measure::free_surface_angle_degrees;
use drumdem::prelude::*;
use plotters::prelude::*;

#[derive(Clone, Copy, PartialEq)]
enum Model {
    Bridge,
    Sjkr,
}

struct Args {
    bo: Vec<f64>,
    model: Model,
    volume: f64,
    contact_angle: f64,
    overlap: f64,
    settle: f64,
    measure: f64,
    batch: f64,
    length: f64,
    dt: f64,
    seed: u64,
    threads: usize,
    out: std::path::PathBuf,
}

/// Sampling interval of the angles, s.
const SAMPLE: f64 = 0.01;

fn parse() -> Result<Args, String> {
    let mut a = Args {
        bo: vec![0.0, 0.5, 1.0, 2.0, 4.0],
        model: Model::Bridge,
        volume: 1e-12,
        contact_angle: 0.0,
        overlap: 1e-5,
        settle: 0.5,
        measure: 1.0,
        batch: 0.2,
        length: 0.02,
        dt: 1e-5,
        seed: 1,
        threads: 0,
        out: "out/cohesive_drum".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |v: String, what: &str| cli::number(what, &v);
        match flag.as_str() {
            "--bo" => a.bo = value()?.split(',').map(|x| num(x.to_string(), "--bo")).collect::<Result<_, _>>()?,
            "--model" => {
                a.model = match value()?.as_str() {
                    "bridge" => Model::Bridge,
                    "sjkr" => Model::Sjkr,
                    other => return Err(format!("--model: {other}: expected bridge or sjkr")),
                }
            }
            "--volume" => a.volume = num(value()?, "--volume")?,
            "--contact-angle" => a.contact_angle = num(value()?, "--contact-angle")?,
            "--overlap" => a.overlap = num(value()?, "--overlap")?,
            "--settle" => a.settle = num(value()?, "--settle")?,
            "--measure" => a.measure = num(value()?, "--measure")?,
            "--batch" => a.batch = num(value()?, "--batch")?,
            "--length" => a.length = num(value()?, "--length")?,
            "--dt" => a.dt = num(value()?, "--dt")?,
            "--seed" => a.seed = cli::whole("--seed", &value()?)?,
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--out" => a.out = value()?.into(),
            "-h" | "--help" => cli::help(
                "The bed angle of a periodic slice of the reference drum against the Bond number \
                 (largest cohesive force between two mean particles over the mean weight).",
                "cohesive_drum [--bo A,B,...] [--model bridge|sjkr] [--volume M3] [--contact-angle RAD] [--overlap M] \
                 [--settle S] [--measure S] [--batch S] [--length M] [--dt S] [--seed N] [--threads N] [--out DIR]",
                &[
                    ("--bo A,B,...", "Bond numbers, one run each (default 0,0.5,1,2,4)"),
                    ("--model bridge|sjkr", "Willet liquid bridge or LIGGGHTS sjkr (default bridge)"),
                    ("--volume M3", "bridge: liquid volume of one bridge, m³ (default 1e-12)"),
                    ("--contact-angle RAD", "bridge: contact angle, rad, in [0, π/2) (default 0)"),
                    ("--overlap M", "sjkr: the overlap Bo is taken at, m (default 1e-5)"),
                    ("--settle S", "simulated time turning before measuring, s (default 0.5)"),
                    ("--measure S", "simulated time of the measurement, s (default 1)"),
                    ("--batch S", "batch length of the batch means, s (default 0.2)"),
                    ("--length M", "periodic drum length, m (default 0.02)"),
                    ("--dt S", "time step, s (default 1e-5)"),
                    ("--seed N", "fill seed (default 1)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--out DIR", "where cohesive_bed_angle.csv and .svg go (default out/cohesive_drum)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if a.bo.is_empty() || a.bo.iter().any(|b| !(b.is_finite() && *b >= 0.0)) {
        return Err("--bo: expected finite Bond numbers >= 0".into());
    }
    cli::sampled_run(a.settle, a.measure, a.batch, a.length, a.dt, SAMPLE)?;
    if !(a.contact_angle.is_finite() && (0.0..PI / 2.0).contains(&a.contact_angle)) {
        return Err(format!("--contact-angle: {}: expected [0, π/2) rad (cos θ > 0)", cli::show(a.contact_angle)));
    }
    if !(a.overlap.is_finite() && a.overlap > 0.0 && a.overlap < mean_radius()) {
        return Err(format!(
            "--overlap: {} m: expected (0, r̄) = (0, {}) m",
            cli::show(a.overlap),
            cli::show(mean_radius())
        ));
    }
    cli::steps("--settle", a.settle, a.dt)?;
    cli::steps("--measure", a.measure, a.dt)?;
    cli::out_dir("--out", &a.out)?;
    Ok(a)
}

/// Density of the particles, kg/m³ (the builder's default, set explicitly below).
const DENSITY: f64 = 2500.0;
/// Gravity, m/s² (the builder's default).
const GRAVITY: f64 = 9.81;

/// Mean radius of Table 1's uniform size distribution, m.
fn mean_radius() -> f64 {
    let s = SizeDistribution::table1();
    0.25 * (s.min_diameter + s.max_diameter)
}

/// Mean particle weight m̄ g, N: the mean of d³ over the uniform diameter distribution.
fn mean_weight() -> f64 {
    let s = SizeDistribution::table1();
    let (lo, hi) = (s.min_diameter, s.max_diameter);
    let mean_d3 = if hi > lo { (hi.powi(4) - lo.powi(4)) / (4.0 * (hi - lo)) } else { lo.powi(3) };
    DENSITY * PI / 6.0 * mean_d3 * GRAVITY
}

/// The model's parameter for Bond number `bo`: γ (N/m) of the bridge or k_c (J/m³) of sjkr.
fn parameter(a: &Args, bo: f64) -> f64 {
    let (r, w) = (mean_radius(), mean_weight());
    match a.model {
        Model::Bridge => bo * w / (2.0 * PI * r * a.contact_angle.cos()),
        Model::Sjkr => bo * w / (PI * (r * a.overlap - 0.25 * a.overlap * a.overlap)),
    }
}

fn parameter_name(m: Model) -> &'static str {
    match m {
        Model::Bridge => "surface tension γ (N/m)",
        Model::Sjkr => "k_c (J/m³)",
    }
}

/// The slice under `law`.
fn build<L: ContactLaw>(a: &Args, law: L) -> drumdem::Result<Simulation<L, Drum<drumdem::geometry::Periodic>>> {
    let count = (11_220.0 * a.length / 0.152).round() as usize;
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.05, a.length, rpm(10.0)))
        .law(law)
        .density(DENSITY)
        .gravity(vec3(0.0, -GRAVITY, 0.0))
        .fill(Fill::lattice(count))
        .dt(a.dt)
        .seed(a.seed)
        .threads(a.threads)
        .build()
}

/// `body` with `law` bound to Table 1's law with the model's adhesion at Bond number `bo`
/// (each model is its own type, so the body is monomorphised for each).
macro_rules! with_law {
    ($a:expr, $bo:expr, |$law:ident| $body:expr) => {{
        let p = parameter(&$a, $bo);
        let base = LinearSpringDashpot::table1().composed();
        match $a.model {
            Model::Bridge => {
                let bridge = LiquidBridge::willet()
                    .liquid_bridge_volume($a.volume)
                    .surface_tension(p)
                    .contact_angle($a.contact_angle);
                let $law = base.with_adhesion(bridge);
                $body
            }
            Model::Sjkr => {
                let $law = base.with_adhesion(Sjkr::new(p));
                $body
            }
        }
    }};
}

struct Row {
    bo: f64,
    param: f64,
    angle: (f64, f64),
    surface: Option<(f64, f64)>,
    cpu_per_s: f64,
    wall_s: f64,
}

fn run<L: ContactLaw>(a: &Args, law: L, bo: f64, batch: usize) -> drumdem::Result<Row> {
    let mut sim = build(a, law)?;
    let (t, cpu0) = (Instant::now(), stats::cpu_seconds());
    let t0 = sim.time();
    sim.run_for(a.settle)?;
    let (mut angles, mut surface) = (Vec::new(), Vec::new());
    let samples = (a.measure / SAMPLE).round() as usize;
    for _ in 0..samples {
        sim.run_for(SAMPLE)?;
        angles.push(bed_angle_degrees(sim.particles()));
        // A sample without a fitted surface ends the surface series' batches there.
        surface.push(free_surface_angle_degrees(sim.particles()));
    }
    let wall_s = t.elapsed().as_secs_f64();
    let simulated = sim.time() - t0;
    let cpu = match (cpu0, stats::cpu_seconds()) {
        (Some(c0), Some(c1)) => c1 - c0,
        _ => wall_s * stats::threads(a.threads) as f64,
    };
    let surface: Option<Vec<f64>> = surface.into_iter().collect();
    Ok(Row {
        bo,
        param: parameter(a, bo),
        angle: stats::batch_mean(&angles, batch),
        surface: surface.map(|s| stats::batch_mean(&s, batch)),
        cpu_per_s: cpu / simulated,
        wall_s,
    })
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
    let model = match a.model {
        Model::Bridge => "bridge",
        Model::Sjkr => "sjkr",
    };
    let (r, w) = (mean_radius(), mean_weight());
    let kn = LinearSpringDashpot::table1().kn;
    // Every Bo built (the law's checks and the time step's included) before the first run.
    for &bo in &a.bo {
        if a.model == Model::Sjkr && PI * parameter(&a, bo) * r >= kn {
            return Err(format!(
                "--bo {bo}: k_c = {:.4e} J/m³ gives π k_c r̄ = {:.0} N/m >= k_n = {kn} N/m: the attraction \
                 beats the spring at every overlap; raise --overlap or lower --bo",
                parameter(&a, bo),
                PI * parameter(&a, bo) * r
            )
            .into());
        }
        with_law!(a, bo, |law| build(&a, law).map(|_| ())).map_err(|e| format!("--bo {bo}: {e}"))?;
    }
    let batch = (a.batch / SAMPLE).round() as usize;
    let count = (11_220.0 * a.length / 0.152).round() as usize;
    println!(
        "{model}: {count} particles, slice {} m, r̄ = {} m, m̄ g = {:.4e} N, settle {} s, measure {} s, batches {} s",
        a.length,
        r,
        w,
        a.settle,
        a.measure,
        cli::show(batch as f64 * SAMPLE)
    );
    match a.model {
        Model::Bridge => println!(
            "Bo = 2π r̄ γ cos θ / (m̄ g): γ = Bo × {:.5} N/m (V = {:e} m³, θ = {} rad, rupture at {:.3e} m)",
            parameter(&a, 1.0),
            a.volume,
            a.contact_angle,
            (1.0 + 0.5 * a.contact_angle) * a.volume.cbrt()
        ),
        Model::Sjkr => println!(
            "Bo = k_c π (r̄ δ − δ²/4) / (m̄ g) at δ = {:e} m: k_c = Bo × {:.4e} J/m³",
            a.overlap,
            parameter(&a, 1.0)
        ),
    }
    let mut csv = String::new();
    writeln!(
        csv,
        "model,bond_number,parameter,bed_angle_deg,bed_angle_se_deg,surface_angle_deg,surface_angle_se_deg,cpu_s_per_simulated_s,wall_s"
    )?;
    println!("| Bo | {} | bed angle (°) | free-surface angle (°) | CPU s per simulated s |", parameter_name(a.model));
    println!("|---|---|---|---|---|");
    let mut rows = Vec::new();
    for &bo in &a.bo {
        let row = with_law!(a, bo, |law| run(&a, law, bo, batch))?;
        let (m, se) = row.angle;
        let (sm, sse) = row.surface.unwrap_or((f64::NAN, f64::NAN));
        let surface = if row.surface.is_some() { format!("{sm:.2} ± {sse:.2}") } else { "no surface".into() };
        println!("| {bo} | {:.4e} | {m:.2} ± {se:.2} | {surface} | {:.0} |", row.param, row.cpu_per_s);
        writeln!(csv, "{model},{bo},{},{m},{se},{sm},{sse},{},{}", row.param, row.cpu_per_s, row.wall_s)?;
        rows.push(row);
    }
    drumdem::fs::write_atomic(a.out.join("cohesive_bed_angle.csv"), csv.as_bytes())?;
    let monotonic = rows.windows(2).all(|p| p[1].angle.0 > p[0].angle.0);
    let resolved = rows.windows(2).all(|p| {
        let d = p[1].angle.0 - p[0].angle.0;
        d > 2.0 * (p[0].angle.1.powi(2) + p[1].angle.1.powi(2)).sqrt()
    });
    println!(
        "bed angle rises with Bo at every step: {}; every step beyond 2 combined standard errors: {}",
        if monotonic { "yes" } else { "no" },
        if resolved { "yes" } else { "no" }
    );
    if let Some((slope, se)) = weighted_slope(&rows) {
        println!(
            "weighted least-squares slope: {slope:.3} ± {se:.3} ° per unit Bo ({:.1} standard errors)",
            slope / se
        );
    }
    plot_svg(&a, &rows)?;
    println!("error bars: ±2 standard errors (batch means); wrote {}", a.out.display());
    Ok(())
}

/// The slope (° per unit Bo) of the bed angle's straight line fitted with weights 1/se², and
/// its standard error; none for fewer than two distinct Bo or a zero standard error.
fn weighted_slope(rows: &[Row]) -> Option<(f64, f64)> {
    let w: Vec<f64> = rows.iter().map(|r| 1.0 / (r.angle.1 * r.angle.1)).collect();
    if rows.len() < 2 || w.iter().any(|w| !w.is_finite()) {
        return None;
    }
    let sw: f64 = w.iter().sum();
    let xm = rows.iter().zip(&w).map(|(r, w)| w * r.bo).sum::<f64>() / sw;
    let ym = rows.iter().zip(&w).map(|(r, w)| w * r.angle.0).sum::<f64>() / sw;
    let sxx: f64 = rows.iter().zip(&w).map(|(r, w)| w * (r.bo - xm).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = rows.iter().zip(&w).map(|(r, w)| w * (r.bo - xm) * (r.angle.0 - ym)).sum::<f64>() / sxx;
    Some((slope, (1.0 / sxx).sqrt()))
}

/// A point of the figure: Bo and (mean, standard error) of an angle.
type Point = (f64, (f64, f64));

fn plot_svg(a: &Args, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        root.fill(&WHITE)?;
        let x_max = rows.iter().map(|p| p.bo).fold(0.0, f64::max).max(0.1) * 1.08;
        let x_lo = -0.04 * x_max;
        let lo = |(m, se): (f64, f64)| m - 2.0 * se;
        let hi = |(m, se): (f64, f64)| m + 2.0 * se;
        let all = rows.iter().flat_map(|r| std::iter::once(r.angle).chain(r.surface.filter(|s| s.0.is_finite())));
        let y_lo = all.clone().map(lo).fold(f64::INFINITY, f64::min) - 1.0;
        let y_hi = all.map(hi).fold(f64::NEG_INFINITY, f64::max) + 1.0;
        let what = match a.model {
            Model::Bridge => "liquid bridge",
            Model::Sjkr => "sjkr",
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Bed angle against Bond number ({what}), {} m slice of the reference drum, 10 rpm", a.length),
                ("sans-serif", 15),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d(x_lo..x_max, y_lo..y_hi)?;
        chart
            .configure_mesh()
            .x_desc("Bond number Bo = largest cohesive force / particle weight")
            .y_desc("bed angle (°)")
            .x_label_formatter(&plot::tick_label)
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()?;
        let series: [(&str, RGBColor, Vec<Point>); 2] = [
            ("centre of mass (bed_angle_degrees)", BLUE, rows.iter().map(|r| (r.bo, r.angle)).collect()),
            (
                "fitted free surface",
                RED,
                rows.iter().filter_map(|r| r.surface.filter(|s| s.0.is_finite()).map(|s| (r.bo, s))).collect(),
            ),
        ];
        for (label, colour, pts) in series {
            chart.draw_series(
                pts.iter().map(|&(x, s)| PathElement::new(vec![(x, lo(s)), (x, hi(s))], colour.stroke_width(1))),
            )?;
            chart
                .draw_series(LineSeries::new(pts.iter().map(|&(x, s)| (x, s.0)), colour.stroke_width(2)))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
            chart.draw_series(pts.iter().map(|&(x, s)| Circle::new((x, s.0), 4, colour.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    drumdem::fs::write_atomic(a.out.join("cohesive_bed_angle.svg"), svg.as_bytes())?;
    Ok(())
}
