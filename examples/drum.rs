//! The reference drum of Third et al. (2010), Table 1: 11 220 spheres, 10 rpm, periodic or
//! capped ends.
//!
//! ```text
//! cargo run --release --example drum -- [--ends periodic|capped] [--seconds S] [--seed N]
//!                                       [--threads N] [--every S] [--vtk DIR] [--vtk-every S]
//!                                       [--scene FILE] [--quiet] [--hash] [--warn-output]
//! mpirun -np P target/release/examples/drum [same arguments]   # built with --features mpi
//! ```
//! `--hash` prints `state hash <16 hex digits>` after the run: the same for any thread and
//! rank count. Built with `--features mpi` and run under `mpirun` with more than one rank,
//! the drum is split into slabs along its axis (`drumdem::mpi`); rank 0 prints the rows
//! from the gathered state and writes the ParaView frames.
//! `--scene FILE` reads the scene from a TOML file (`examples/table1.toml` is Table 1; see
//! `drumdem::scene`); `--ends`, `--seed` and `--threads`, when given, override it.
//! A progress bar shows simulated time, rate and the remaining wall time; `--quiet` prints
//! only the summary.
//! Prints progress with kinetic energy, bed angle and mean axial displacement, and the
//! throughput in particle-steps per second. `--vtk DIR` writes ParaView frames
//! (`DIR/particles.pvd`, one `.vtp` per `--vtk-every` seconds, default 0.01 s) and the drum
//! surface (`DIR/drum.vtp`); see `drumdem::vtk` for rendering spheres by radius. A frame
//! that cannot be written (a full disk) stops the run with the error and exit status 1;
//! `--warn-output` prints a warning instead and goes on.

use std::io::IsTerminal;
use std::time::Instant;

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use drumdem::measure::{bed_angle_degrees, mean_axial_displacement};
use drumdem::prelude::*;
use drumdem::scene::{EndsKind, Scene};
use drumdem::{Ends, Geometry};
use indicatif::{ProgressBar, ProgressStyle};

struct Args {
    ends: String,
    seconds: f64,
    seed: u64,
    threads: usize,
    every: f64,
    vtk: Option<String>,
    vtk_every: f64,
    scene: Option<String>,
    quiet: bool,
    hash: bool,
    warn_output: bool,
    ends_given: bool,
    seed_given: bool,
    threads_given: bool,
}

