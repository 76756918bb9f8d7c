//! Radial segregation of a bidisperse bed: a 50/50 mixture by volume of 2 mm and 4 mm glass
//! beads (2500 kg/m³, Table 1's linear contact law) in the reference drum (R = 50 mm),
//! poured into the still drum, left to settle, then rotated. The small beads gather in a
//! radial core (Khakhar, McCarthy & Ottino 1997).
//!
//! ```text
//! cargo run --release --example segregation -- [--seconds S] [--rpm R] [--ends periodic|capped]
//!     [--length M] [--threads N] [--every S] [--settle S] [--seed N] [--out DIR] [--vtk DIR]
//! ```
//! Defaults: a periodic slice 30 mm long (`--length 0.152` is the paper's whole drum), 0.3 s
//! at 10 rpm after settling (at most `--settle` 1 s), the bed holding the same solid volume
//! per length as Table 1's (11 220 spheres of 3 mm in 152 mm). Prints the Lacey index of the
//! small beads and the radial segregation index as it goes; writes to `--out` (default
//! `out/segregation`):
//! - `mixing.csv` and `axial_profile.csv` ([`drumdem::mixing::MixingLog`]),
//! - `lacey.svg`: the Lacey index and the radial segregation index against time,
//! - `cross_section_start.svg` and `cross_section.svg`: the beads of the middle 12 mm of the
//!   drum seen along the axis, small ones orange, large ones blue, once settled and at the
//!   end,
//! - `run.txt`: the settings, the settling time and the wall time.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;
#[path = "common/plot.rs"]
mod plot;

use drumdem::Ends;
use drumdem::mixing::{Lacey, MixingLog};
use drumdem::prelude::*;
use plotters::prelude::*;

struct Args {
    seconds: f64,
    rpm: f64,
    ends: String,
    length: f64,
    threads: usize,
    every: f64,
    settle: f64,
    seed: u64,
    out: PathBuf,
    vtk: Option<String>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        seconds: 0.3,
        rpm: 10.0,
        ends: "periodic".into(),
        length: 0.03,
        threads: 0,
        every: 0.1,
        settle: 1.0,
        seed: 1,
        out: PathBuf::from("out/segregation"),
        vtk: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |v: String, name: &str| cli::number(name, &v);
        match flag.as_str() {
            "--seconds" => a.seconds = num(value()?, "--seconds")?,
            "--rpm" => a.rpm = num(value()?, "--rpm")?,
            "--ends" => a.ends = value()?,
            "--length" => a.length = num(value()?, "--length")?,
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--every" => a.every = num(value()?, "--every")?,
            "--settle" => a.settle = num(value()?, "--settle")?,
            "--seed" => a.seed = cli::whole("--seed", &value()?)?,
            "--out" => a.out = PathBuf::from(value()?),
            "--vtk" => a.vtk = Some(value()?),
            "-h" | "--help" => cli::help(
                "A poured 2 mm / 4 mm mixture forming a radial core (docs/segregation.md).",
                "segregation [--seconds S] [--rpm R] [--ends periodic|capped] [--length M] [--threads N] [--every S] \
                 [--settle S] [--seed N] [--out DIR] [--vtk DIR]",
                &[
                    ("--seconds S", "simulated rotation, s (default 0.3)"),
                    ("--rpm R", "drum speed, rpm (default 10)"),
                    ("--ends periodic|capped", "the drum's ends (default periodic)"),
                    ("--length M", "drum length, m (default 0.03)"),
                    ("--threads N", "threads, 0 = all cores (default 0)"),
                    ("--every S", "simulated time between rows of the mixing log, s (default 0.1)"),
                    ("--settle S", "longest settling of the poured bed before rotating, s (default 1)"),
                    ("--seed N", "seed of the poured fill (default 1)"),
                    ("--out DIR", "where the CSV files, figures and run.txt go (default out/segregation)"),
                    ("--vtk DIR", "write ParaView frames into DIR (default: none)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    for (name, v) in [("--seconds", a.seconds), ("--settle", a.settle)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{name} must be a finite number >= 0, got {v}"));
        }
    }
    if !(a.every.is_finite() && a.every > 0.0) {
        return Err(format!("--every must be > 0, got {}", a.every));
    }
    if !(a.length.is_finite() && (0.02..=1.0).contains(&a.length)) {
        return Err(format!("--length must lie in [0.02, 1] m, got {}", a.length));
    }
    if !a.rpm.is_finite() {
        return Err(format!("--rpm must be finite, got {}", a.rpm));
    }
    if a.ends != "periodic" && a.ends != "capped" {
        return Err(format!("--ends must be periodic or capped, got {}", a.ends));
    }
    // Whole steps of the run's dt, at most 2^53; the output directory: both before the
    // pouring and settling, not after them.
    for (name, v) in [("--seconds", a.seconds), ("--settle", a.settle), ("--every", a.every)] {
        cli::steps(name, v, DT)?;
    }
    cli::out_dir("--out", &a.out)?;
    Ok(a)
}

