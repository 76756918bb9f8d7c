//! The one runner: any scene file, its stages, outputs and checkpoint, with progress lines.
//! With no arguments, the reference drum of Third et al. (2010), Table 1: 11 220 spheres,
//! 10 rpm, periodic ends, 0.5 s.
//!
//! ```text
//! cargo run --release --example drum -- [--scene FILE] [--seconds S] [--ends periodic|capped]
//!     [--seed N] [--threads N] [--every S] [--vtk DIR] [--vtk-every S] [--warn-output]
//!     [--quiet] [--hash]
//! mpirun -np P target/release/examples/drum [same arguments]   # built with --features mpi
//! ```
//! `--scene FILE` reads the scene (`examples/scenes/*.toml`, `examples/table1.toml`; every
//! key in `docs/scene-reference.md`): its law, drum, fill, stages (settle, rotate, change
//! speed) and outputs (ParaView frames, mixing and dispersion CSVs, a checkpoint). With
//! `[output.checkpoint]` the run saves at the interval and, started again, resumes from the
//! checkpoint where it stopped. `--seconds S` ends the run at simulated time S (a scene
//! without `[[stages]]` rotates until then); `--ends`, `--seed` and `--threads`, when
//! given, override the scene. `--hash` prints `state hash <16 hex digits>` after the run:
//! the same for any thread and rank count. Under `mpirun` with more than one rank (feature
//! `mpi`), a scene of the paper's kind (linear law, smooth drum, Adams–Bashforth 3, one
//! rotation) is split into slabs along the axis (`drumdem::mpi`).
//!
//! Every 10 s of wall time a line on stderr (the library's `simulation::Progress`) gives the
//! simulated time, the rate, the time left and the stage; rows on stdout print
//! the kinetic energy, bed angle, mean axial displacement and throughput every `--every`
//! seconds; `--quiet` prints only the summary.

use std::time::Instant;

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use drumdem::measure::{bed_angle_degrees, free_surface_angle_degrees, mean_axial_displacement};
use drumdem::scene::{EndsKind, OnFailureKind, Scene, SceneRun, StageKind, VtkSpec};
use drumdem::simulation::Progress;

const HELP: &str = "\
usage: drum [options]   (no options: Table 1 of Third et al. 2010, periodic, 0.5 s)

  --scene FILE     scene file (TOML; keys in docs/scene-reference.md)       default: Table 1
  --seconds S      end the run at simulated time S, s        default: the scene's stages, or 0.5 s
                   (a scene without [[stages]] rotates until then)
  --ends E         periodic | capped (overrides drum.ends)                  default: periodic
  --seed N         seed of the initial state (overrides particles.seed)     default: 1
  --threads N      threads, 0 = all cores (overrides run.threads)           default: 0
  --every S        one row of read-outs every S s of simulated time         default: 0.05 s
  --vtk DIR        ParaView frames into DIR (particles.pvd, surface.pvd)   default: none
  --vtk-every S    interval between ParaView frames, s                      default: 0.01 s
  --warn-output    a frame that cannot be written (full disk) warns once and
                   the run goes on (sets output.on_failure = \"warn\")        default: stop
  --quiet          print only the summary
  --hash           print the state hash after the run
  -h, --help       this text";

struct Args {
    ends: Option<String>,
    seconds: Option<f64>,
    seed: Option<u64>,
    threads: Option<usize>,
    every: f64,
    vtk: Option<String>,
    vtk_every: f64,
    warn_output: bool,
    scene: Option<String>,
    quiet: bool,
    hash: bool,
}

fn parse() -> std::result::Result<Args, String> {
    let mut a = Args {
        ends: None,
        seconds: None,
        seed: None,
        threads: None,
        every: 0.05,
        vtk: None,
        vtk_every: 0.01,
        warn_output: false,
        scene: None,
        quiet: false,
        hash: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--ends" => a.ends = Some(value()?),
            "--scene" => a.scene = Some(value()?),
            "--quiet" => a.quiet = true,
            "--warn-output" => a.warn_output = true,
            "--hash" => a.hash = true,
            "--seconds" => a.seconds = Some(cli::number("--seconds", &value()?)?),
            "--seed" => a.seed = Some(cli::whole("--seed", &value()?)?),
            "--threads" => a.threads = Some(cli::whole("--threads", &value()?)?),
            "--every" => a.every = cli::number("--every", &value()?)?,
            "--vtk" => a.vtk = Some(value()?),
            "--vtk-every" => a.vtk_every = cli::number("--vtk-every", &value()?)?,
            "-h" | "--help" => {
                println!("{HELP}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument {other} (--help lists the options)")),
        }
    }
    if let Some(s) = a.seconds
        && !(s >= 0.0 && s.is_finite())
    {
        return Err(format!("--seconds must be a finite number >= 0, got {s}"));
    }
    if !(a.every > 0.0 && a.every.is_finite()) {
        return Err(format!("--every must be > 0, got {}", a.every));
    }
    if !(a.vtk_every > 0.0 && a.vtk_every.is_finite()) {
        return Err(format!("--vtk-every must be > 0, got {}", a.vtk_every));
    }
    Ok(a)
}

