//! The reference drum (Third et al. 2010, Table 1: 11 220 spheres, 10 rpm, periodic ends) with
//! its shell as a triangle mesh, and the same particles in the exact cylinder: bed angle,
//! surface speed and contacts per particle of each with their errors, and the cost of each.
//!
//! ```text
//! cargo run --release --example mesh_drum -- [--seconds S] [--every S] [--batches N]
//!     [--state FILE] [--stl FILE | --segments N --rings N] [--write-stl FILE] [--threads N]
//!     [--bench STEPS [--shells both|exact|mesh]]
//! ```
//! Both runs start from the same spun-up state (`peers/data/state_spun_pbc.data`, shipped).
//! The mesh is the drum's mantle of 240 facets around × 16 along (7 680 triangles, the mesh
//! of the LIGGGHTS decks in `peers/`; its facets lie at most R(1 − cos(π/240)) = 4.3 µm inside
//! the circle, 0.3 % of a particle's radius and below the typical shell overlap), generated
//! and read back through ASCII STL, or read from `--stl`. The read-outs are sampled every
//! `--every` s; each one's error is the standard error of `--batches` batch means (batches
//! of the run's length / N: far longer than the bed angle's correlation time of about 0.1 s).
//! `--bench STEPS` times STEPS steps of each after 2 000 untimed ones instead (what
//! `scripts/bench_mesh_vs_liggghts.sh` runs beside LIGGGHTS with the same STL).

use std::time::Instant;

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;
#[allow(dead_code)]
#[path = "common/stats.rs"]
mod stats;

use drumdem::geometry::{DrumEnds, MeshWall, Meshed, TriangleMesh};
use drumdem::io::read_lammps_data;
use drumdem::measure::{bed_angle_degrees, free_surface_angle_degrees, surface_speed};
use drumdem::prelude::*;

struct Args {
    seconds: f64,
    every: f64,
    batches: usize,
    state: String,
    stl: Option<String>,
    segments: u32,
    rings: u32,
    write_stl: Option<String>,
    threads: usize,
    bench: Option<u64>,
    shells: String,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        seconds: 0.2,
        every: 0.01,
        batches: 4,
        state: format!("{}/peers/data/state_spun_pbc.data", env!("CARGO_MANIFEST_DIR")),
        stl: None,
        segments: 240,
        rings: 16,
        write_stl: None,
        threads: 0,
        bench: None,
        shells: "both".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--seconds" => a.seconds = cli::number("--seconds", &value()?)?,
            "--every" => a.every = cli::number("--every", &value()?)?,
            "--batches" => a.batches = cli::whole("--batches", &value()?)?,
            "--state" => a.state = value()?,
            "--stl" => a.stl = Some(value()?),
            "--segments" => a.segments = cli::whole("--segments", &value()?)?,
            "--rings" => a.rings = cli::whole("--rings", &value()?)?,
            "--write-stl" => a.write_stl = Some(cli::out_file("--write-stl", value()?)?.display().to_string()),
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--bench" => a.bench = Some(cli::step_count("--bench", &value()?)?),
            "--shells" => {
                a.shells = value()?;
                if !["both", "exact", "mesh"].contains(&a.shells.as_str()) {
                    return Err(format!("--shells: {}: expected both, exact or mesh", a.shells));
                }
            }
            "-h" | "--help" => cli::help(
                "The reference drum with a meshed shell and with the exact cylinder, from the same particles: \
                 bed angle, surface speed, contacts and cost of each.",
                "mesh_drum [--seconds S] [--every S] [--batches N] [--state FILE] [--stl FILE | --segments N --rings N] \
                 [--write-stl FILE] [--threads N] [--bench STEPS [--shells both|exact|mesh]]",
                &[
                    ("--seconds S", "simulated time of each run, s (default 0.2)"),
                    ("--every S", "interval between read-outs, s (default 0.01)"),
                    ("--batches N", "batches for the errors of the means, >= 2 (default 4)"),
                    ("--state FILE", "the start, a LAMMPS data file (default peers/data/state_spun_pbc.data)"),
                    ("--stl FILE", "the shell's mesh, STL in metres (default: generated, --segments x --rings)"),
                    ("--segments N", "facets around the generated mesh (default 240)"),
                    ("--rings N", "facets along the generated mesh (default 16)"),
                    ("--write-stl FILE", "also write the mesh used as ASCII STL (default: none)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--bench STEPS", "time STEPS steps of each after 2000 untimed ones, no read-outs (default: off)"),
                    ("--shells both|exact|mesh", "with --bench, which shells to time (default both)"),
                ],
            ),
            other => return Err(format!("unknown flag {other} (see --help)")),
        }
    }
    if !(a.seconds.is_finite() && a.seconds > 0.0) {
        return Err(format!("--seconds must be > 0, got {}", cli::show(a.seconds)));
    }
    if !(a.every.is_finite() && a.every > 0.0 && a.every <= a.seconds) {
        return Err(format!("--every must lie in (0, --seconds], got {}", cli::show(a.every)));
    }
    if a.batches < 2 {
        return Err(format!("--batches must be at least 2, got {}", a.batches));
    }
    Ok(a)
}

/// Mean and standard error of the means of `n` equal batches of `x`.
fn batch_mean(x: &[f64], n: usize) -> (f64, f64) {
    let len = x.len() / n;
    let means: Vec<f64> = (0..n).map(|b| x[b * len..(b + 1) * len].iter().sum::<f64>() / len as f64).collect();
    let m = means.iter().sum::<f64>() / n as f64;
    let var = means.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1) as f64;
    (m, (var / n as f64).sqrt())
}