/// Spheres for the solid volume per length of Table 1 (11 220 of 3 mm in 152 mm), half of
/// it in 2 mm spheres and half in 4 mm ones.
fn count(length: f64) -> usize {
    let solid = 11_220.0 * 3e-3f64.powi(3) * length / 0.152; // × π/6 on both sides
    (0.5 * solid / 2e-3f64.powi(3) + 0.5 * solid / 4e-3f64.powi(3)).round() as usize
}

/// The time step, s: the 2 mm beads' collision time is 0.23 ms, 47 steps per collision.
const DT: f64 = 5e-6;

fn run<E: Ends>(a: &Args, drum: Drum<E>) -> Result<(), Box<dyn std::error::Error>> {
    let started = Instant::now();
    let n = count(drum.length);
    let mut sim = SimulationBuilder::new()
        .geometry(drum)
        .species(Species::new("small 2 mm", 2500.0, SizeDistribution::monodisperse(2e-3)).volume_fraction(0.5))
        .species(Species::new("large 4 mm", 2500.0, SizeDistribution::monodisperse(4e-3)).volume_fraction(0.5))
        .fill(Fill::poured(n))
        .dt(DT)
        .seed(a.seed)
        .threads(a.threads)
        .build()?;
    // The rotation speed is checked now, against the rim speed this bed and dt allow, not
    // after the settling (the drum turns only from then on).
    sim.set_drum_speed(rpm(a.rpm)).map_err(|e| format!("--rpm {}: {e}", a.rpm))?;
    sim.set_drum_speed(0.0)?;
    let small = sim.particles().species().iter().filter(|&&s| s == 0).count();
    println!(
        "segregation: {n} beads ({small} of 2 mm, {} of 4 mm) poured into a {} drum, R = {} m, L = {} m; dt = {:e} s, \
         {} threads",
        n - small,
        E::NAME,
        drum.radius,
        drum.length,
        sim.dt(),
        sim.threads()
    );
    let t = Instant::now();
    let settling = sim.settle(a.settle, 1e-5)?;
    let settle_wall = t.elapsed().as_secs_f64();
    println!(
        "settled: {} after {:.3} s simulated ({:.0} s wall), kinetic energy {:.2e} J/kg",
        settling.settled, settling.time, settle_wall, settling.energy_per_mass
    );
    let settled_title = format!("poured and settled ({:.2} s), before rotation", settling.time);
    drumdem::fs::write_atomic(
        a.out.join("cross_section_start.svg"),
        cross_section(sim.particles(), &drum, &settled_title).as_bytes(),
    )?;
    sim.set_drum_speed(rpm(a.rpm))?;
    // Sampling cells of about 60 beads of the bed: each counted cell must hold 20.
    let cell = Lacey::cell_for(sim.particles(), 60);
    let lacey = Lacey::new(0, cell)?.min_per_cell(20);
    let every = cli::steps("--every", a.every, sim.dt())?.max(1);
    let id = sim.attach(every, MixingLog::new(lacey, 2, 10, (0.0, drum.length))?.with_csv(&a.out)?)?;
    let mut vtk = None;
    if let Some(dir) = &a.vtk {
        let law = *sim.law();
        vtk = Some(sim.attach(every, drumdem::vtk::VtkOutput::new(dir)?.with_surface(drum).with_contacts(law, drum))?);
    }
    println!("Lacey cells of {:.1} mm holding at least 20 beads; rotating at {} rpm", cell * 1e3, a.rpm);
    println!("{:>8} {:>8} {:>7} {:>12} {:>12}", "t [s]", "Lacey", "cells", "radial small", "radial large");
    let t_rot = Instant::now();
    let start = sim.time();
    let total = cli::steps("--seconds", a.seconds, sim.dt())?;
    let mut done = 0;
    let mut printed = 0;
    while done < total {
        let k = every.min(total - done);
        sim.run_steps(k)?;
        done += k;
        // A failed ParaView write stops the run, not a silent gap in the frames.
        if let Some(e) = vtk.and_then(|v| sim.observer::<drumdem::vtk::VtkOutput>(v)).and_then(|o| o.error()) {
            return Err(format!("ParaView output failed: {e}").into());
        }
        let log = sim.observer::<MixingLog>(id).expect("attached");
        for r in &log.rows()[printed..] {
            let (m, c) = r.lacey.map_or((f64::NAN, 0), |l| (l.index, l.cells));
            println!("{:>8.3} {:>8.3} {:>7} {:>12.3} {:>12.3}", r.time - start, m, c, r.radial[0], r.radial[1]);
        }
        printed = log.rows().len();
    }
    let rot_wall = t_rot.elapsed().as_secs_f64();
    let log = sim.observer::<MixingLog>(id).expect("attached");
    if let Some(e) = log.error() {
        return Err(e.into());
    }
    let rows: Vec<(f64, f64, f64, f64)> = log
        .rows()
        .iter()
        .map(|r| (r.time - start, r.lacey.map_or(f64::NAN, |l| l.index), r.radial[0], r.radial[1]))
        .collect();
    drumdem::fs::write_atomic(a.out.join("lacey.svg"), lacey_svg(&rows, a.rpm)?.as_bytes())?;
    let title = format!("after {:.1} s at {} rpm", a.seconds, a.rpm);
    drumdem::fs::write_atomic(
        a.out.join("cross_section.svg"),
        cross_section(sim.particles(), &drum, &title).as_bytes(),
    )?;
    let rate = (n as f64) * (total as f64) / rot_wall.max(1e-9);
    let mut report = String::new();
    writeln!(
        report,
        "beads {n} (small {small}, large {}), {} ends, R {} m, L {} m",
        n - small,
        E::NAME,
        drum.radius,
        drum.length
    )?;
    writeln!(report, "dt {} s, threads {}, seed {}", sim.dt(), sim.threads(), a.seed)?;
    writeln!(
        report,
        "settled {} in {:.3} s simulated, {:.0} s wall; energy {:.2e} J/kg",
        settling.settled, settling.time, settle_wall, settling.energy_per_mass
    )?;
    writeln!(report, "rotated {} s at {} rpm in {rot_wall:.0} s wall: {rate:.3e} particle-steps/s", a.seconds, a.rpm)?;
    writeln!(report, "Lacey cell {:.2} mm, at least 20 beads per counted cell", cell * 1e3)?;
    writeln!(report, "total wall {:.0} s", started.elapsed().as_secs_f64())?;
    drumdem::fs::write_atomic(a.out.join("run.txt"), report.as_bytes())?;
    print!("{report}");
    println!("wrote {}", a.out.display());
    Ok(())
}

