//! The runner split over MPI ranks (feature `mpi`, more than one rank): the scene's
//! simulation in slabs along the axis (`drumdem::mpi::Domain`), rows from the state
//! gathered on rank 0. Takes scenes of the paper's kind (linear law, smooth drum,
//! Adams–Bashforth 3, no `[[stages]]`, no outputs but `--vtk`).

use std::time::Instant;

use drumdem::measure::{bed_angle_degrees, mean_axial_displacement};
use drumdem::prelude::*;
use drumdem::scene::{EndsKind, Scene};
use drumdem::{Ends, Geometry};

use super::{Args, cli};

type World = drumdem::mpi::SimpleCommunicator;

pub fn run(args: &Args, scene: &Scene, world: &World) -> Result<(), Box<dyn std::error::Error>> {
    let o = &scene.output;
    if !scene.stages.is_empty() || o.checkpoint.is_some() || o.mixing.is_some() || o.dispersion.is_some() {
        return Err("under mpirun the runner takes a scene without [[stages]] and without checkpoint, mixing or \
                    dispersion outputs (run those in one process)"
            .into());
    }
    match scene.drum.ends {
        EndsKind::Periodic => run_ranks(args, scene.periodic_builder()?.build()?, world),
        EndsKind::Capped => run_ranks(args, scene.capped_builder()?.build()?, world),
    }
}

fn run_ranks<E: Ends>(
    args: &Args,
    sim: Simulation<LinearSpringDashpot, Drum<E>>,
    world: &World,
) -> Result<(), Box<dyn std::error::Error>>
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
            let out = drumdem::vtk::VtkOutput::new(dir)?;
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
    let seconds = args.seconds.unwrap_or(drumdem::scene::DEFAULT_SECONDS);
    let chunk = cli::steps("--every", args.every, dt)?.max(1);
    let total = cli::steps("--seconds", seconds, dt)?;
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
