//! The reference drum of Third et al. (2010) with lifters: Table 1's 11 220 spheres in the
//! 100 mm × 152 mm drum, carrying `N` straight lifters along its full length.
//!
//! ```text
//! cargo run --release --example lifters -- [--seconds S] [--lifters N] [--rpm R]
//!     [--height M] [--thickness M] [--ends periodic|capped] [--threads N] [--every S]
//!     [--vtk DIR] [--vtk-every S] [--compare K] [--warm S]
//! ```
//! Defaults: 0.3 s at 10 rpm, 6 lifters 10 mm high and 5 mm thick, periodic ends. Prints
//! the kinetic energy, the bed angle, the share of particles above the axis (what the
//! lifters carry up) and the throughput. `--vtk DIR` writes particle frames, the drum
//! surface with its lifters turning (`surface.pvd`) and the force chains (`contacts.pvd`).
//!
//! `--compare K` measures the cost of the lifters instead: K alternating pairs of runs, the
//! lifter drum and the smooth drum with the same fill, each `--warm` seconds untimed (the
//! bed settles) then `--seconds` timed, and prints particle-steps per second of both and
//! their ratio, pair by pair and the median.

use std::time::Instant;

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use drumdem::geometry::{LifterDrum, Lifters};
use drumdem::measure::{bed_angle_degrees, free_surface_angle_degrees};
use drumdem::prelude::*;
use drumdem::{Ends, Geometry};

struct Args {
    seconds: f64,
    lifters: u16,
    rpm: f64,
    height: f64,
    thickness: f64,
    ends: String,
    threads: usize,
    every: f64,
    vtk: Option<String>,
    vtk_every: f64,
    compare: usize,
    warm: f64,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        seconds: 0.3,
        lifters: 6,
        rpm: 10.0,
        height: 0.010,
        thickness: 0.005,
        ends: "periodic".into(),
        threads: 0,
        every: 0.05,
        vtk: None,
        vtk_every: 0.01,
        compare: 0,
        warm: 0.5,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |v: String, name: &str| cli::number(name, &v);
        match flag.as_str() {
            "--seconds" => a.seconds = num(value()?, "--seconds")?,
            "--lifters" => a.lifters = cli::whole("--lifters", &value()?)?,
            "--rpm" => a.rpm = num(value()?, "--rpm")?,
            "--height" => a.height = num(value()?, "--height")?,
            "--thickness" => a.thickness = num(value()?, "--thickness")?,
            "--ends" => a.ends = value()?,
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--every" => a.every = num(value()?, "--every")?,
            "--vtk" => a.vtk = Some(value()?),
            "--vtk-every" => a.vtk_every = num(value()?, "--vtk-every")?,
            "--compare" => a.compare = cli::whole("--compare", &value()?)?,
            "--warm" => a.warm = num(value()?, "--warm")?,
            "-h" | "--help" => cli::help(
                "The reference drum with lifters turning with the shell.",
                "lifters [--seconds S] [--lifters N] [--rpm R] [--height M] [--thickness M] [--ends periodic|capped] \
                 [--threads N] [--every S] [--vtk DIR] [--vtk-every S] [--compare K] [--warm S]",
                &[
                    ("--seconds S", "simulated time to run, s (default 0.3)"),
                    ("--lifters N", "number of lifter bars (default 6)"),
                    ("--rpm R", "drum speed, rpm (default 10)"),
                    ("--height M", "lifter height, m (default 0.010)"),
                    ("--thickness M", "lifter thickness, m (default 0.005)"),
                    ("--ends periodic|capped", "the drum's ends (default periodic)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--every S", "simulated time between printed rows, s (default 0.05)"),
                    ("--vtk DIR", "write ParaView frames, surface and contacts into DIR (default: none)"),
                    ("--vtk-every S", "simulated time between frames, s (default 0.01)"),
                    (
                        "--compare K",
                        "time K alternating pairs of runs, lifters against the smooth drum (default 0: one run)",
                    ),
                    ("--warm S", "untimed settling of each run of --compare, s (default 0.5)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    for (name, v) in [("--seconds", a.seconds), ("--warm", a.warm)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{name} must be a finite number >= 0, got {v}"));
        }
    }
    for (name, v) in [("--every", a.every), ("--vtk-every", a.vtk_every)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} must be > 0, got {v}"));
        }
    }
    // Every duration in whole steps of Table 1's dt, at most 2^53 of them: a huge value is
    // refused here, not run as a loop that never ends.
    for (name, v) in [("--seconds", a.seconds), ("--warm", a.warm), ("--every", a.every), ("--vtk-every", a.vtk_every)]
    {
        cli::steps(name, v, DT)?;
    }
    if !a.rpm.is_finite() {
        return Err(format!("--rpm must be finite, got {}", a.rpm));
    }
    if a.ends != "periodic" && a.ends != "capped" {
        return Err(format!("--ends must be periodic or capped, got {}", a.ends));
    }
    Ok(a)
}

/// Table 1's time step, which the builder keeps (s).
const DT: f64 = 1e-5;

fn builder<G: Geometry>(a: &Args, g: G) -> SimulationBuilder<LinearSpringDashpot, G> {
    SimulationBuilder::new().geometry(g).fill(Fill::table1()).seed(1).threads(a.threads)
}

