//! The MPI domain (feature `mpi`): the reference drum, periodic and capped, on 1, 2 and 3 ranks
//! (`mpirun --oversubscribe`) gives the state hash of one process, across rebuilds,
//! migrations and a checkpoint written on one rank count and restored on another.
//!
//! Each case runs this test binary under `mpirun` as the ranks (the ignored test `rank`,
//! selected with `DRUMDEM_MPI_CASE`), and compares what rank 0 prints with a one-process run
//! in this process.
#![cfg(feature = "mpi")]

use std::process::Command;

use drumdem::prelude::*;
use drumdem::{Ends, Geometry};
use mpi::traits::*;

const STEPS: u64 = 2400;

/// The reference drum (Table 1: 11 220 particles) with `ends`.
fn build<E: Ends>(threads: usize) -> Simulation<LinearSpringDashpot, Drum<E>, AdamsBashforth3>
where
    Drum<E>: Geometry,
{
    SimulationBuilder::new()
        .geometry(Drum::<E>::table1())
        .fill(Fill::table1())
        .seed(1)
        .threads(threads)
        .build()
        .unwrap()
}

/// One settings string `key=value;...` of a case.
fn get<'a>(case: &'a str, key: &str) -> Option<&'a str> {
    case.split(';').find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='))
}

/// A rank of a case (run by `mpirun`, never on its own).
#[test]
#[ignore = "a rank of the mpirun cases below"]
fn rank() {
    let Ok(case) = std::env::var("DRUMDEM_MPI_CASE") else { return };
    let universe = drumdem::mpi::init().unwrap();
    let world = universe.world();
    match get(&case, "ends") {
        Some("errors") => refusals(&world),
        Some("capped") => run_rank::<Capped>(&case, &world),
        _ => run_rank::<Periodic>(&case, &world),
    }
}

/// What the domain refuses, each with an error naming the reason (run on 3 ranks).
fn refusals(world: &mpi::topology::SimpleCommunicator) {
    let verlet = SimulationBuilder::new()
        .geometry(Drum::periodic(0.03, 0.04, rpm(10.0)))
        .fill(Fill::lattice(500))
        .law(LinearSpringDashpot::table1_explicit())
        .integrator(VelocityVerlet::new())
        .threads(1)
        .build()
        .unwrap();
    let e = drumdem::mpi::Domain::new(verlet, world).unwrap_err().to_string();
    assert!(e.contains("velocity-verlet") || e.contains("integrator"), "{e}");
    // A law acting across a gap (liquid bridges): the halo's rebuild test does not know the
    // reach yet, so the domain refuses it rather than miss contacts.
    let water = drumdem::contact::adhesion::LiquidBridge::willet()
        .liquid_bridge_volume(1e-12)
        .surface_tension(0.072)
        .contact_angle(0.0);
    let wet = SimulationBuilder::new()
        .geometry(Drum::periodic(0.03, 0.04, rpm(10.0)))
        .fill(Fill::lattice(500))
        .law(LinearSpringDashpot::table1().composed().with_adhesion(water))
        .threads(1)
        .build()
        .unwrap();
    let e = drumdem::mpi::Domain::new(wet, world).unwrap_err().to_string();
    assert!(e.contains("across a gap"), "{e}");
    // A drum two cell layers long cannot hold three slabs.
    let short = SimulationBuilder::new()
        .geometry(Drum::periodic(0.03, 0.007, rpm(10.0)))
        .fill(Fill::lattice(100))
        .threads(1)
        .build()
        .unwrap();
    let e = drumdem::mpi::Domain::new(short, world).unwrap_err().to_string();
    assert!(e.contains("too short for 3 ranks"), "{e}");
    // Ranks given different simulations, or an observer attached on rank 0 only, are refused
    // on every rank (rank 0 alone gathered for its observer, and the others never joined:
    // the job hung).
    let small = |seed: u64| {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.03, 0.04, rpm(10.0)))
            .fill(Fill::lattice(500))
            .seed(seed)
            .threads(1)
            .build()
            .unwrap()
    };
    let e = drumdem::mpi::Domain::new(small(1 + u64::from(world.rank() == 1)), world).unwrap_err().to_string();
    assert!(e.contains("different simulations"), "{e}");
    let mut one = small(1);
    if world.rank() == 0 {
        let tracked = drumdem::dispersion::Tracked::All;
        one.attach(10, drumdem::dispersion::AxialSampler::new(tracked, 10, 1)).unwrap();
    }
    let e = drumdem::mpi::Domain::new(one, world).unwrap_err().to_string();
    assert!(e.contains("observer intervals"), "{e}");
    // The same simulation everywhere is taken.
    let mut d = drumdem::mpi::Domain::new(small(1), world).unwrap();
    d.run_steps(10).unwrap();
    if world.rank() == 0 {
        println!("RESULT refusals ok");
    }
}

