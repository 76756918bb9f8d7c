//! Speed against error: which integrator and time step give a stated accuracy cheapest.
//!
//! ```text
//! cargo run --release --example speed_vs_error -- [--out DIR] [--quick]
//! ```
//! Writes `collisions.csv`, `elastic.csv`, `drum.csv` and two charts (`collisions.svg`,
//! `speed_vs_error.svg`) to `DIR` (default `out/speed_vs_error`):
//! 1. binary collisions against the closed form (restitution with the cutoff, contact
//!    duration, peak overlap) for dt from t_col/200 to t_col/5, averaged over 8 contact
//!    phases, per integrator, with the observed order;
//! 2. an elastic case (η = 0): kinetic-energy error after 50 collisions with the end plates;
//! 3. a small periodic drum at 10 rpm: dynamic angle of repose, surface speed and short-time
//!    axial MSD against an AB3 run at dt = 2.5e-6 s, with the wall time per simulated second.

use std::fmt::Write;
use std::time::Instant;

use drumdem::contact::cutoff_collision;
use drumdem::measure::{bed_angle_degrees, surface_speed};
use drumdem::prelude::*;
use plotters::prelude::*;

const R: f64 = 1.5e-3;

#[derive(Clone, Copy, Debug)]
enum Scheme {
    Ab3,
    Verlet,
    Euler,
}
const SCHEMES: [Scheme; 3] = [Scheme::Ab3, Scheme::Verlet, Scheme::Euler];

impl Scheme {
    fn name(self) -> &'static str {
        match self {
            Scheme::Ab3 => "adams-bashforth-3",
            Scheme::Verlet => "velocity-verlet",
            Scheme::Euler => "symplectic-euler",
        }
    }
}

/// Runs `f` with a builder carrying the scheme's integrator.
macro_rules! with_scheme {
    ($scheme:expr, $builder:expr, |$b:ident| $body:expr) => {
        match $scheme {
            Scheme::Ab3 => {
                let $b = $builder.integrator(AdamsBashforth3::new());
                $body
            }
            Scheme::Verlet => {
                let $b = $builder.integrator(VelocityVerlet::new());
                $body
            }
            Scheme::Euler => {
                let $b = $builder.integrator(SymplecticEuler::new());
                $body
            }
        }
    };
}

/// One head-on collision: (restitution, time until F_n = 0, peak overlap), or None when the
/// run failed (unstable).
fn collision<I: Integrator + Clone>(
    b: SimulationBuilder<LinearSpringDashpot, FreeSpace, I>,
    dt: f64,
    phase: f64,
) -> Option<(f64, f64, f64)> {
    let v = 0.25;
    let gap = v * dt * (4.0 - phase);
    let mut sim = b
        .gravity(Vec3::zeros())
        .dt(dt)
        .allow_large_dt()
        .max_overlap_fraction(1.0)
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(-R - gap, 0.0, 0.0), R).with_velocity(vec3(v, 0.0, 0.0)))
        .add_particle(ParticleInit::at_rest(vec3(R + gap, 0.0, 0.0), R).with_velocity(vec3(-v, 0.0, 0.0)))
        .build()
        .ok()?;
    // The normal force is evaluated from each state the scheme produces (not read from the
    // force array, whose time level differs between schemes).
    let law = *sim.law();
    let m_eff = 0.5 * sim.particles().masses()[0];
    let (mut first, mut force_end, mut peak) = (None, None, 0.0f64);
    for n in 0..((3e-3 / dt) as u64) {
        sim.step().ok()?;
        let p = sim.particles();
        let d = p.positions()[0] - p.positions()[1];
        let delta = 2.0 * R - d.norm();
        peak = peak.max(delta);
        let kin = Kinematics::new(d.normalize(), delta, p.velocities()[0] - p.velocities()[1], m_eff);
        let f = if delta > 0.0 { law.normal_force(&kin) } else { 0.0 };
        if first.is_none() && delta > 0.0 {
            first = Some(n);
        }
        if let Some(n0) = first
            && force_end.is_none()
            && n > n0
            && f <= 0.0
        {
            force_end = Some(n);
        }
    }
    let p = sim.particles();
    let e = (p.velocities()[1].x - p.velocities()[0].x) / (2.0 * v);
    Some((e, (force_end? - first?) as f64 * dt, peak))
}