/// The scene of the arguments: the file (or Table 1) with the overrides applied.
fn scene(args: &Args) -> std::result::Result<Scene, Box<dyn std::error::Error>> {
    let mut scene = match &args.scene {
        Some(f) => Scene::from_file(f)?,
        None => Scene::default(),
    };
    if let Some(e) = &args.ends {
        scene.drum.ends = match e.as_str() {
            "periodic" => EndsKind::Periodic,
            "capped" => EndsKind::Capped,
            other => return Err(format!("--ends must be periodic or capped, got {other}").into()),
        };
    }
    if let Some(s) = args.seed {
        scene.particles.seed = s;
    }
    if let Some(t) = args.threads {
        scene.run.threads = t;
    }
    if let Some(dir) = &args.vtk {
        cli::out_dir("--vtk", dir)?;
        let dir = std::env::current_dir()?.join(dir);
        let mut v = VtkSpec::default();
        v.dir = dir.display().to_string();
        v.every_s = args.vtk_every;
        scene.output.vtk = Some(v);
    }
    if args.warn_output {
        scene.output.on_failure = OnFailureKind::Warn;
    }
    scene.validate()?;
    Ok(scene)
}

fn run(args: &Args, scene: &Scene) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let t0 = Instant::now();
    let mut run = SceneRun::new(scene)?;
    if let Some(s) = args.seconds {
        run = run.until(s)?;
    }
    let (n, dt) = (run.simulation().particles().len(), run.simulation().dt());
    println!(
        "drumdem: {n} particles, {}; dt = {:e} s, {} threads (built in {:.2} s)",
        run.simulation().describe(),
        dt,
        run.simulation().threads(),
        t0.elapsed().as_secs_f64()
    );
    if let Some(path) = run.checkpoint_path()
        && run.resumed()
    {
        println!("resumed from {} at t = {:.4} s", path.display(), run.simulation().time());
    }
    if let Some(dir) = &args.vtk {
        println!("writing ParaView frames every {} s to {dir}/particles.pvd and surface.pvd", args.vtk_every);
    }
    let z0: Vec<f64> = (0..n).map(|i| run.simulation().particles().unwrapped_z(i)).collect();
    let first = run.progress();
    // The library's progress lines (simulated time, rate, ETA) on stderr every 10 s of wall
    // time; the rows on stdout, so `drum > angle.txt` keeps the rows and shows the progress.
    let mut progress = Progress::new(first.planned_end).label(args.scene.as_deref().unwrap_or("table1")).every(10.0);
    let say = |line: String| {
        if !args.quiet {
            println!("{line}");
        }
    };
    // Two bed angles: the free surface's slope (what drum papers report) and the centroid's.
    say(format!(
        "{:>8} {:>12} {:>12} {:>14} {:>14} {:>14}",
        "t [s]", "KE [J]", "surface[deg]", "centroid[deg]", "<dz> [m]", "p-steps/s"
    ));
    let chunk = cli::steps("--every", args.every, dt)?.max(1);
    let (start, start_steps) = (Instant::now(), run.simulation().steps());
    let (mut t_row, mut steps_row) = (Instant::now(), start_steps);
    let mut stage = usize::MAX;
    loop {
        let p = run.progress();
        if p.done {
            break;
        }
        if p.stage != stage {
            stage = p.stage;
            let st = run.scene().stages.get(p.stage);
            let what = match (p.kind, st) {
                (StageKind::Settle, Some(st)) => format!("settle (drum at rest), at most {} s", st.seconds),
                (_, Some(st)) => {
                    format!("rotate at {} rpm for {} s", st.speed_rpm.unwrap_or(run.scene().drum.speed_rpm), st.seconds)
                }
                _ => format!("rotate at {} rpm", run.scene().drum.speed_rpm),
            };
            say(format!("stage {}/{}: {what}, from t = {:.4} s", p.stage + 1, p.stages, p.time));
        }
        let steps = run.simulation().steps();
        let p = run.advance(chunk - steps % chunk)?;
        let steps = run.simulation().steps();
        progress.set_until(p.planned_end);
        if let Some(line) = progress.line_due(p.time, steps, n)
            && !args.quiet
        {
            eprintln!("{line}, stage {}/{}", (p.stage + 1).min(p.stages), p.stages);
        }
        if steps.is_multiple_of(chunk) || p.done {
            let rate = (n as u64 * (steps - steps_row)) as f64 / t_row.elapsed().as_secs_f64();
            (t_row, steps_row) = (Instant::now(), steps);
            let sp = run.simulation().particles();
            say(format!(
                "{:>8.3} {:>12.4e} {:>12} {:>14.1} {:>14.3e} {:>14.3e}",
                p.time,
                sp.kinetic_energy(),
                free_surface_angle_degrees(sp).map_or("n/a".into(), |a| format!("{a:.1}")),
                bed_angle_degrees(sp),
                mean_axial_displacement(sp, &z0),
                rate
            ));
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let total = run.simulation().steps() - start_steps;
    println!(
        "done: t = {:.4} s, {total} steps of {n} particles in {wall:.1} s: {:.3e} particle-steps/s",
        run.simulation().time(),
        (n as u64 * total) as f64 / wall
    );
    if run.vtk_frames() > 0 {
        println!("wrote {} ParaView frames", run.vtk_frames());
    }
    if let Some(path) = run.checkpoint_path() {
        println!("checkpoint {} (a second run resumes from it)", path.display());
    }
    let st = run.simulation().stage_times();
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
        println!("state hash {:016x}", run.simulation().state_hash());
    }
    Ok(())
}

#[cfg(feature = "mpi")]
#[path = "drum/ranks.rs"]
mod ranks;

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
    let r = (|| -> std::result::Result<(), Box<dyn std::error::Error>> {
        let scene = scene(&args)?;
        #[cfg(feature = "mpi")]
        {
            use drumdem::mpi::traits::Communicator;
            let world = universe.world();
            if world.size() > 1 {
                return ranks::run(&args, &scene, &world);
            }
        }
        run(&args, &scene)
    })();
    if let Err(e) = r {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