fn lacey_svg(rows: &[(f64, f64, f64, f64)], rpm: f64) -> Result<String, Box<dyn std::error::Error>> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (680, 420)).into_drawing_area();
        root.fill(&WHITE)?;
        let t_max = rows.iter().map(|r| r.0).fold(0.0, f64::max).max(1e-3);
        let y_lo = rows.iter().flat_map(|r| [r.1, r.2, r.3]).filter(|v| v.is_finite()).fold(0.0, f64::min).min(-0.1);
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("Mixing of 2 mm and 4 mm beads at {rpm} rpm"), ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(52)
            .build_cartesian_2d(0.0..t_max, y_lo..1.1)?;
        chart
            .configure_mesh()
            .x_desc("time after the start of rotation (s)")
            .y_desc("index")
            .y_label_formatter(&plot::tick_label)
            .draw()?;
        let series = |k: usize| {
            rows.iter().filter(move |r| [r.1, r.2, r.3][k].is_finite()).map(move |r| (r.0, [r.1, r.2, r.3][k]))
        };
        chart
            .draw_series(LineSeries::new(series(0), BLUE.stroke_width(2)))?
            .label("Lacey index of the 2 mm beads")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(series(1), RGBColor(230, 120, 20).stroke_width(2)))?
            .label("radial segregation index, 2 mm (> 0: in the core)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(230, 120, 20).stroke_width(2)));
        chart
            .draw_series(LineSeries::new(series(2), BLACK.stroke_width(1)))?
            .label("radial segregation index, 4 mm")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(1)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .draw()?;
        root.present()?;
    }
    Ok(svg)
}

/// The beads of the middle 12 mm of the drum, seen along the axis, to scale, over the
/// shell's circle.
fn cross_section<E: Ends>(p: &Particles, drum: &Drum<E>, title: &str) -> String {
    let size = 600.0;
    let scale = 0.46 * size / drum.radius;
    let (cx, cy) = (0.5 * size, 0.5 * size + 10.0);
    let mut s = String::new();
    let _ = writeln!(s, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{size}\" height=\"{}\">", size + 20.0);
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(
        s,
        "<text x=\"10\" y=\"18\" font-family=\"sans-serif\" font-size=\"14\">Cross-section, middle 12 mm: 2 mm beads orange, 4 mm blue</text>\n<text x=\"10\" y=\"36\" font-family=\"sans-serif\" font-size=\"14\">{title}</text>"
    );
    let _ =
        writeln!(s, "<circle cx=\"{cx}\" cy=\"{cy}\" r=\"{}\" fill=\"none\" stroke=\"black\"/>", drum.radius * scale);
    let mid = 0.5 * drum.length;
    // Large ones first, so the small ones on top show the core.
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| (p.positions()[i].z - mid).abs() < 0.006).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(p.species()[i]));
    for i in order {
        let x = p.positions()[i];
        let colour = if p.species()[i] == 0 { "#e6781e" } else { "#2060c0" };
        let _ = writeln!(
            s,
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"{colour}\" fill-opacity=\"0.85\"/>",
            cx + x.x * scale,
            cy - x.y * scale,
            p.radii()[i] * scale
        );
    }
    s.push_str("</svg>\n");
    s
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    let r = if a.ends == "capped" {
        run(&a, Drum::capped(0.05, a.length, 0.0))
    } else {
        run(&a, Drum::periodic(0.05, a.length, 0.0))
    };
    if let Err(e) = r {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
