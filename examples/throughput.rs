//! Throughput of the reference drum in steady rotation: particle-steps per second.
//!
//! ```text
//! cargo run --release --example throughput -- [--threads N] [--steps N] [--warm N]
//!       [--state FILE | --lattice | --scale F] [--ends periodic|capped] [--skin M] [--frictionless]
//!       [--record-contacts]
//!       [--tangential explicit|midpoint] [--law linear|hertz] [--long K] [--hash]
//!       [--warm-checkpoint FILE] [--write-data FILE]
//! mpirun -np P target/release/examples/throughput [same arguments]   # built with --features mpi
//! ```
//! `--long K` makes the drum K times longer with K × 11 220 particles (same radius), from the
//! lattice. `--hash` prints `state hash <16 hex digits>` after the run: the same for any
//! thread and rank count. `--warm-checkpoint FILE` saves the state after the `--warm` steps
//! to FILE, or, where FILE exists, restores it instead of running them: the timed steps then
//! start from the same bits (the run is deterministic and a checkpoint restores exactly), so
//! repeated timings of a large drum need not repeat its warm-up. The checkpoint must come
//! from the same arguments; its step count is checked against `--warm`. `--write-data FILE`
//! writes the state after the warm-up as a LAMMPS data file (`drumdem::io::write_lammps_data`),
//! for LIGGGHTS to start from the same bed (`scripts/bench_scale_liggghts.sh`). Built with `--features mpi` and run under `mpirun` with more than one
//! rank, the run is split into slabs (`drumdem::mpi`) and each rank's halo is reported.
//! The Table 1 law with the explicit tangential update (`LinearSpringDashpot::table1_explicit`,
//! the scheme of LIGGGHTS and LAMMPS, so the side-by-side comparison runs the same model);
//! `--tangential midpoint` runs the crate's default, second-order update. `--law hertz` runs
//! Hertz–Mindlin instead (E = 5e6 Pa, ν = 0.3, e = 0.6, μ = 0.7 for particles and shell, the
//! materials of `peers/liggghts/props_hertz.in`), with the same tangential update option.
//!
//! `--scale F` builds F × 11 220 particles on the lattice in a drum whose radius and length
//! are scaled by F^(1/3) (same fill level), for the cost-versus-size check; `--warm` steps
//! then run untimed from the lattice.
//! By default the run starts from the settled, rotating state that the LIGGGHTS and LAMMPS
//! benchmarks start from (`peers/data/state_spun_pbc.data`: 0.25 s settling and 1 s
//! at 10 rpm), runs `--warm` untimed steps (2000, as the peers do, to rebuild contact
//! history), then times `--steps` steps (10 000). `--lattice` instead builds the paper's
//! lattice and rotates it for one untimed second first.
//!
//! Prints `<rate> particle-steps/s`, neighbour rebuilds per 1000 steps, mean contacts per
//! particle, the time per stage, and memory per particle: what the simulation holds, the
//! peak RSS, and (on Linux) the RSS at the end and its peak while building, in the warm-up
//! and in the timed steps.

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use std::time::Instant;

use drumdem::io::read_lammps_data;
use drumdem::prelude::*;
use drumdem::{ContactLaw, Ends, Geometry};

struct Args {
    threads: usize,
    steps: u64,
    warm: u64,
    state: Option<String>,
    ends: String,
    skin: f64,
    frictionless: bool,
    record_contacts: bool,
    /// The tangential update: explicit (LIGGGHTS's and LAMMPS's, the default here so the
    /// side-by-side comparison runs the same scheme) or midpoint (the crate's default).
    midpoint: bool,
    /// Hertz–Mindlin instead of the Table 1 law.
    hertz: bool,
    /// Particle count relative to the reference scene; the drum is scaled to keep the fill.
    scale: Option<f64>,
    /// Drum length and particle count relative to the reference scene (radius kept).
    long: Option<f64>,
    /// Print the state hash after the run.
    hash: bool,
    /// Save the warmed state here, or restore it from here instead of running the warm-up.
    warm_checkpoint: Option<String>,
    /// Write the state after the warm-up here as a LAMMPS data file.
    write_data: Option<String>,
}

