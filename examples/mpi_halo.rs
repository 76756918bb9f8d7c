//! The cost of the MPI domain's exchanges on this machine, without any simulation: the
//! latency and bandwidth of the ghost refresh (`MPI_Alltoallv` between the ranks) and of the
//! per-step `MPI_Allreduce`, for the halo model of `docs/scaling.md`.
//!
//! ```text
//! cargo build --release --features mpi --example mpi_halo
//! mpirun -np 2 target/release/examples/mpi_halo [--reps N]
//! ```
//! Prints, for messages of 0 B to 8 MB to each other rank, the mean time of one exchange,
//! and the mean time of a 2-value `MPI_Allreduce(max)`.

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use std::time::Instant;

use drumdem::mpi::traits::*;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};

fn main() {
    let mut reps = 2000usize;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        match flag.as_str() {
            "--reps" => match it.next().and_then(|v| v.parse().ok()) {
                Some(v) if v > 0 => reps = v,
                _ => {
                    eprintln!("error: --reps needs a positive count");
                    std::process::exit(2);
                }
            },
            "-h" | "--help" => cli::help(
                "Latency and bandwidth of the MPI domain's exchanges (docs/scaling.md); run under mpirun.",
                "mpirun -np P mpi_halo [--reps N]",
                &[("--reps N", "repetitions of each exchange, > 0 (default 2000)")],
            ),
            other => {
                eprintln!("error: unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    let universe = match drumdem::mpi::init() {
        Ok(u) => u,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let world = universe.world();
    let (rank, size) = (world.rank(), world.size() as usize);
    if rank == 0 {
        println!("{size} ranks; mean of {reps} repetitions (fewer for large messages)");
        println!("{:>12} {:>14} {:>14}", "bytes/rank", "exchange [us]", "GB/s per rank");
    }
    for bytes in [0usize, 80, 800, 8_000, 40_000, 80_000, 800_000, 8_000_000] {
        let n = bytes / 8;
        let counts: Vec<i32> = (0..size).map(|q| if q == rank as usize { 0 } else { n as i32 }).collect();
        let displs: Vec<i32> = (0..size).map(|q| (q * n) as i32).collect();
        let send = vec![1.0f64; n * size + 1];
        let mut recv = vec![0.0f64; n * size + 1];
        let r = if bytes >= 800_000 { reps / 20 + 1 } else { reps };
        world.barrier();
        let t = Instant::now();
        for _ in 0..r {
            let sp = Partition::new(&send[..], &counts[..], &displs[..]);
            let mut rp = PartitionMut::new(&mut recv[..], &counts[..], &displs[..]);
            world.all_to_all_varcount_into(&sp, &mut rp);
        }
        let us = 1e6 * t.elapsed().as_secs_f64() / r as f64;
        if rank == 0 {
            let gbs = (bytes * (size - 1)) as f64 / (us * 1e-6) / 1e9;
            println!("{bytes:>12} {us:>14.2} {gbs:>14.3}");
        }
    }
    let local = [rank as f64, 0.0];
    let mut global = [0.0f64; 2];
    world.barrier();
    let t = Instant::now();
    for _ in 0..reps {
        world.all_reduce_into(&local[..], &mut global[..], SystemOperation::max());
    }
    let us = 1e6 * t.elapsed().as_secs_f64() / reps as f64;
    if rank == 0 {
        println!("allreduce (2 f64, max): {us:.2} us");
    }
}