/// What one run measured: the read-outs' series, and its cost.
struct Run {
    series: [Vec<f64>; 4],
    rate: f64,
    cpu_per_second: f64,
}

const NAMES: [&str; 4] =
    ["bed angle (centroid), deg", "free-surface angle, deg", "surface speed, m/s", "contacts per particle"];

fn measure<G: Geometry>(
    a: &Args,
    geometry: G,
    density: f64,
    inits: &[ParticleInit],
) -> Result<Run, Box<dyn std::error::Error>> {
    let mut sim = SimulationBuilder::new()
        .geometry(geometry)
        .density(density)
        .add_particles(inits.iter().cloned())
        .threads(a.threads)
        .build()?;
    let n = sim.particles().len() as f64;
    if let Some(steps) = a.bench {
        sim.run_steps(2000)?;
        let (t, c) = (Instant::now(), stats::cpu_seconds().unwrap_or(0.0));
        sim.run_steps(steps)?;
        let wall = t.elapsed().as_secs_f64();
        let sim_s = steps as f64 * sim.dt();
        return Ok(Run {
            series: Default::default(),
            rate: n * steps as f64 / wall,
            cpu_per_second: (stats::cpu_seconds().unwrap_or(0.0) - c) / sim_s,
        });
    }
    let samples = (a.seconds / a.every).round().max(1.0) as usize;
    let mut series: [Vec<f64>; 4] = Default::default();
    let (t, c) = (Instant::now(), stats::cpu_seconds().unwrap_or(0.0));
    for _ in 0..samples {
        sim.run_for(a.every)?;
        let p = sim.particles();
        series[0].push(bed_angle_degrees(p));
        series[1].push(free_surface_angle_degrees(p).unwrap_or(f64::NAN));
        series[2].push(surface_speed(p, 0.1));
        series[3].push(2.0 * sim.contacts().len() as f64 / n);
    }
    let wall = t.elapsed().as_secs_f64();
    let steps = sim.steps() as f64;
    Ok(Run { series, rate: n * steps / wall, cpu_per_second: (stats::cpu_seconds().unwrap_or(0.0) - c) / sim.time() })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let atoms = read_lammps_data(&a.state)?;
    let density = atoms.first().ok_or(format!("{}: no atoms", a.state))?.density;
    let inits: Vec<ParticleInit> = atoms.iter().map(|x| x.init).collect();
    let drum = Drum::<Periodic>::table1();
    let mesh = match &a.stl {
        Some(path) => TriangleMesh::read_stl(path)?,
        None => {
            // Generated, then through ASCII STL and back (the file path a user takes).
            let m = TriangleMesh::cylinder(drum.radius, drum.length, a.segments, a.rings)?;
            let path = std::env::temp_dir().join(format!("drumdem-mesh-drum-{}.stl", std::process::id()));
            m.write_stl_ascii(&path)?;
            let back = TriangleMesh::read_stl(&path)?;
            std::fs::remove_file(&path)?;
            back
        }
    };
    if let Some(path) = &a.write_stl {
        mesh.write_stl_ascii(path)?;
    }
    let triangles = mesh.triangles().len();
    let meshed = Meshed::new(DrumEnds::new(drum), MeshWall::new(mesh)?)?;
    println!(
        "{} particles from {}, periodic drum R = {} m, L = {} m, 10 rpm; mesh of {triangles} triangles",
        inits.len(),
        a.state,
        drum.radius,
        drum.length
    );
    if a.bench.is_some() {
        println!("| shell | particle-steps/s | CPU s per simulated s |");
        println!("|---|---|---|");
        let mut rates = Vec::new();
        if a.shells != "mesh" {
            let r = measure(&a, drum, density, &inits)?;
            println!("| exact cylinder | {:.4e} | {:.1} |", r.rate, r.cpu_per_second);
            rates.push(r.rate);
        }
        if a.shells != "exact" {
            let r = measure(&a, meshed, density, &inits)?;
            println!("| mesh | {:.4e} | {:.1} |", r.rate, r.cpu_per_second);
            rates.push(r.rate);
        }
        if let [e, m] = rates[..] {
            println!("mesh / exact cost per particle-step: {:.3}", e / m);
        }
        return Ok(());
    }
    let exact = measure(&a, drum, density, &inits)?;
    let mesh = measure(&a, meshed, density, &inits)?;
    println!("over {} s, read-outs every {} s, errors from {} batch means", a.seconds, a.every, a.batches);
    println!("| read-out | exact cylinder | mesh | mesh − exact | in combined errors |");
    println!("|---|---|---|---|---|");
    for (k, name) in NAMES.iter().enumerate() {
        let (me, se) = batch_mean(&exact.series[k], a.batches);
        let (mm, sm) = batch_mean(&mesh.series[k], a.batches);
        let (d, s) = (mm - me, se.hypot(sm));
        println!("| {name} | {me:.4} ± {se:.4} | {mm:.4} ± {sm:.4} | {d:+.4} | {:.1} σ |", d.abs() / s);
    }
    println!(
        "cost: exact {:.4e}, mesh {:.4e} particle-steps/s ({:.1} and {:.1} CPU s per simulated s); mesh / exact cost {:.3}",
        exact.rate,
        mesh.rate,
        exact.cpu_per_second,
        mesh.cpu_per_second,
        exact.rate / mesh.rate
    );
    Ok(())
}