fn parse() -> std::result::Result<Args, String> {
    let mut a = Args {
        threads: 1,
        steps: 10_000,
        warm: 2_000,
        state: None,
        ends: "periodic".into(),
        skin: 3e-4,
        frictionless: false,
        record_contacts: false,
        midpoint: false,
        hertz: false,
        scale: None,
        long: None,
        hash: false,
        warm_checkpoint: None,
        write_data: None,
    };
    let mut lattice = false;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--steps" => a.steps = cli::step_count("--steps", &value()?)?,
            "--warm" => a.warm = cli::step_count("--warm", &value()?)?,
            "--state" => a.state = Some(value()?),
            "--lattice" => lattice = true,
            "--ends" => a.ends = value()?,
            "--skin" => a.skin = cli::number("--skin", &value()?)?,
            "--frictionless" => a.frictionless = true,
            "--record-contacts" => a.record_contacts = true,
            "--tangential" => {
                a.midpoint = match value()?.as_str() {
                    "explicit" => false,
                    "midpoint" => true,
                    other => return Err(format!("--tangential: {other}: expected explicit or midpoint")),
                }
            }
            "--law" => {
                a.hertz = match value()?.as_str() {
                    "linear" => false,
                    "hertz" => true,
                    other => return Err(format!("--law: {other}: expected linear or hertz")),
                }
            }
            "--scale" => {
                a.scale = Some(cli::number("--scale", &value()?)?);
                lattice = true;
            }
            "--long" => {
                a.long = Some(cli::number("--long", &value()?)?);
                lattice = true;
            }
            "--hash" => a.hash = true,
            "--warm-checkpoint" => a.warm_checkpoint = Some(value()?),
            "--write-data" => a.write_data = Some(cli::out_file("--write-data", value()?)?.display().to_string()),
            "-h" | "--help" => cli::help(
                "Throughput of the reference drum in steady rotation, particle-steps per second.",
                "throughput [--threads N] [--steps N] [--warm N] [--state FILE | --lattice | --scale F] \
                 [--ends periodic|capped] [--skin M] [--frictionless] [--record-contacts] [--tangential explicit|midpoint] \
                 [--law linear|hertz] [--long K] [--hash] [--warm-checkpoint FILE] [--write-data FILE]",
                &[
                    ("--threads N", "threads (default 1)"),
                    ("--steps N", "timed steps (default 10000)"),
                    ("--warm N", "untimed steps before them (default 2000)"),
                    ("--state FILE", "start from this LAMMPS data file (default peers/data/state_spun_pbc.data)"),
                    ("--lattice", "start from the paper's lattice, rotated 1 s untimed"),
                    (
                        "--scale F",
                        "F x 11 220 particles, radius and length scaled by F^(1/3), from the lattice (default 1: none)",
                    ),
                    ("--ends periodic|capped", "the drum's ends (default periodic)"),
                    ("--skin M", "Verlet skin, m (default 3e-4)"),
                    ("--frictionless", "the linear law without friction"),
                    ("--record-contacts", "record every step's contacts and forces (Simulation::record_contacts)"),
                    ("--tangential explicit|midpoint", "tangential spring update (default explicit)"),
                    ("--law linear|hertz", "contact law (default linear, Table 1)"),
                    ("--long K", "a K times longer drum with K x 11 220 particles, from the lattice (default 1: none)"),
                    ("--hash", "print the state hash after the run"),
                    (
                        "--warm-checkpoint FILE",
                        "save the state after the warm-up to FILE, or restore it where FILE exists (default: none)",
                    ),
                    ("--write-data FILE", "write the state after the warm-up as a LAMMPS data file (default: none)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if a.scale.is_some() && a.long.is_some() {
        return Err("--scale and --long are alternatives".into());
    }
    if let Some(f) = a.scale.or(a.long).filter(|f| !(f.is_finite() && *f > 0.0)) {
        return Err(format!("--scale/--long must be a positive number, got {f}"));
    }
    if a.steps == 0 {
        return Err("--steps must be at least 1".into());
    }
    if a.state.is_none() && !lattice {
        let file = if a.ends == "capped" { "state_spun_walls.data" } else { "state_spun_pbc.data" };
        let p = format!("peers/data/{file}");
        if std::path::Path::new(&p).exists() {
            a.state = Some(p);
        } else {
            eprintln!("note: {p} not found; starting from the lattice with 1 s of untimed rotation");
        }
    }
    Ok(a)
}

/// A field of `/proc/self/status` in bytes (`VmHWM`: peak RSS; `VmRSS`: current).
fn status_bytes(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The peak RSS since the last call (bytes), then resets it (Linux: `clear_refs` 5), or
/// `None` where that is not available.
fn take_peak_rss() -> Option<u64> {
    let peak = status_bytes("VmHWM:")?;
    std::fs::write("/proc/self/clear_refs", "5").ok()?;
    Some(peak)
}

/// The communicator the run is split over (a single process without the `mpi` feature).
#[cfg(feature = "mpi")]
type World = drumdem::mpi::SimpleCommunicator;
#[cfg(not(feature = "mpi"))]
type World = ();

fn run<E: Ends, L: ContactLaw>(a: &Args, law: L, world: &World) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    Drum<E>: Geometry,
{
    let mut drum = Drum::<E>::table1();
    let count = match (a.scale, a.long) {
        (Some(f), _) => {
            // Same fill level: scale both drum dimensions by f^(1/3).
            let s = f.cbrt();
            drum.radius *= s;
            drum.length *= s;
            (11_220.0 * f).round() as usize
        }
        (None, Some(f)) => {
            drum.length *= f;
            (11_220.0 * f).round() as usize
        }
        (None, None) => 11_220,
    };
    let builder = SimulationBuilder::new().law(law).geometry(drum).threads(a.threads).skin(a.skin);
    let (mut sim, origin) = match &a.state {
        Some(path) => {
            let atoms = read_lammps_data(path)?;
            let density = atoms.first().ok_or(format!("{path}: no atoms"))?.density;
            if atoms.iter().any(|x| x.density != density) {
                return Err(format!("{path}: atoms of different densities are not supported here").into());
            }
            let inits = atoms.iter().map(|x| x.init);
            (builder.density(density).add_particles(inits).build()?, path.clone())
        }
        None if a.scale.is_some() || a.long.is_some() => {
            let sim = builder.fill(Fill::lattice(count)).seed(1).build()?;
            (sim, format!("lattice, drum scaled to R = {:.4} m, L = {:.4} m", drum.radius, drum.length))
        }
        None => {
            let mut sim = builder.fill(Fill::table1()).seed(1).build()?;
            sim.run_for(1.0)?;
            (sim, "lattice + 1 s rotation".to_string())
        }
    };
    // The warm-up: run (and saved where asked), or restored from a saved one.
    let build_peak = take_peak_rss();
    let mut warm = a.warm;
    if let Some(path) = &a.warm_checkpoint {
        let expected =
            sim.steps().checked_add(a.warm).ok_or("--warm: the restored step count plus --warm overflows")?;
        if std::path::Path::new(path).exists() {
            sim.restore_checkpoint(path)?;
            if sim.steps() != expected {
                return Err(format!(
                    "{path}: saved at step {}, not at step {expected} (--warm {} from this start)",
                    sim.steps(),
                    a.warm
                )
                .into());
            }
            println!("restored the state after the warm-up from {path}");
            warm = 0;
        } else {
            sim.run_steps(a.warm)?;
            sim.save_checkpoint(path)?;
            println!("saved the state after {} warm-up steps to {path}", a.warm);
            warm = 0;
        }
    }
    if let Some(path) = &a.write_data {
        sim.run_steps(warm)?;
        warm = 0;
        let (r, l) = (drum.radius, drum.length);
        drumdem::io::write_lammps_data(path, sim.particles(), vec3(-r, -r, 0.0), vec3(r, r, l))?;
        println!("wrote the state after the warm-up to {path}");
    }
    #[cfg(feature = "mpi")]
    {
        use drumdem::mpi::traits::Communicator;
        if world.size() > 1 {
            return run_ranks(a, warm, sim, &origin, world);
        }
    }
    let _ = world;
    let n = sim.particles().len();
    sim.record_contacts(a.record_contacts);
    sim.run_steps(warm)?;
    let builds0 = sim.neighbours().builds();
    let st0 = sim.stage_times();
    let warm_peak = take_peak_rss();
    let t = Instant::now();
    sim.run_steps(a.steps)?;
    let wall = t.elapsed().as_secs_f64();
    let run_peak = take_peak_rss();
    let rss_end = status_bytes("VmRSS:");
    let rate = (n as u64 * a.steps) as f64 / wall;
    let st = sim.stage_times();
    let rebuilds = sim.neighbours().builds() - builds0;
    let contacts = sim.contacts().len();
    let pct = |x: f64, x0: f64| 100.0 * (x - x0) / (st.total() - st0.total());
    println!(
        "scene: {n} particles, {} ends, start {origin}, {} threads, skin {} m, law {:?}",
        E::NAME,
        sim.threads(),
        a.skin,
        sim.law()
    );
    println!("timed: {} steps after {} untimed, {wall:.2} s", a.steps, a.warm);
    println!("{rate:.4e} particle-steps/s");
    println!("ms per step: {:.4}", 1e3 * wall / a.steps as f64);
    println!("neighbour rebuilds per 1000 steps: {:.1}", 1000.0 * rebuilds as f64 / a.steps as f64);
    println!(
        "pairs in list per particle: {:.2}; contacts per particle (coordination): {:.2}",
        sim.neighbours().len() as f64 / n as f64,
        2.0 * contacts as f64 / n as f64
    );
    println!(
        "stages: forces (with the fused integrator update and wrap) {:.1} %, rebuild {:.1} %, separate wrap {:.1} %, other {:.1} %",
        pct(st.forces, st0.forces),
        pct(st.rebuild, st0.rebuild),
        pct(st.wrap, st0.wrap),
        pct(st.other, st0.other)
    );
    println!(
        "memory: {:.0} B/particle held by the simulation (state, pair list, history, integrator); peak RSS {} B/particle",
        sim.memory_bytes() as f64 / n as f64,
        [build_peak, warm_peak, run_peak]
            .into_iter()
            .max()
            .flatten()
            .or_else(|| status_bytes("VmHWM:"))
            .map_or("n/a".to_string(), |b| format!("{:.0}", b as f64 / n as f64))
    );
    let per = |b: Option<u64>| b.map_or("n/a".to_string(), |b| format!("{:.0}", b as f64 / n as f64));
    println!(
        "RSS: {} B/particle at the end; peak {} while building, {} in the warm-up, {} in the timed steps",
        per(rss_end),
        per(build_peak),
        per(warm_peak),
        per(run_peak)
    );
    if a.hash {
        println!("state hash {:016x}", sim.state_hash());
    }
    Ok(())
}

/// The run split over the ranks of `world` (`mpirun -np P`, built with `--features mpi`):
/// the rate of the whole run, and per rank what it owns, its ghosts, the bytes of its halo
/// per step and its time in the exchanges.
#[cfg(feature = "mpi")]
fn run_ranks<E: Ends, L: ContactLaw>(
    a: &Args,
    warm: u64,
    sim: Simulation<L, Drum<E>, AdamsBashforth3>,
    origin: &str,
    world: &World,
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    Drum<E>: Geometry,
{
    use drumdem::mpi::traits::*;
    let (n, threads) = (sim.particles().len(), sim.threads());
    let mut d = drumdem::mpi::Domain::new(sim, world)?;
    d.run_steps(warm)?;
    let s0 = d.stats();
    world.barrier();
    let t = Instant::now();
    d.run_steps(a.steps)?;
    world.barrier();
    let wall = t.elapsed().as_secs_f64();
    let s = d.stats();
    let steps = a.steps as f64;
    let mine = [
        s.owned as f64,
        s.ghosts as f64,
        (s.halo_bytes_sent - s0.halo_bytes_sent) as f64 / steps,
        (s.exchange_seconds - s0.exchange_seconds) / wall,
        (s.rebuild_seconds - s0.rebuild_seconds) / wall,
        (s.rebuilds - s0.rebuilds) as f64,
        (s.migrated_in - s0.migrated_in) as f64,
    ];
    let mut all = vec![0.0f64; mine.len() * d.size()];
    world.all_gather_into(&mine[..], &mut all[..]);
    let hash = if a.hash { Some(d.state_hash()?) } else { None };
    if d.rank() == 0 {
        println!(
            "scene: {n} particles, {} ends, start {origin}, {} ranks of {threads} threads, skin {} m",
            E::NAME,
            d.size(),
            a.skin
        );
        println!("timed: {} steps after {} untimed, {wall:.2} s", a.steps, a.warm);
        println!("{:.4e} particle-steps/s", n as f64 * steps / wall);
        println!("ms per step: {:.4}", 1e3 * wall / steps);
        println!("neighbour rebuilds per 1000 steps (rank 0): {:.1}", 1000.0 * mine[5] / steps);
        for (r, x) in all.chunks(mine.len()).enumerate() {
            println!(
                "rank {r}: {} owned, {} ghosts ({:.1} %), halo {:.0} B sent per step, exchanges {:.1} % and rebuilds {:.1} % of the time, {} particles migrated in",
                x[0],
                x[1],
                100.0 * x[1] / x[0].max(1.0),
                x[2],
                100.0 * x[3],
                100.0 * x[4],
                x[6]
            );
        }
        if let Some(h) = hash {
            println!("state hash {h:016x}");
        }
    }
    Ok(())
}

fn main() {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let law = if a.midpoint { LinearSpringDashpot::table1() } else { LinearSpringDashpot::table1_explicit() };
    let update = if a.midpoint { TangentialUpdate::Midpoint } else { TangentialUpdate::Explicit };
    let glass = Material::new("soft glass (peers/liggghts/props_hertz.in)", 5e6, 0.3, 0.6, 0.7);
    let hertz = HertzMindlin::mixed(&glass, &glass).expect("valid material").with_tangential(update);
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
    let w = &world;
    let r = match (a.ends.as_str(), a.frictionless, a.hertz) {
        ("periodic", false, false) => run::<Periodic, _>(&a, law, w),
        ("capped", false, false) => run::<Capped, _>(&a, law, w),
        ("periodic", true, false) => run::<Periodic, _>(&a, Frictionless(law), w),
        ("capped", true, false) => run::<Capped, _>(&a, Frictionless(law), w),
        ("periodic", false, true) => run::<Periodic, _>(&a, hertz, w),
        ("capped", false, true) => run::<Capped, _>(&a, hertz, w),
        (_, true, true) => {
            eprintln!("error: --frictionless is a variant of the linear law, not of --law hertz");
            std::process::exit(2);
        }
        (other, _, _) => {
            eprintln!("error: --ends must be periodic or capped, got {other}");
            std::process::exit(2);
        }
    };
    if let Err(e) = r {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// The Table 1 normal law without friction: no tangential spring, no history.
#[derive(Debug, Clone, Copy)]
struct Frictionless(LinearSpringDashpot);

impl ContactLaw for Frictionless {
    type History = ();
    #[inline(always)]
    fn force(&self, k: &Kinematics, _: &mut (), _: f64) -> Vec3 {
        k.normal * self.0.normal_force(k)
    }
    #[inline(always)]
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.0.normal_force(k)
    }
    fn collision_time(&self, c: &drumdem::contact::CollisionScale) -> f64 {
        self.0.collision_time(c)
    }
    fn validate(&self) -> drumdem::Result<()> {
        self.0.validate()
    }
}
