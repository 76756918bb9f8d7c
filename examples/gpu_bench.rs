//! The GPU backend's speed (feature `gpu`, `docs/gpu.md`): particle-steps per second of the
//! paper's bed, tiled along a periodic drum to each size, on the device (`GpuDevice::run_steps`)
//! and on the CPU engine with every core, from the same state; and the device memory per
//! particle. Writes `gpu_bench.csv` to `--out` and prints it.
//!
//! ```text
//! cargo run --release --features gpu --example gpu_bench -- --sizes 11220,22440 --steps 100
//! ```
//! `scripts/gpu_bench.sh` builds it for a GPU machine and runs it there.

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use std::path::PathBuf;
use std::time::Instant;

use drumdem::contact::{HertzMindlin, LinearSpringDashpot, Material};
use drumdem::gpu::{GpuDevice, GpuLaw};
use drumdem::io::read_lammps_data;
use drumdem::prelude::*;

/// The shipped spun-up periodic bed: 11 220 spheres in a cell 0.152 m long.
const BED: &str = "peers/data/state_spun_pbc.data";
const CELL: f64 = 0.152;

struct Args {
    sizes: Vec<usize>,
    steps: u64,
    law: String,
    threads: usize,
    out: PathBuf,
    cpu: bool,
}

fn parse() -> Result<Args, String> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut a = Args {
        sizes: vec![11_220, 22_440],
        steps: 100,
        law: "linear".into(),
        threads,
        out: PathBuf::from("runs/gpu_bench"),
        cpu: true,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--sizes" => {
                a.sizes = value()?.split(',').map(|v| cli::whole("--sizes", v)).collect::<Result<_, _>>()?;
                if a.sizes.iter().any(|&n| n < 11_220 || n % 11_220 != 0) {
                    return Err("--sizes takes multiples of 11220 (whole copies of the bed)".into());
                }
            }
            "--steps" => a.steps = cli::step_count("--steps", &value()?)?.max(1),
            "--law" => {
                a.law = value()?;
                if a.law != "linear" && a.law != "hertz" {
                    return Err(format!("--law takes linear or hertz, got {}", a.law));
                }
            }
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--out" => a.out = PathBuf::from(value()?),
            "--no-cpu" => a.cpu = false,
            "-h" | "--help" => cli::help(
                "Particle-steps per second of the paper's bed on the GPU backend and the CPU engine.",
                "gpu_bench [--sizes N,N,...] [--steps N] [--law linear|hertz] [--threads N] [--out DIR] [--no-cpu]",
                &[
                    ("--sizes N,N,...", "particle counts, multiples of 11220 (default 11220,22440)"),
                    ("--steps N", "timed steps per size (default 100)"),
                    ("--law linear|hertz", "Table 1's law or Hertz-Mindlin for glass (default linear)"),
                    ("--threads N", "CPU engine threads (default: every core)"),
                    ("--out DIR", "where gpu_bench.csv goes (default runs/gpu_bench)"),
                    ("--no-cpu", "time the device only"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(a)
}

fn build<L: GpuLaw>(
    law: L,
    dt: f64,
    copies: usize,
    threads: usize,
    atoms: &[drumdem::io::DataAtom],
) -> drumdem::Result<Simulation<L, Drum<drumdem::geometry::Periodic>>> {
    let inits = (0..copies).flat_map(|k| {
        atoms.iter().map(move |a| {
            let mut init = a.init;
            init.position.z += k as f64 * CELL;
            init
        })
    });
    SimulationBuilder::new()
        .law(law)
        .geometry(Drum::periodic(0.05, CELL * copies as f64, rpm(10.0)))
        .dt(dt)
        .threads(threads)
        .density(atoms[0].density)
        .add_particles(inits)
        .build()
}

/// One row: size, device and CPU particle-steps/s, the device's share of steps, bytes per
/// particle, whether both ended with the same state hash.
fn row<L: GpuLaw + Clone>(
    gpu: &GpuDevice,
    a: &Args,
    law: L,
    dt: f64,
    n: usize,
    atoms: &[drumdem::io::DataAtom],
) -> drumdem::Result<String> {
    let copies = n / 11_220;
    let mut dev = build(law.clone(), dt, copies, a.threads, atoms)?;
    dev.run_steps(3)?; // AB3 at full order, a list built
    let t = Instant::now();
    let run = gpu.run_steps(&mut dev, a.steps)?;
    let t_dev = t.elapsed().as_secs_f64();
    let dev_rate = (n as u64 * a.steps) as f64 / t_dev;
    let (cpu_rate, same) = if a.cpu {
        let mut cpu = build(law, dt, copies, a.threads, atoms)?;
        cpu.run_steps(3)?;
        let t = Instant::now();
        cpu.run_steps(a.steps)?;
        let rate = (n as u64 * a.steps) as f64 / t.elapsed().as_secs_f64();
        // Where the device's compiler fuses multiply-add the bits part after a few steps.
        (rate, if cpu.state_hash() == dev.state_hash() { "yes" } else { "no" })
    } else {
        (f64::NAN, "not run")
    };
    Ok(format!(
        "{n},{},{},{dev_rate:.4e},{cpu_rate:.4e},{},{},{:.1},{same}",
        a.law,
        a.steps,
        run.device_steps,
        run.cpu_steps,
        run.device_bytes as f64 / n as f64
    ))
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let run = || -> Result<(), Box<dyn std::error::Error>> {
        let gpu = GpuDevice::new()?;
        println!("# adapter: {}; CPU engine on {} threads", gpu.adapter(), a.threads);
        let atoms = read_lammps_data(BED)?;
        let mut csv = String::from(
            "particles,law,steps,device_particle_steps_per_s,cpu_particle_steps_per_s,device_steps,cpu_steps,device_bytes_per_particle,same_state_hash\n",
        );
        for &n in &a.sizes {
            let line = if a.law == "linear" {
                row(&gpu, &a, LinearSpringDashpot::table1(), 1e-5, n, &atoms)?
            } else {
                let glass = Material::new("glass", 5e6, 0.3, 0.6, 0.7);
                row(&gpu, &a, HertzMindlin::mixed(&glass, &glass)?, 5e-6, n, &atoms)?
            };
            println!("{line}");
            csv.push_str(&line);
            csv.push('\n');
        }
        std::fs::create_dir_all(&a.out)?;
        drumdem::fs::write_atomic(a.out.join("gpu_bench.csv"), csv.as_bytes())?;
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
