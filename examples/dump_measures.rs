//! Measures of a bed that did not come from drumdem: reads a LAMMPS / LIGGGHTS `dump
//! custom` snapshot and prints its free-surface angle, its centroid angle and a Lacey mixing
//! index.
//!
//! ```text
//! cargo run --release --example dump_measures -- [--dump FILE] [--density KG_M3] [--tracer type|z]
//! ```
//! `--dump` (default `tests/data/liggghts_slab.dump`: the atoms with z < 0.02 m of a
//! LIGGGHTS 3.8.0 snapshot of the spun-up reference drum, 200 steps after
//! `peers/data/state_spun_pbc.data`) is read with `drumdem::io::read_dump`; `--density`
//! (kg/m³, default 2500) gives the particles their mass. `--tracer z` (the default) marks the
//! particles below the median axial position as the tracer, as a dye marks one half of a
//! drum (fully unmixed: Lacey ≈ 0); `--tracer type` takes atom type 1.

use drumdem::measure::{bed_angle_degrees, free_surface};
use drumdem::mixing::Lacey;
use drumdem::prelude::*;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut dump = std::path::PathBuf::from("tests/data/liggghts_slab.dump");
    let mut density = 2500.0;
    let mut by_type = false;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut v = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--dump" => dump = v()?.into(),
            "--density" => density = v()?.parse().map_err(|_| "--density: expected a number (kg/m³)")?,
            "--tracer" => {
                by_type = match v()?.as_str() {
                    "type" => true,
                    "z" => false,
                    t => return Err(format!("--tracer must be type or z, not {t}").into()),
                }
            }
            "--help" | "-h" => {
                println!(
                    "usage: dump_measures [--dump FILE] [--density KG_M3] [--tracer type|z]\n  \
                     --dump FILE       a LAMMPS/LIGGGHTS dump custom snapshot (default tests/data/liggghts_slab.dump)\n  \
                     --density KG_M3   particle density, kg/m³ (default 2500)\n  \
                     --tracer type|z   the Lacey tracer: atom type 1, or the half below the median z (default z)"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument {other} (--help lists the flags)").into()),
        }
    }
    let snap = drumdem::io::read_dump(&dump)?;
    let mut states: Vec<ParticleInit> = snap.atoms.iter().map(|a| a.init).collect();
    if !by_type {
        let mut z: Vec<f64> = states.iter().map(|s| s.position.z).collect();
        z.sort_by(f64::total_cmp);
        let median = z[z.len() / 2];
        states = states.into_iter().map(|s| s.with_species(u16::from(s.position.z >= median))).collect();
    }
    let p = Particles::new(&states, density)?;
    println!("{}: timestep {}, {} particles", dump.display(), snap.timestep, p.len());
    match free_surface(p.positions(), p.radii()) {
        Some(s) => println!(
            "free-surface angle {:.2}° (line through {} columns, rms {:.2} mm from it)",
            s.angle_degrees,
            s.points.len(),
            1e3 * s.rms_residual
        ),
        None => println!("free-surface angle: no surface found"),
    }
    println!("centroid angle {:.2}° (the bed's centre of mass seen from the axis)", bed_angle_degrees(&p));
    let lacey = Lacey::new(0, Lacey::cell_for(&p, 30))?;
    let m = lacey.index(&p)?;
    println!(
        "Lacey index of {} {:.3} ({} cells of {:.2} mm, {:.1} particles per cell, tracer fraction {:.3})",
        if by_type { "atom type 1" } else { "the lower-z half" },
        m.index,
        m.cells,
        1e3 * lacey.cell(),
        m.mean_per_cell,
        m.fraction
    );
    Ok(())
}
