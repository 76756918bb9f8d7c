//! Running in stages, as DEM users do: fill and settle with the drum at rest, save a
//! checkpoint, then rotate from the saved state (in this process or a later one).
//!
//! ```text
//! cargo run --release --example stages -- [--settle S] [--rotate S] [--dir DIR] [--scene FILE]
//! ```
//! Stage 1 is skipped when `DIR/settled.ckpt` already exists, so a second invocation goes
//! straight to the rotation.

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use drumdem::measure::bed_angle_degrees;
use drumdem::prelude::*;
use drumdem::scene::{EndsKind, Scene};
use drumdem::{Ends, Geometry};

fn main() {
    // Errors as their messages (a `main` returning `Result` would print their Debug form).
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> std::result::Result<(), Box<dyn std::error::Error>> {
    let (mut settle, mut rotate, mut dir, mut scene_file) = (0.3, 0.5, "out/stages".to_string(), None);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut v = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--settle" => settle = cli::number("--settle", &v()?)?,
            "--rotate" => rotate = cli::number("--rotate", &v()?)?,
            "--dir" => dir = v()?,
            "--scene" => scene_file = Some(v()?),
            "-h" | "--help" => cli::help(
                "Settle at rest, checkpoint, then rotate from the checkpoint (stage 1 is skipped when DIR/settled.ckpt exists).",
                "stages [--settle S] [--rotate S] [--dir DIR] [--scene FILE]",
                &[
                    ("--settle S", "simulated settling with the drum at rest, s (default 0.3)"),
                    ("--rotate S", "simulated rotation from the checkpoint, s (default 0.5)"),
                    ("--dir DIR", "where settled.ckpt goes (default out/stages)"),
                    ("--scene FILE", "read the scene from a TOML file (default: Table 1)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let scene = match &scene_file {
        Some(f) => Scene::from_file(f)?,
        None => Scene::default(),
    };
    // Both durations are checked before stage 1 runs (not the rotation after the settling).
    cli::steps("--settle", settle, scene.run.dt_s)?;
    cli::steps("--rotate", rotate, scene.run.dt_s)?;
    let omega = rpm(scene.drum.speed_rpm);
    // The scene at rest: both stages build it, so the checkpoint fits.
    let mut at_rest = scene.clone();
    at_rest.drum.speed_rpm = 0.0;
    cli::out_dir("--dir", &dir)?;
    let ckpt = std::path::Path::new(&dir).join("settled.ckpt");
    match scene.drum.ends {
        EndsKind::Periodic => stages(|| at_rest.periodic_builder(), &ckpt, settle, rotate, omega),
        EndsKind::Capped => stages(|| at_rest.capped_builder(), &ckpt, settle, rotate, omega),
    }
}

/// Both stages for a drum with ends `E`; `build` gives the scene at rest.
fn stages<E: Ends>(
    build: impl Fn() -> drumdem::Result<SimulationBuilder<LinearSpringDashpot, Drum<E>>>,
    ckpt: &std::path::Path,
    settle: f64,
    rotate: f64,
    omega: f64,
) -> std::result::Result<(), Box<dyn std::error::Error>>
where
    Drum<E>: Geometry,
{
    if !ckpt.exists() {
        let mut sim = build()?.build()?;
        println!("stage 1: {} particles settling for {settle} s with the drum at rest", sim.particles().len());
        sim.run_for(settle)?;
        println!(
            "  kinetic energy {:.3e} J, bed angle {:.1} deg",
            sim.particles().kinetic_energy(),
            bed_angle_degrees(sim.particles())
        );
        sim.save_checkpoint(ckpt)?;
        println!("  saved {}", ckpt.display());
    } else {
        println!("stage 1: found {}, skipping", ckpt.display());
    }
    let mut sim = build()?.build()?;
    sim.restore_checkpoint(ckpt)?;
    sim.set_drum_speed(omega)?;
    println!("stage 2: restored at t = {:.3} s, rotating at {:.2} rad/s for {rotate} s", sim.time(), omega);
    let chunks = 5;
    for _ in 0..chunks {
        sim.run_for(rotate / chunks as f64)?;
        println!(
            "  t = {:.3} s  KE = {:.3e} J  bed angle = {:.1} deg",
            sim.time(),
            sim.particles().kinetic_energy(),
            bed_angle_degrees(sim.particles())
        );
    }
    Ok(())
}