/// Peak overlap of the damped oscillator with initial approach speed `v0`.
fn peak_overlap(law: &LinearSpringDashpot, m_eff: f64, v0: f64) -> f64 {
    let w0 = (law.kn / m_eff).sqrt();
    let wd = w0 * (1.0 - law.eta_n * law.eta_n).sqrt();
    let beta = law.eta_n * w0;
    let t = (wd / beta).atan() / wd;
    v0 / wd * (-beta * t).exp() * (wd * t).sin()
}

/// Elastic sphere bouncing between the end plates: relative KE error after `n` collisions.
fn elastic<I: Integrator + Clone>(b: SimulationBuilder<LinearSpringDashpot, FreeSpace, I>, dt: f64) -> Option<f64> {
    let law = LinearSpringDashpot { eta_n: 0.0, eta_t: 0.0, ..LinearSpringDashpot::table1() };
    let (l, v) = (0.01, 0.5);
    let mut sim = b
        .geometry(Drum::capped(0.01, l, 0.0))
        .law(law)
        .gravity(Vec3::zeros())
        .dt(dt)
        .allow_large_dt()
        .max_overlap_fraction(1.0)
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.5 * l), R).with_velocity(vec3(0.0, 0.0, v)))
        .build()
        .ok()?;
    let ke0 = sim.particles().kinetic_energy();
    let period = 2.0 * (l - 2.0 * R) / v;
    sim.run_for(25.0 * period + 0.25 * period).ok()?;
    Some(sim.particles().kinetic_energy() / ke0 - 1.0)
}

/// Bulk read-outs of a small periodic drum.
#[derive(Clone, Copy, Debug, Default)]
struct Bulk {
    angle: f64,
    surface_speed: f64,
    msd: f64,
    cost: f64,
}

fn drum<I: Integrator + Clone>(
    b: SimulationBuilder<LinearSpringDashpot, FreeSpace, I>,
    dt: f64,
    seed: u64,
    quick: bool,
) -> Option<Bulk> {
    let (warm, measure) = if quick { (0.3, 0.2) } else { (0.5, 0.5) };
    let mut sim = b
        .geometry(Drum::periodic(0.025, 0.03, rpm(10.0)))
        .fill(Fill::lattice(552))
        .seed(seed)
        .dt(dt)
        .allow_large_dt()
        .threads(1)
        .build()
        .ok()?;
    let t0 = Instant::now();
    sim.run_for(warm).ok()?;
    let n = sim.particles().len();
    let z0: Vec<(u32, f64)> = (0..n).map(|i| (sim.particles().ids()[i], sim.particles().unwrapped_z(i))).collect();
    let mut out = Bulk::default();
    let samples = 10;
    for _ in 0..samples {
        sim.run_for(measure / samples as f64).ok()?;
        out.angle += bed_angle_degrees(sim.particles()) / samples as f64;
        out.surface_speed += surface_speed(sim.particles(), 0.1) / samples as f64;
    }
    let p = sim.particles();
    out.msd = z0
        .iter()
        .map(|&(id, z)| {
            let i = p.index_of(id).unwrap();
            (p.unwrapped_z(i) - z).powi(2)
        })
        .sum::<f64>()
        / n as f64;
    out.cost = t0.elapsed().as_secs_f64() / (warm + measure);
    Some(out)
}