fn run_rank<E: Ends>(case: &str, world: &mpi::topology::SimpleCommunicator)
where
    Drum<E>: Geometry,
{
    let threads = get(case, "threads").map_or(1, |t| t.parse().unwrap());
    let steps: u64 = get(case, "steps").map_or(STEPS, |t| t.parse().unwrap());
    let mut sim = build::<E>(threads);
    if let Some(path) = get(case, "restore") {
        sim.restore_checkpoint(path).unwrap();
    }
    let mut d = drumdem::mpi::Domain::new(sim, world).unwrap();
    if let Some(n) = get(case, "trace") {
        // Debugging aid: the hash after each of the first n steps.
        for _ in 0..n.parse::<u64>().unwrap() {
            d.run_steps(1).unwrap();
            let h = d.state_hash().unwrap();
            if d.rank() == 0 {
                println!("TRACE {} {h:016x} {}", d.steps(), d.stats().rebuilds);
            }
        }
    }
    if let Some(spec) = get(case, "save") {
        let (path, at) = spec.split_once('@').unwrap();
        d.run_steps(at.parse().unwrap()).unwrap();
        d.save_checkpoint(path).unwrap();
        d.run_steps(steps - at.parse::<u64>().unwrap()).unwrap();
    } else {
        d.run_steps(steps).unwrap();
    }
    let hash = d.state_hash().unwrap();
    let s = d.stats();
    let mut migrated = 0u64;
    world.all_reduce_into(&s.migrated_in, &mut migrated, mpi::collective::SystemOperation::sum());
    if d.rank() == 0 {
        println!("RESULT hash {hash:016x} rebuilds {} migrated {migrated} ghosts {}", s.rebuilds, s.ghosts);
    }
}

/// Runs the ignored `rank` test for `case` on `np` ranks under mpirun; returns its output.
fn launch(np: usize, case: &str) -> std::process::Output {
    let exe = std::env::current_exe().unwrap();
    Command::new("mpirun")
        .args(["--oversubscribe", "--bind-to", "none", "-np", &np.to_string()])
        .arg(exe)
        .args(["--ignored", "--exact", "rank", "--nocapture", "--test-threads", "1"])
        .env("DRUMDEM_MPI_CASE", case)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        // Containers whose seccomp profile forbids cross-memory attach break Open MPI's
        // shared-memory transport on messages above a few KiB; copy through the segment.
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        .output()
        .expect("mpirun (Open MPI) on the PATH")
}

/// Runs `case` on `np` ranks; returns (hash, rebuilds, migrated particles).
fn mpirun(np: usize, case: &str) -> (u64, u64, u64) {
    let out = launch(np, case);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "mpirun -np {np} {case}: {}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // The harness prints `test rank ... ` before the rank's own line.
    let line = stdout
        .lines()
        .find_map(|l| l.split_once("RESULT ").map(|(_, r)| r))
        .unwrap_or_else(|| panic!("no result:\n{stdout}"));
    let w: Vec<&str> = line.split_whitespace().collect();
    (u64::from_str_radix(w[1], 16).unwrap(), w[3].parse().unwrap(), w[5].parse().unwrap())
}

fn one_process<E: Ends>(steps: u64) -> u64
where
    Drum<E>: Geometry,
{
    let mut sim = build::<E>(2);
    sim.run_steps(steps).unwrap();
    sim.state_hash()
}

fn ranks_match_one_process<E: Ends>(ends: &str)
where
    Drum<E>: Geometry,
{
    let want = one_process::<E>(STEPS);
    for (np, threads) in [(1, 1), (2, 1), (3, 1), (2, 2)] {
        let (hash, rebuilds, migrated) = mpirun(np, &format!("ends={ends};threads={threads}"));
        assert_eq!(hash, want, "{ends}, {np} ranks of {threads} threads: {hash:016x}, one process {want:016x}");
        assert!(rebuilds > 5, "{ends}, {np} ranks: the run must cover rebuilds ({rebuilds})");
        if np > 1 {
            assert!(migrated > 0, "{ends}, {np} ranks: the run must cover migrations");
        }
    }
}

#[test]
#[ignore = "debugging aid: one process's hash after each step (DRUMDEM_TRACE=n)"]
fn trace_one_process() {
    let n: u64 = std::env::var("DRUMDEM_TRACE").map_or(0, |v| v.parse().unwrap());
    let mut sim = build::<Periodic>(1);
    for _ in 0..n {
        sim.run_steps(1).unwrap();
        println!("TRACE {} {:016x} {}", sim.steps(), sim.state_hash(), sim.neighbours().builds());
    }
}

#[test]
fn periodic_drum_on_1_2_and_3_ranks_has_the_bits_of_one_process() {
    ranks_match_one_process::<Periodic>("periodic");
}

#[test]
fn capped_drum_on_1_2_and_3_ranks_has_the_bits_of_one_process() {
    ranks_match_one_process::<Capped>("capped");
}

#[test]
fn the_domain_refuses_what_it_cannot_run_with_a_reason() {
    let out = launch(3, "ends=errors");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("RESULT refusals ok"),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_checkpoint_of_2_ranks_restores_on_3_ranks_and_on_one_process() {
    let dir = std::env::temp_dir().join(format!("drumdem-mpi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("two.ckpt");
    let p = path.to_str().unwrap();
    let want = one_process::<Periodic>(STEPS);
    let (two, _, _) = mpirun(2, &format!("ends=periodic;save={p}@1200"));
    assert_eq!(two, want, "2 ranks with a checkpoint at step 1200");
    let (three, _, _) = mpirun(3, &format!("ends=periodic;restore={p};steps=1200"));
    assert_eq!(three, want, "3 ranks from the 2-rank checkpoint");
    let mut sim = build::<Periodic>(1);
    sim.restore_checkpoint(&path).unwrap();
    sim.run_steps(1200).unwrap();
    assert_eq!(sim.state_hash(), want, "one process from the 2-rank checkpoint");
    std::fs::remove_dir_all(&dir).ok();
}