/// Share of particles with their centre above the drum axis.
fn lifted(p: &Particles) -> f64 {
    p.positions().iter().filter(|x| x.y > 0.0).count() as f64 / p.len() as f64
}

fn run<E: Ends>(a: &Args, drum: Drum<E>) -> Result<(), Box<dyn std::error::Error>> {
    let geometry = LifterDrum::new(drum, Lifters::new(a.lifters, a.height, a.thickness));
    if a.compare > 0 {
        return compare(a, geometry);
    }
    let t0 = Instant::now();
    let mut sim = builder(a, geometry).build()?;
    let n = sim.particles().len();
    println!(
        "drumdem lifter drum: {n} particles, R = {} m, L = {} m, {} ends, {} rpm, {} lifters {} m high and {} m \
         thick, dt = {:e} s, {} threads (built in {:.2} s)",
        drum.radius,
        drum.length,
        E::NAME,
        a.rpm,
        a.lifters,
        a.height,
        a.thickness,
        sim.dt(),
        sim.threads(),
        t0.elapsed().as_secs_f64()
    );
    let mut vtk = None;
    if let Some(dir) = &a.vtk {
        // Force chains from the forces the steps apply, lifter and shell contacts included.
        sim.record_contacts(true);
        let out = drumdem::vtk::VtkOutput::new(dir)?.with_surface(geometry).with_applied_contacts();
        let every = cli::steps("--vtk-every", a.vtk_every, sim.dt())?.max(1);
        vtk = Some(sim.attach(every, out)?);
        println!("writing ParaView frames every {every} steps to {dir}: particles.pvd, surface.pvd, contacts.pvd");
    }
    // The free surface's slope (robust to the lifters and the particles they throw) and the
    // centroid angle, which reads several degrees high with lifters.
    println!(
        "{:>8} {:>12} {:>13} {:>14} {:>14} {:>12}",
        "t [s]", "KE [J]", "surface [deg]", "centroid [deg]", "above axis [%]", "p-steps/s"
    );
    let chunk = cli::steps("--every", a.every, sim.dt())?.max(1);
    let total = cli::steps("--seconds", a.seconds, sim.dt())?;
    let (mut done, start) = (0u64, Instant::now());
    while done < total {
        let k = chunk.min(total - done);
        let t = Instant::now();
        sim.run_steps(k)?;
        done += k;
        let rate = (n as u64 * k) as f64 / t.elapsed().as_secs_f64();
        // A failed ParaView write stops the run, not a silent gap in the frames.
        if let Some(e) = vtk.and_then(|id| sim.observer::<drumdem::vtk::VtkOutput>(id)).and_then(|o| o.error()) {
            return Err(format!("ParaView output failed: {e}").into());
        }
        let p = sim.particles();
        println!(
            "{:>8.3} {:>12.4e} {:>13} {:>14.2} {:>14.2} {:>12.3e}",
            sim.time(),
            p.kinetic_energy(),
            free_surface_angle_degrees(p).map_or("n/a".into(), |a| format!("{a:.2}")),
            bed_angle_degrees(p),
            100.0 * lifted(p),
            rate
        );
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{done} steps of {n} particles in {wall:.1} s: {:.3e} particle-steps/s",
        (n as u64 * done) as f64 / wall.max(1e-9)
    );
    Ok(())
}

/// Particle-steps per second over `--seconds` after `--warm` untimed.
fn measure<G: Geometry>(a: &Args, g: G) -> Result<f64, Box<dyn std::error::Error>> {
    let mut sim = builder(a, g).build()?;
    sim.run_steps(cli::steps("--warm", a.warm, sim.dt())?)?;
    let steps = cli::steps("--seconds", a.seconds, sim.dt())?.max(1);
    let t = Instant::now();
    sim.run_steps(steps)?;
    Ok((sim.particles().len() as u64 * steps) as f64 / t.elapsed().as_secs_f64())
}

fn compare<E: Ends>(a: &Args, geometry: LifterDrum<E>) -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "lifters against the smooth drum: {} lifters, {} rpm, {} ends, {} threads, {} s warm + {} s timed each, {} \
         alternating pairs",
        a.lifters,
        a.rpm,
        E::NAME,
        a.threads,
        a.warm,
        a.seconds,
        a.compare
    );
    println!("| pair | lifters (p-steps/s) | smooth (p-steps/s) | lifters / smooth |");
    println!("|---|---|---|---|");
    let mut ratios = Vec::new();
    for k in 0..a.compare {
        let with = measure(a, geometry)?;
        let without = measure(a, *geometry.drum())?;
        ratios.push(with / without);
        println!("| {} | {with:.3e} | {without:.3e} | {:.3} |", k + 1, with / without);
    }
    ratios.sort_by(f64::total_cmp);
    let k = ratios.len();
    let median = if k % 2 == 1 { ratios[k / 2] } else { 0.5 * (ratios[k / 2 - 1] + ratios[k / 2]) };
    println!("median throughput ratio, lifters / smooth: {median:.3}");
    Ok(())
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    let omega = rpm(a.rpm);
    let r = if a.ends == "capped" {
        run(&a, Drum::<Capped>::table1().with_omega(omega))
    } else {
        run(&a, Drum::<Periodic>::table1().with_omega(omega))
    };
    if let Err(e) = r {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
