//! The bed angle of the reference drum's slice with grains of different shapes and the same
//! volume: spheres, dimers, tetrahedral 4-sphere clumps (and trimers, 5-sphere rocks), with
//! the cost per member sphere against spheres alone, measured side by side in one run.
//!
//! ```text
//! cargo run --release --example shapes -- [--shapes sphere,dimer,tetrahedron] [--settle S]
//!       [--measure S] [--batch S] [--length M] [--dt S] [--seed N] [--threads N] [--out DIR]
//! ```
//! A periodic slice of the reference drum (radius 0.05 m, length 0.02 m by default) at 10
//! rpm with Table 1's law, filled with 11 220 × length / 0.152 grains, each of the volume of
//! a Table 1 sphere (volume-equivalent diameters 2.85–3.15 mm, 2500 kg/m³): the same solid
//! volume and fill level for every shape. Shapes (`drumdem::particles::clump::ClumpTemplate`):
//! `sphere`, `dimer` (two spheres, centres one radius apart), `trimer` (three in a line, one
//! radius apart), `tetrahedron` (four at the corners of a tetrahedron of edge one radius),
//! `rock` (the 5-sphere template). For each shape it turns the drum for `--settle` seconds
//! (default 0.5), then samples the bed angle of the grains' centres of mass
//! (`bed_angle_degrees` of `Simulation::grains`) every 0.01 s for `--measure` seconds
//! (default 1), and reports each mean with its standard error from batch means of `--batch`
//! seconds (default 0.2, at least two batches), and the CPU seconds (user + system) per
//! simulated second and per million member-sphere steps, whose ratio to the spheres' is the
//! cost per member sphere. Writes `shapes_bed_angle.csv` and `shapes_bed_angle.svg` (error
//! bars ±2 standard errors) to `DIR` (default `out/shapes`).

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;
#[allow(dead_code)]
#[path = "common/plot.rs"]
mod plot;
#[allow(dead_code)]
#[path = "common/stats.rs"]
mod stats;

use std::fmt::Write;
use std::time::Instant;

use drumdem::particles::clump::ClumpTemplate;
use drumdem::prelude::*;
use plotters::prelude::*;