fn main() -> std::result::Result<(), Box<dyn std::error::Error>> {
    let mut out = std::path::PathBuf::from("out/speed_vs_error");
    let mut quick = false;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = it.next().ok_or("--out needs a directory")?.into(),
            "--quick" => quick = true,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    std::fs::create_dir_all(&out)?;
    let law = LinearSpringDashpot::table1();
    let m = 2500.0 * std::f64::consts::PI / 6.0 * (2.0 * R).powi(3);
    let (tc_force, e0) = cutoff_collision(law.kn, law.eta_n, 0.5 * m);
    let t_col = law.collision_time(&drumdem::contact::CollisionScale::new(0.5 * m, 0.5 * R, 1.0));
    let peak0 = peak_overlap(&law, 0.5 * m, 0.5);
    println!(
        "closed form: e = {e0:.5}, F_n = 0 after {tc_force:.4e} s, peak overlap {peak0:.4e} m, t_col = {t_col:.4e} s"
    );

    // 1. Binary collisions.
    let divisors = [200.0, 100.0, 50.0, 30.0, 20.0, 10.0, 5.0];
    let phases = [0.0625, 0.1875, 0.3125, 0.4375, 0.5625, 0.6875, 0.8125, 0.9375];
    // Built in memory, then written atomically (complete or absent).
    let mut csv = String::new();
    writeln!(csv, "integrator,dt_s,steps_per_tcol,restitution_rel_err,contact_time_rel_err,peak_overlap_rel_err")?;
    let mut series: Vec<(Scheme, Vec<(f64, f64)>)> = Vec::new();
    println!("\n| integrator | dt (s) | t_col/dt | restitution error | contact-time error | peak-overlap error |");
    println!("|---|---|---|---|---|---|");
    for s in SCHEMES {
        let mut pts = Vec::new();
        for d in divisors {
            let dt = t_col / d;
            let runs: Vec<_> =
                phases.iter().map(|&ph| with_scheme!(s, SimulationBuilder::new(), |b| collision(b, dt, ph))).collect();
            if runs.iter().any(Option::is_none) {
                println!("| {} | {dt:.3e} | {d} | unstable | | |", s.name());
                writeln!(csv, "{},{dt:e},{d},nan,nan,nan", s.name())?;
                continue;
            }
            let k = runs.len() as f64;
            let (mut ee, mut te, mut pe) = (0.0, 0.0, 0.0);
            for (e, t, p) in runs.into_iter().flatten() {
                ee += (e / e0 - 1.0).abs() / k;
                te += (t / tc_force - 1.0).abs() / k;
                pe += (p / peak0 - 1.0).abs() / k;
            }
            println!("| {} | {dt:.3e} | {d} | {ee:.2e} | {te:.2e} | {pe:.2e} |", s.name());
            writeln!(csv, "{},{dt:e},{d},{ee:e},{te:e},{pe:e}", s.name())?;
            pts.push((dt, ee));
        }
        // Observed order: least-squares slope of log error vs log dt over dt <= t_col/20.
        let fit: Vec<(f64, f64)> =
            pts.iter().filter(|p| p.0 <= t_col / 20.0 * 1.0001).map(|p| (p.0.ln(), p.1.ln())).collect();
        let nf = fit.len() as f64;
        let (mx, my) = (fit.iter().map(|p| p.0).sum::<f64>() / nf, fit.iter().map(|p| p.1).sum::<f64>() / nf);
        let slope = fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
            / fit.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
        println!("| {} | observed order of the restitution error (dt ≤ t_col/20): {slope:.2} | | | | |", s.name());
        series.push((s, pts));
    }
    drumdem::fs::write_atomic(out.join("collisions.csv"), csv.as_bytes())?;

    // 2. Elastic case.
    // Built in memory, then written atomically (complete or absent).
    let mut csv = String::new();
    writeln!(csv, "integrator,dt_s,steps_per_tcol,ke_rel_err_after_50_collisions")?;
    println!("\n| integrator | dt (s) | t_col/dt | KE error after 50 wall collisions (η = 0) |");
    println!("|---|---|---|---|");
    for s in SCHEMES {
        for d in [100.0, 50.0, 30.0, 20.0] {
            let dt = t_col / d;
            let err = with_scheme!(s, SimulationBuilder::new(), |b| elastic(b, dt));
            let txt = err.map_or("unstable".to_string(), |e| format!("{e:+.2e}"));
            println!("| {} | {dt:.3e} | {d} | {txt} |", s.name());
            writeln!(csv, "{},{dt:e},{d},{}", s.name(), err.unwrap_or(f64::NAN))?;
        }
    }

    drumdem::fs::write_atomic(out.join("elastic.csv"), csv.as_bytes())?;

    // 3. The drum.
    let dts = if quick { vec![2e-5, 1e-5] } else { vec![2e-5, 1.33e-5, 1e-5, 5e-6] };
    let ref_dt = if quick { 5e-6 } else { 2.5e-6 };
    let reference = drum(SimulationBuilder::new(), ref_dt, 1, quick).ok_or("reference drum run failed")?;
    let other_seed = drum(SimulationBuilder::new(), ref_dt, 2, quick).ok_or("noise run failed")?;
    let noise = (other_seed.angle - reference.angle).abs();
    println!(
        "\nreference (AB3, dt = {ref_dt:e} s): bed angle {:.2} deg, surface speed {:.4} m/s, MSD {:.3e} m², {:.1} s wall per simulated s",
        reference.angle, reference.surface_speed, reference.msd, reference.cost
    );
    println!(
        "another seed at the reference dt: bed angle {:.2} deg, surface speed {:.4} m/s, MSD {:.3e} m² (the noise floor)",
        other_seed.angle, other_seed.surface_speed, other_seed.msd
    );
    // Built in memory, then written atomically (complete or absent).
    let mut csv = String::new();
    writeln!(
        csv,
        "integrator,dt_s,bed_angle_deg,angle_err_deg,surface_speed_m_s,surface_speed_rel_err,msd_m2,msd_rel_err,wall_s_per_sim_s"
    )?;
    println!(
        "\n| integrator | dt (s) | bed angle (°) | error (°) | surface speed (m/s) | rel. error | axial MSD (m²) | rel. error | wall s / simulated s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut cost_err: Vec<(Scheme, Vec<(f64, f64)>)> = Vec::new();
    for s in SCHEMES {
        let mut pts = Vec::new();
        for &dt in &dts {
            match with_scheme!(s, SimulationBuilder::new(), |b| drum(b, dt, 1, quick)) {
                Some(b) => {
                    let ae = b.angle - reference.angle;
                    let se = b.surface_speed / reference.surface_speed - 1.0;
                    let me = b.msd / reference.msd - 1.0;
                    println!(
                        "| {} | {dt:.2e} | {:.2} | {ae:+.2} | {:.4} | {se:+.3} | {:.3e} | {me:+.2} | {:.2} |",
                        s.name(),
                        b.angle,
                        b.surface_speed,
                        b.msd,
                        b.cost
                    );
                    writeln!(
                        csv,
                        "{},{dt:e},{},{ae},{},{se},{},{me},{}",
                        s.name(),
                        b.angle,
                        b.surface_speed,
                        b.msd,
                        b.cost
                    )?;
                    pts.push((b.cost, ae.abs().max(1e-3)));
                }
                None => {
                    println!("| {} | {dt:.2e} | unstable | | | | | | |", s.name());
                    writeln!(csv, "{},{dt:e},nan,nan,nan,nan,nan,nan,nan", s.name())?;
                }
            }
        }
        cost_err.push((s, pts));
    }
    drumdem::fs::write_atomic(out.join("drum.csv"), csv.as_bytes())?;
    println!("noise floor of the bed angle (two seeds at the reference dt): {noise:.2} deg");

    // Charts.
    let colours = [RED, BLUE, GREEN];
    {
        let path = out.join("collisions.svg");
        let mut svg = String::new();
        // Rendered into memory, then written atomically.
        {
            let root = SVGBackend::with_string(&mut svg, (720, 480)).into_drawing_area();
            root.fill(&WHITE)?;
            let mut chart = ChartBuilder::on(&root)
                .caption("Restitution error of a binary collision (mean over 8 contact phases)", ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d((1e-6..1e-4).log_scale(), (1e-5..1.0).log_scale())?;
            chart.configure_mesh().x_desc("dt (s)").y_desc("|e - e0| / e0").draw()?;
            for ((s, pts), c) in series.iter().zip(colours) {
                chart
                    .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1.max(1e-5))), c.stroke_width(2)))?
                    .label(s.name())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                chart.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1.max(1e-5)), 3, c.filled())))?;
            }
            chart.configure_series_labels().border_style(BLACK).background_style(WHITE).draw()?;
            root.present()?;
        }
        drumdem::fs::write_atomic(&path, svg.as_bytes())?;
    }
    {
        let path = out.join("speed_vs_error.svg");
        let mut svg = String::new();
        // Rendered into memory, then written atomically.
        {
            let root = SVGBackend::with_string(&mut svg, (720, 480)).into_drawing_area();
            root.fill(&WHITE)?;
            let xmax = cost_err.iter().flat_map(|s| s.1.iter().map(|p| p.0)).fold(1.0, f64::max) * 1.3;
            let mut chart = ChartBuilder::on(&root)
                .caption("Drum: bed-angle error against cost", ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d((0.1..xmax).log_scale(), (1e-3..10.0).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("wall seconds per simulated second (552 particles, 1 thread)")
                .y_desc("|angle - reference| (deg)")
                .draw()?;
            for ((s, pts), c) in cost_err.iter().zip(colours) {
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
                    .label(s.name())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
            }
            chart
                .draw_series(LineSeries::new([(0.1, noise.max(1e-3)), (xmax, noise.max(1e-3))], BLACK.stroke_width(1)))?
                .label("noise floor (other seed)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            chart.configure_series_labels().border_style(BLACK).background_style(WHITE).draw()?;
            root.present()?;
        }
        drumdem::fs::write_atomic(&path, svg.as_bytes())?;
    }
    println!("\nwrote {}", out.display());
    Ok(())
}