fn parse() -> std::result::Result<Args, String> {
    let mut a = Args {
        ends: "periodic".into(),
        seconds: 0.5,
        seed: 1,
        threads: 0,
        every: 0.05,
        vtk: None,
        vtk_every: 0.01,
        scene: None,
        quiet: false,
        hash: false,
        warn_output: false,
        ends_given: false,
        seed_given: false,
        threads_given: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--ends" => {
                a.ends = value()?;
                a.ends_given = true;
            }
            "--scene" => a.scene = Some(value()?),
            "--quiet" => a.quiet = true,
            "--hash" => a.hash = true,
            "--warn-output" => a.warn_output = true,
            "--seconds" => a.seconds = cli::number("--seconds", &value()?)?,
            "--seed" => {
                a.seed = cli::whole("--seed", &value()?)?;
                a.seed_given = true;
            }
            "--threads" => {
                a.threads = cli::whole("--threads", &value()?)?;
                a.threads_given = true;
            }
            "--every" => a.every = cli::number("--every", &value()?)?,
            "--vtk" => a.vtk = Some(value()?),
            "--vtk-every" => a.vtk_every = cli::number("--vtk-every", &value()?)?,
            "-h" | "--help" => cli::help(
                "The reference drum of Third et al. (2010), Table 1: 11 220 spheres at 10 rpm.",
                "drum [--ends periodic|capped] [--seconds S] [--seed N] [--threads N] [--every S] [--vtk DIR] \
                 [--vtk-every S] [--scene FILE] [--quiet] [--hash] [--warn-output]",
                &[
                    ("--ends periodic|capped", "the drum's ends (default periodic)"),
                    ("--seconds S", "simulated time to run, s (default 0.5)"),
                    ("--seed N", "seed of the lattice fill's velocities (default 1)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--every S", "simulated time between printed rows, s (default 0.05)"),
                    ("--vtk DIR", "write ParaView frames and the drum's surface into DIR (default: none)"),
                    ("--vtk-every S", "simulated time between frames, s (default 0.01)"),
                    (
                        "--scene FILE",
                        "read the scene from a TOML file (default: Table 1); --ends, --seed, --threads override it",
                    ),
                    ("--quiet", "print only the summary"),
                    ("--hash", "print the state hash after the run"),
                    (
                        "--warn-output",
                        "a frame that cannot be written warns and the run goes on (default: the run stops, exit 1)",
                    ),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if !(a.seconds >= 0.0 && a.seconds.is_finite()) {
        return Err(format!("--seconds must be a finite number >= 0, got {}", a.seconds));
    }
    if !(a.every > 0.0 && a.every.is_finite()) {
        return Err(format!("--every must be > 0, got {}", a.every));
    }
    if !(a.vtk_every > 0.0 && a.vtk_every.is_finite()) {
        return Err(format!("--vtk-every must be > 0, got {}", a.vtk_every));
    }
    Ok(a)
}

/// What a ParaView frame that cannot be written does: stop the run with the error (exit
/// status 1), or with `--warn-output` print a warning and go on.
fn output_policy(args: &Args) -> drumdem::OutputFailure {
    if args.warn_output { drumdem::OutputFailure::Warn } else { drumdem::OutputFailure::Stop }
}

/// The communicator the run is split over (a single process without the `mpi` feature).
#[cfg(feature = "mpi")]
type World = drumdem::mpi::SimpleCommunicator;
#[cfg(not(feature = "mpi"))]
type World = ();

fn run<E: Ends>(
    args: &Args,
    builder: SimulationBuilder<LinearSpringDashpot, Drum<E>>,
    world: &World,
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    Drum<E>: Geometry,
{
    let t0 = Instant::now();
    let mut sim = builder.build()?;
    #[cfg(feature = "mpi")]
    {
        use drumdem::mpi::traits::Communicator;
        if world.size() > 1 {
            return run_ranks(args, sim, world);
        }
    }
    let _ = world;
    let drum = *sim.geometry();
    let n = sim.particles().len();
    println!(
        "drumdem reference drum: {n} particles, R = {} m, L = {} m, {} ends, {:.2} rpm, dt = {:e} s, {} threads (built in {:.2} s)",
        drum.radius,
        drum.length,
        E::NAME,
        drum.omega * 60.0 / std::f64::consts::TAU,
        sim.dt(),
        sim.threads(),
        t0.elapsed().as_secs_f64()
    );
    let z0: Vec<f64> = (0..n).map(|i| sim.particles().unwrapped_z(i)).collect();
    let vtk = match &args.vtk {
        Some(dir) => {
            let out = drumdem::vtk::VtkOutput::new(dir)?.on_failure(output_policy(args));
            drumdem::vtk::write_drum(std::path::Path::new(dir).join("drum.vtp"), &drum, 0.0)?;
            let every = cli::steps("--vtk-every", args.vtk_every, sim.dt())?.max(1);
            println!("writing ParaView frames every {every} steps to {dir}/particles.pvd");
            Some(sim.attach(every, out)?)
        }
        None => None,
    };
    let total = cli::steps("--seconds", args.seconds, sim.dt())?;
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(total) };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {msg}  {per_sec:>12} steps  ETA {eta}").expect("valid template"),
    );
    // Rows go to stdout; above the bar (which draws on stderr) only when stdout is that
    // terminal, so `drum > angle.txt` gets every row while the bar stays on the screen.
    let rows_to_stdout = bar.is_hidden() || !std::io::stdout().is_terminal();
    let say = |line: String| {
        if args.quiet {
        } else if rows_to_stdout {
            println!("{line}");
        } else {
            bar.println(line);
        }
    };
    say(format!(
        "{:>8} {:>12} {:>10} {:>14} {:>12} {:>14}",
        "t [s]", "KE [J]", "angle[deg]", "<dz> [m]", "rebuilds", "p-steps/s"
    ));
    let chunk = cli::steps("--every", args.every, sim.dt())?.max(1);
    let start = Instant::now();
    let mut done = 0;
    while done < total {
        let k = chunk.min(total - done);
        let t = Instant::now();
        sim.run_steps(k)?;
        done += k;
        bar.set_position(done);
        bar.set_message(format!("t = {:.3} / {:.3} s", sim.time(), args.seconds));
        let rate = (n as u64 * k) as f64 / t.elapsed().as_secs_f64();
        let p = sim.particles();
        say(format!(
            "{:>8.3} {:>12.4e} {:>10.1} {:>14.3e} {:>12} {:>14.3e}",
            sim.time(),
            p.kinetic_energy(),
            bed_angle_degrees(p),
            mean_axial_displacement(p, &z0),
            sim.neighbours().builds(),
            rate
        ));
    }
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let ps = (n as u64 * total) as f64 / wall;
    println!(
        "done: {total} steps of {n} particles in {wall:.1} s: {ps:.3e} particle-steps/s; {:.1} rebuilds per 1000 steps; {} contacts ({:.2} per particle)",
        1000.0 * sim.neighbours().builds() as f64 / total.max(1) as f64,
        sim.contacts().len(),
        2.0 * sim.contacts().len() as f64 / n as f64
    );
    println!(
        "pair list: {} pairs ({:.2} per particle)",
        sim.neighbours().len(),
        sim.neighbours().len() as f64 / n as f64
    );
    if let Some(id) = vtk {
        let out = sim.observer::<drumdem::vtk::VtkOutput>(id).expect("vtk observer");
        if let Some(e) = out.error() {
            eprintln!("warning: ParaView output failed: {e}");
        }
        println!("wrote {} ParaView frames", out.frames().len());
    }
    let st = sim.stage_times();
    // (No stage timed at all after a run of 0 s: no shares to print.)
    if st.total() > 0.0 {
        let pct = |x: f64| 100.0 * x / st.total();
        println!(
            "time per stage: contact forces with the fused integrator update {:.1} %, rebuild {:.1} %, separate wrap {:.1} %, other {:.1} %",
            pct(st.forces),
            pct(st.rebuild),
            pct(st.wrap),
            pct(st.other)
        );
    }
    if args.hash {
        println!("state hash {:016x}", sim.state_hash());
    }
    Ok(())
}

/// The run split over the ranks of `world`: rows from the state gathered on rank 0.
#[cfg(feature = "mpi")]
fn run_ranks<E: Ends>(
    args: &Args,
    sim: Simulation<LinearSpringDashpot, Drum<E>>,
    world: &World,
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    Drum<E>: Geometry,
{
    let n = sim.particles().len();
    let (dt, threads) = (sim.dt(), sim.threads());
    let z0: Vec<f64> = (0..n).map(|i| sim.particles().unwrapped_z(i)).collect();
    let mut d = drumdem::mpi::Domain::new(sim, world)?;
    let root = d.rank() == 0;
    if root {
        println!("drumdem reference drum: {n} particles, {} ends, {} ranks of {threads} threads", E::NAME, d.size());
    }
    let vtk = match &args.vtk {
        Some(dir) => {
            let every = cli::steps("--vtk-every", args.vtk_every, dt)?.max(1);
            let out = drumdem::vtk::VtkOutput::new(dir)?.on_failure(output_policy(args));
            if root {
                drumdem::vtk::write_drum(std::path::Path::new(dir).join("drum.vtp"), d.local().geometry(), 0.0)?;
            }
            d.attach(every, out)?
        }
        None => None,
    };
    if root && !args.quiet {
        println!("{:>8} {:>12} {:>10} {:>14} {:>14}", "t [s]", "KE [J]", "angle[deg]", "<dz> [m]", "p-steps/s");
    }
    let chunk = cli::steps("--every", args.every, dt)?.max(1);
    let total = cli::steps("--seconds", args.seconds, dt)?;
    let start = Instant::now();
    let mut done = 0;
    while done < total {
        let k = chunk.min(total - done);
        let t = Instant::now();
        d.run_steps(k)?;
        done += k;
        let rate = (n as u64 * k) as f64 / t.elapsed().as_secs_f64();
        if let Some(view) = d.gather()?.filter(|_| !args.quiet) {
            let p = view.particles();
            println!(
                "{:>8.3} {:>12.4e} {:>10.1} {:>14.3e} {:>14.3e}",
                view.time(),
                p.kinetic_energy(),
                bed_angle_degrees(p),
                mean_axial_displacement(p, &z0),
                rate
            );
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let hash = if args.hash { Some(d.state_hash()?) } else { None };
    if root {
        let s = d.stats();
        println!(
            "done: {total} steps of {n} particles in {wall:.1} s: {:.3e} particle-steps/s; rank 0: {} owned, {} ghosts, {} rebuilds",
            (n as u64 * total) as f64 / wall,
            s.owned,
            s.ghosts,
            s.rebuilds
        );
        if let Some(id) = vtk {
            let out = d.observer::<drumdem::vtk::VtkOutput>(id).expect("vtk observer");
            if let Some(e) = out.error() {
                eprintln!("warning: ParaView output failed: {e}");
            }
            println!("wrote {} ParaView frames", out.frames().len());
        }
        if let Some(h) = hash {
            println!("state hash {h:016x}");
        }
    }
    Ok(())
}

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    #[cfg(feature = "mpi")]
    let universe = match drumdem::mpi::init() {
        Ok(u) => u,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    #[cfg(feature = "mpi")]
    let world = universe.world();
    #[cfg(not(feature = "mpi"))]
    let world = ();
    let r = (|| -> std::result::Result<(), Box<dyn std::error::Error>> {
        let mut scene = match &args.scene {
            Some(f) => Scene::from_file(f)?,
            None => Scene::default(),
        };
        if args.ends_given || args.scene.is_none() {
            scene.drum.ends = match args.ends.as_str() {
                "periodic" => EndsKind::Periodic,
                "capped" => EndsKind::Capped,
                other => return Err(format!("--ends must be periodic or capped, got {other}").into()),
            };
        }
        if args.seed_given || args.scene.is_none() {
            scene.particles.seed = args.seed;
        }
        if args.threads_given || args.scene.is_none() {
            scene.run.threads = args.threads;
        }
        match scene.drum.ends {
            EndsKind::Periodic => run(&args, scene.periodic_builder()?, &world),
            EndsKind::Capped => run(&args, scene.capped_builder()?, &world),
        }
    })();
    if let Err(e) = r {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