struct Args {
    shapes: Vec<String>,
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
/// The shapes this example knows.
const SHAPES: [&str; 5] = ["sphere", "dimer", "trimer", "tetrahedron", "rock"];

fn parse() -> Result<Args, String> {
    let mut a = Args {
        shapes: vec!["sphere".into(), "dimer".into(), "tetrahedron".into()],
        settle: 0.5,
        measure: 1.0,
        batch: 0.2,
        length: 0.02,
        dt: 1e-5,
        seed: 1,
        threads: 0,
        out: "out/shapes".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |v: String, what: &str| cli::number(what, &v);
        match flag.as_str() {
            "--shapes" => a.shapes = value()?.split(',').map(str::to_string).collect(),
            "--settle" => a.settle = num(value()?, "--settle")?,
            "--measure" => a.measure = num(value()?, "--measure")?,
            "--batch" => a.batch = num(value()?, "--batch")?,
            "--length" => a.length = num(value()?, "--length")?,
            "--dt" => a.dt = num(value()?, "--dt")?,
            "--seed" => a.seed = cli::whole("--seed", &value()?)?,
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--out" => a.out = value()?.into(),
            "-h" | "--help" => cli::help(
                "The bed angle of a periodic slice of the reference drum with grains of several shapes of the same \
                 volume, and the cost per member sphere against spheres.",
                "shapes [--shapes A,B,...] [--settle S] [--measure S] [--batch S] [--length M] [--dt S] [--seed N] \
                 [--threads N] [--out DIR]",
                &[
                    (
                        "--shapes A,B,...",
                        "of sphere, dimer, trimer, tetrahedron, rock (default sphere,dimer,tetrahedron)",
                    ),
                    ("--settle S", "simulated time turning before measuring, s (default 0.5)"),
                    ("--measure S", "simulated time of the measurement, s (default 1)"),
                    ("--batch S", "batch length of the batch means, s (default 0.2)"),
                    ("--length M", "periodic drum length, m (default 0.02)"),
                    ("--dt S", "time step, s (default 1e-5)"),
                    ("--seed N", "fill and orientation seed (default 1)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--out DIR", "where shapes_bed_angle.csv and .svg go (default out/shapes)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if let Some(s) = a.shapes.iter().find(|s| !SHAPES.contains(&s.as_str())) {
        return Err(format!("--shapes: {s}: expected one of {}", SHAPES.join(", ")));
    }
    if a.shapes.is_empty() {
        return Err("--shapes: expected at least one shape".into());
    }
    cli::sampled_run(a.settle, a.measure, a.batch, a.length, a.dt, SAMPLE)?;
    cli::steps("--settle", a.settle, a.dt)?;
    cli::steps("--measure", a.measure, a.dt)?;
    cli::out_dir("--out", &a.out)?;
    Ok(a)
}

/// The template of a shape (unit sphere radius; the builder scales each grain to its volume).
fn template(shape: &str) -> drumdem::Result<Option<ClumpTemplate>> {
    Ok(match shape {
        "dimer" => Some(ClumpTemplate::dimer(1.0, 1.0)?),
        "trimer" => Some(ClumpTemplate::trimer(1.0, 1.0)?),
        "tetrahedron" => Some(ClumpTemplate::tetrahedron(1.0, 1.0)?),
        "rock" => Some(ClumpTemplate::rock(1.0)?),
        _ => None,
    })
}

fn build(a: &Args, shape: &str) -> drumdem::Result<Simulation<LinearSpringDashpot, Drum<drumdem::geometry::Periodic>>> {
    let count = (11_220.0 * a.length / 0.152).round() as usize;
    let mut species = Species::new(shape, 2500.0, SizeDistribution::table1());
    if let Some(t) = template(shape)? {
        species = species.with_shape(t);
    }
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.05, a.length, rpm(10.0)))
        .species(species)
        .gravity(vec3(0.0, -9.81, 0.0))
        .fill(Fill::lattice(count))
        .dt(a.dt)
        .seed(a.seed)
        .threads(a.threads)
        .build()
}

struct Row {
    shape: String,
    grains: usize,
    spheres: usize,
    angle: (f64, f64),
    cpu_per_s: f64,
    cpu_per_msphere_step: f64,
}

fn run(a: &Args, shape: &str, batch: usize) -> drumdem::Result<Row> {
    let mut sim = build(a, shape)?;
    sim.run_for(a.settle)?;
    let (cpu0, t0, wall0) = (stats::cpu_seconds(), sim.time(), Instant::now());
    let steps0 = sim.steps();
    let mut angles = Vec::new();
    let samples = (a.measure / SAMPLE).round() as usize;
    for _ in 0..samples {
        sim.run_for(SAMPLE)?;
        angles.push(bed_angle_degrees(sim.grains()));
    }
    let wall = wall0.elapsed().as_secs_f64();
    let cpu = match (cpu0, stats::cpu_seconds()) {
        (Some(c0), Some(c1)) => c1 - c0,
        _ => wall * stats::threads(a.threads) as f64,
    };
    let sphere_steps = (sim.steps() - steps0) as f64 * sim.particles().len() as f64;
    Ok(Row {
        shape: shape.to_string(),
        grains: sim.grains().len(),
        spheres: sim.particles().len(),
        angle: stats::batch_mean(&angles, batch),
        cpu_per_s: cpu / (sim.time() - t0),
        cpu_per_msphere_step: cpu / sphere_steps * 1e6,
    })
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    if let Err(e) = run_all(a) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run_all(a: Args) -> Result<(), Box<dyn std::error::Error>> {
    // Every shape built (its fill and checks) before the first run.
    for s in &a.shapes {
        build(&a, s).map_err(|e| format!("{s}: {e}"))?;
    }
    let batch = (a.batch / SAMPLE).round() as usize;
    println!(
        "slice {} m at 10 rpm, settle {} s, measure {} s, batches {} s, {} thread(s)",
        a.length,
        a.settle,
        a.measure,
        cli::show(batch as f64 * SAMPLE),
        stats::threads(a.threads)
    );
    println!(
        "| shape | grains | spheres | bed angle (°) | CPU s per simulated s | CPU µs per sphere-step | per sphere vs spheres |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut csv = String::new();
    writeln!(csv, "shape,grains,spheres,bed_angle_deg,bed_angle_se_deg,cpu_s_per_simulated_s,cpu_us_per_sphere_step")?;
    let mut rows: Vec<Row> = Vec::new();
    for s in &a.shapes {
        let row = run(&a, s, batch)?;
        let base = rows.iter().find(|r| r.shape == "sphere").map(|r| r.cpu_per_msphere_step);
        let ratio = base.map_or("–".to_string(), |b| format!("{:.2}", row.cpu_per_msphere_step / b));
        let (m, se) = row.angle;
        println!(
            "| {} | {} | {} | {m:.2} ± {se:.2} | {:.0} | {:.3} | {ratio} |",
            row.shape, row.grains, row.spheres, row.cpu_per_s, row.cpu_per_msphere_step
        );
        writeln!(
            csv,
            "{},{},{},{m},{se},{},{}",
            row.shape, row.grains, row.spheres, row.cpu_per_s, row.cpu_per_msphere_step
        )?;
        rows.push(row);
    }
    if let Some(sp) = rows.iter().find(|r| r.shape == "sphere") {
        for r in rows.iter().filter(|r| r.shape != "sphere") {
            let d = r.angle.0 - sp.angle.0;
            let se = (r.angle.1.powi(2) + sp.angle.1.powi(2)).sqrt();
            println!("{}: {:+.2}° against spheres ({:.1} combined standard errors)", r.shape, d, d / se);
        }
    }
    drumdem::fs::write_atomic(a.out.join("shapes_bed_angle.csv"), csv.as_bytes())?;
    plot_svg(&a, &rows)?;
    println!("error bars: ±2 standard errors (batch means); wrote {}", a.out.display());
    Ok(())
}

fn plot_svg(a: &Args, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        root.fill(&WHITE)?;
        let lo = |(m, se): (f64, f64)| m - 2.0 * se;
        let hi = |(m, se): (f64, f64)| m + 2.0 * se;
        let y_lo = rows.iter().map(|r| lo(r.angle)).fold(f64::INFINITY, f64::min) - 1.0;
        let y_hi = rows.iter().map(|r| hi(r.angle)).fold(f64::NEG_INFINITY, f64::max) + 1.0;
        let n = rows.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Bed angle by grain shape (equal volume), {} m slice, 10 rpm", a.length),
                ("sans-serif", 15),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d(-0.5..n - 0.5, y_lo..y_hi)?;
        let names: Vec<String> = rows.iter().map(|r| r.shape.clone()).collect();
        chart
            .configure_mesh()
            .x_labels(rows.len())
            .x_label_formatter(&|x| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 {
                    names.get(k as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .x_desc("grain shape")
            .y_desc("bed angle of the centres of mass (°)")
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()?;
        let pts: Vec<(f64, (f64, f64))> = rows.iter().enumerate().map(|(k, r)| (k as f64, r.angle)).collect();
        chart.draw_series(
            pts.iter().map(|&(x, s)| PathElement::new(vec![(x, lo(s)), (x, hi(s))], BLUE.stroke_width(1))),
        )?;
        chart.draw_series(pts.iter().map(|&(x, s)| Circle::new((x, s.0), 5, BLUE.filled())))?;
        root.present()?;
    }
    drumdem::fs::write_atomic(a.out.join("shapes_bed_angle.svg"), svg.as_bytes())?;
    Ok(())
}
