//! Speed against error: which integrator and time step give a stated accuracy cheapest.
//!
//! ```text
//! cargo run --release --example speed_vs_error -- [--out DIR] [--full] [--drum-only]
//! ```
//! `--drum-only` runs section 3 alone (the reference and every scheme, the same seeds) and
//! writes `drum.csv`, `drum_blocks.csv` and its chart `speed_vs_error.svg` only.
//! Writes `collisions.csv`, `elastic.csv`, `drum.csv`, `drum_blocks.csv` and two charts
//! (`collisions.svg`, `speed_vs_error.svg`) to `DIR` (default `out/speed_vs_error`):
//! 1. binary collisions against the closed form (restitution with the cutoff, contact
//!    duration, peak overlap) for dt from t_col/200 to t_col/5, averaged over 8 contact
//!    phases, per integrator, with the observed order and the cost of the collision runs
//!    (wall and CPU seconds per simulated second, repeated until long enough to time);
//! 2. an elastic case (η = 0): kinetic-energy error after 50 collisions with the end plates;
//! 3. a small periodic drum at 10 rpm: bed angle, surface speed and axial MSD averaged over
//!    several rotations, with standard errors by batch means, against an AB3 run at a fine
//!    dt; a difference is reported as resolved only when it exceeds twice its standard error.
//!
//! The charts plot error against cost, log–log; the cost is CPU seconds per simulated second
//! where the OS reports it (Linux), since on a shared machine wall time also counts other
//! processes' turns; wall time is printed and written beside it.

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use std::fmt::Write;
use std::time::Instant;

use drumdem::contact::cutoff_collision;
use drumdem::measure::{bed_angle_degrees, surface_speed};
use drumdem::prelude::*;
use plotters::coord::Shift;
use plotters::prelude::*;

const R: f64 = 1.5e-3;

/// The drum study (full run): particles, warm-up (s), block length (s), number of blocks,
/// time steps per scheme (s).
const DRUM_COUNT: usize = 220;
const DRUM_WARM: f64 = 2.0;
const DRUM_BLOCK: f64 = 1.0;
const DRUM_BLOCKS: usize = 20;
const DRUM_DTS: [f64; 2] = [2e-5, 1e-5];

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
    /// Chart style: colour, marker, dashed line.
    fn style(self) -> (RGBColor, Mark, bool) {
        match self {
            Scheme::Ab3 => (RGBColor(200, 30, 30), Mark::Circle, false),
            Scheme::Verlet => (RGBColor(20, 60, 200), Mark::Triangle, false),
            Scheme::Euler => (RGBColor(0, 140, 60), Mark::Square, true),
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
            // Velocity Verlet and symplectic Euler evaluate at positions a whole increment
            // ahead of the springs: the explicit spring update is their second-order one
            // (the midpoint update, the default law's, is refused with them).
            Scheme::Verlet => {
                let $b = $builder.law(LinearSpringDashpot::table1_explicit()).integrator(VelocityVerlet::new());
                $body
            }
            Scheme::Euler => {
                let $b = $builder.law(LinearSpringDashpot::table1_explicit()).integrator(SymplecticEuler::new());
                $body
            }
        }
    };
}

/// Simulated time of one collision run, s.
const COLLISION_RUN: f64 = 3e-3;

/// One head-on collision's read-outs and the time its stepping loop took.
#[derive(Clone, Copy, Debug)]
struct Collision {
    restitution: f64,
    /// Time until F_n = 0, s.
    contact: f64,
    peak: f64,
    wall: f64,
    /// CPU seconds (NaN where the OS does not say).
    cpu: f64,
}

/// One head-on collision, or None when the run failed (unstable).
fn collision<I: Integrator + Clone>(
    b: SimulationBuilder<LinearSpringDashpot, FreeSpace, I>,
    dt: f64,
    phase: f64,
) -> Option<Collision> {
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
    let (t0, c0) = (Instant::now(), thread_times());
    for n in 0..((COLLISION_RUN / dt) as u64) {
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
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_between(&c0);
    let p = sim.particles();
    let e = (p.velocities()[1].x - p.velocities()[0].x) / (2.0 * v);
    Some(Collision { restitution: e, contact: (force_end? - first?) as f64 * dt, peak, wall, cpu })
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
    // No tangential contact (one sphere between frictionless plates): the explicit update
    // goes with every scheme.
    let law = LinearSpringDashpot { eta_n: 0.0, eta_t: 0.0, ..LinearSpringDashpot::table1_explicit() };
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

/// The drum study's set-up: geometry, fill and run length.
#[derive(Clone, Copy, Debug)]
struct DrumPlan {
    radius: f64,
    length: f64,
    rpm: f64,
    count: usize,
    /// Warm-up before the first block, s.
    warm: f64,
    /// Length of one block (batch), s.
    block: f64,
    /// Number of blocks.
    blocks: usize,
    /// Samples of bed angle and surface speed per block.
    samples: usize,
}

/// One drum run: block means of the read-outs and the cost.
#[derive(Clone, Debug)]
struct DrumRun {
    scheme: &'static str,
    dt: f64,
    seed: u64,
    angle: Vec<f64>,
    speed: Vec<f64>,
    msd: Vec<f64>,
    /// Wall seconds per simulated second, warm-up included.
    cost: f64,
    /// The process's CPU seconds per simulated second (NaN where the OS does not say): the
    /// wall cost less the time the shared machine ran other work.
    cpu_cost: f64,
}

/// CPU seconds of each of this process's threads, by thread id (Linux:
/// `/proc/self/task/*/schedstat`, nanoseconds on a CPU); None elsewhere.
fn thread_times() -> Option<std::collections::HashMap<String, f64>> {
    let mut out = std::collections::HashMap::new();
    for task in std::fs::read_dir("/proc/self/task").ok()?.flatten() {
        // A thread may exit between the listing and the read: skip it.
        let path = task.path();
        let Ok(t) = std::fs::read_to_string(path.join("schedstat")) else { continue };
        let Some(Ok(ns)) = t.split_whitespace().next().map(str::parse::<f64>) else { continue };
        out.insert(task.file_name().to_string_lossy().into_owned(), ns * 1e-9);
    }
    (!out.is_empty()).then_some(out)
}

/// CPU seconds spent between two [`thread_times`] readings by the threads alive at both (a
/// simulation steps on its own pool's thread; pool threads of earlier, dropped simulations
/// may exit in between and are left out); NaN where either reading is missing. On a shared
/// machine this is the wall time the work would take on an idle core.
fn cpu_between(a: &Option<std::collections::HashMap<String, f64>>) -> f64 {
    match (a, thread_times()) {
        (Some(a), Some(b)) => b.iter().filter_map(|(tid, t)| a.get(tid).map(|t0| t - t0)).sum(),
        _ => f64::NAN,
    }
}

fn drum<I: Integrator + Clone>(
    b: SimulationBuilder<LinearSpringDashpot, FreeSpace, I>,
    scheme: &'static str,
    dt: f64,
    seed: u64,
    plan: &DrumPlan,
) -> Option<DrumRun> {
    let mut sim = b
        .geometry(Drum::periodic(plan.radius, plan.length, rpm(plan.rpm)))
        .fill(Fill::lattice(plan.count))
        .seed(seed)
        .dt(dt)
        .allow_large_dt()
        .threads(1)
        .build()
        .ok()?;
    let (t0, c0) = (Instant::now(), thread_times());
    sim.run_for(plan.warm).ok()?;
    let n = sim.particles().len();
    let mut out = DrumRun { scheme, dt, seed, angle: vec![], speed: vec![], msd: vec![], cost: 0.0, cpu_cost: 0.0 };
    for _ in 0..plan.blocks {
        let p = sim.particles();
        let z0: Vec<(u32, f64)> = (0..n).map(|i| (p.ids()[i], p.unwrapped_z(i))).collect();
        let (mut a, mut s) = (0.0, 0.0);
        for _ in 0..plan.samples {
            sim.run_for(plan.block / plan.samples as f64).ok()?;
            a += bed_angle_degrees(sim.particles()) / plan.samples as f64;
            s += surface_speed(sim.particles(), 0.1) / plan.samples as f64;
        }
        let p = sim.particles();
        let msd = z0.iter().map(|&(id, z)| Some((p.unwrapped_z(p.index_of(id)?) - z).powi(2))).sum::<Option<f64>>()?;
        out.angle.push(a);
        out.speed.push(s);
        out.msd.push(msd / n as f64);
    }
    let simulated = plan.warm + plan.blocks as f64 * plan.block;
    out.cost = t0.elapsed().as_secs_f64() / simulated;
    out.cpu_cost = cpu_between(&c0) / simulated;
    Some(out)
}

/// Mean and its standard error (sample standard deviation / √n) of block means.
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Standard error from blocks twice as long (adjacent pairs merged): close to [`mean_se`]
/// when the blocks are decorrelated.
fn se_doubled(x: &[f64]) -> f64 {
    let pairs: Vec<f64> = x.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
    mean_se(&pairs).1
}

/// Mean and the larger of the standard errors from blocks and from blocks twice as long: the
/// error bar used throughout (it does not shrink where adjacent blocks are still correlated).
fn mean_se_safe(x: &[f64]) -> (f64, f64) {
    let (m, se) = mean_se(x);
    (m, se.max(se_doubled(x)))
}

/// Lag-1 autocorrelation of the block means.
fn lag1(x: &[f64]) -> f64 {
    let (m, _) = mean_se(x);
    let c0 = x.iter().map(|v| (v - m).powi(2)).sum::<f64>();
    let c1 = x.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>();
    c1 / c0
}

/// A run's read-out against the reference's: difference (absolute for the angle, relative
/// for the others) and its combined standard error (the runs are independent: other seeds).
#[derive(Clone, Copy, Debug)]
struct Diff {
    value: f64,
    se: f64,
}

impl Diff {
    fn absolute(x: &[f64], reference: &[f64]) -> Self {
        let ((a, sa), (b, sb)) = (mean_se_safe(x), mean_se_safe(reference));
        Diff { value: a - b, se: sa.hypot(sb) }
    }
    fn relative(x: &[f64], reference: &[f64]) -> Self {
        let ((a, sa), (b, sb)) = (mean_se_safe(x), mean_se_safe(reference));
        Diff { value: a / b - 1.0, se: (sa / b).hypot(a * sb / (b * b)) }
    }
    /// |difference| in units of its standard error.
    fn z(self) -> f64 {
        (self.value / self.se).abs()
    }
    fn resolved(self) -> bool {
        self.z() > 2.0
    }
    fn verdict(self) -> String {
        if self.resolved() {
            format!("resolved ({:.2} SE)", self.z())
        } else {
            format!("below resolution ({:.2} SE)", self.z())
        }
    }
}

/// Marker shapes, so that curves that coincide stay distinguishable.
#[derive(Clone, Copy, Debug)]
enum Mark {
    Circle,
    Triangle,
    Square,
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;
/// Per collision point: (t_col/dt, cost, restitution error).
type CollisionPoints = Vec<(f64, f64, f64)>;
/// Per drum run: (cost, bed-angle, surface-speed and axial-MSD differences).
type DrumPoints = Vec<(f64, [Diff; 3])>;
type Res<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Draws a marker of `size` pixels at `p`, filled or hollow.
fn marker(chart: &mut Chart, p: (f64, f64), mark: Mark, colour: RGBColor, filled: bool, size: i32) -> Res<()> {
    let style = if filled { colour.filled() } else { colour.stroke_width(2) };
    let at = EmptyElement::at(p);
    match mark {
        Mark::Circle => chart.draw_series(std::iter::once(at + Circle::new((0, 0), size, style)))?,
        Mark::Triangle if filled => chart.draw_series(std::iter::once(at + Polygon::new(triangle(size + 2), style)))?,
        Mark::Triangle => chart.draw_series(std::iter::once(at + PathElement::new(triangle(size + 2), style)))?,
        Mark::Square => {
            chart.draw_series(std::iter::once(at + Rectangle::new([(-size, -size), (size, size)], style)))?
        }
    };
    Ok(())
}

/// A triangle of circumradius `size` pixels (plotters' `TriangleMarker` is always filled).
/// Its corners, the first repeated (a closed outline).
fn triangle(size: i32) -> Vec<(i32, i32)> {
    let s = f64::from(size);
    [-90.0f64, 30.0, 150.0, 270.0]
        .iter()
        .map(|d| ((s * d.to_radians().cos()).round() as i32, (s * d.to_radians().sin()).round() as i32))
        .collect()
}

/// Draws a polyline through `pts`, solid or dashed.
fn curve(chart: &mut Chart, pts: &[(f64, f64)], colour: RGBColor, dashed: bool) -> Res<()> {
    if dashed {
        chart.draw_series(DashedLineSeries::new(pts.iter().copied(), 8, 5, colour.stroke_width(2)))?;
    } else {
        chart.draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?;
    }
    Ok(())
}

/// Tick labels for a log axis spanning `lo..hi`: every light tick within one decade, only
/// 1, 2 and 5 × 10^k over wider spans.
fn ticks(r: &std::ops::Range<f64>) -> impl Fn(&f64) -> String + use<> {
    let wide = r.end / r.start > 10.0;
    move |v: &f64| {
        let m = *v / 10f64.powi(v.log10().floor() as i32);
        let m = (m * 10.0).round() / 10.0;
        if wide && ![1.0, 2.0, 5.0, 10.0].contains(&m) { String::new() } else { tick(*v) }
    }
}

/// A log-axis tick: plain decimals from 0.01 to 1000, `2e-5` style outside.
fn tick(v: f64) -> String {
    if v.is_nan() || v <= 0.0 {
        return "0".into();
    }
    let mut e = v.log10().floor() as i32;
    let mut m = (v / 10f64.powi(e) * 10.0).round() / 10.0;
    if m >= 10.0 {
        m /= 10.0;
        e += 1;
    }
    let whole = (m - m.round()).abs() < 1e-9;
    if (-2..=3).contains(&e) {
        let digits = (-e).max(0) as usize + usize::from(!whole);
        format!("{v:.digits$}")
    } else if whole {
        format!("{}e{e}", m.round() as i64)
    } else {
        format!("{m:.1}e{e}")
    }
}

/// One legend row: colour, line (none, solid, dashed), marker (or none), filled, text.
struct Entry {
    colour: RGBColor,
    line: bool,
    mark: Option<Mark>,
    dashed: bool,
    filled: bool,
    text: String,
}

/// Draws the legend in its own panel, beside the charts (so it covers no data).
fn legend(area: &DrawingArea<SVGBackend, Shift>, entries: &[Entry]) -> Res<()> {
    let font = ("sans-serif", 14).into_font();
    let mut y = 40;
    for e in entries {
        let c = e.colour;
        if !e.line {
            // A note or a marker key, not a series: no line.
        } else if e.dashed {
            for k in 0..3 {
                area.draw(&PathElement::new(vec![(8 + 11 * k, y), (15 + 11 * k, y)], c.stroke_width(2)))?;
            }
        } else {
            area.draw(&PathElement::new(vec![(8, y), (38, y)], c.stroke_width(2)))?;
        }
        if let Some(m) = e.mark {
            let style = if e.filled { c.filled() } else { c.stroke_width(2) };
            let at = EmptyElement::at((23, y));
            match m {
                Mark::Circle => area.draw(&(at + Circle::new((0, 0), 4, style)))?,
                Mark::Triangle if e.filled => area.draw(&(at + Polygon::new(triangle(6), style)))?,
                Mark::Triangle => area.draw(&(at + PathElement::new(triangle(6), style)))?,
                Mark::Square => area.draw(&(at + Rectangle::new([(-4, -4), (4, 4)], style)))?,
            }
        }
        for (k, line) in e.text.lines().enumerate() {
            area.draw(&Text::new(line.to_string(), (46, y - 7 + 17 * k as i32), font.clone()))?;
        }
        y += 17 * e.text.lines().count() as i32 + 12;
    }
    Ok(())
}

/// Log range around `vals` with a margin factor `f`, widened down to a power of ten when it
/// holds none (plotters puts no ticks on a log axis without one).
fn span(vals: impl Iterator<Item = f64>, f: f64) -> std::ops::Range<f64> {
    let (lo, hi) = vals.filter(|v| v.is_finite() && *v > 0.0).fold((f64::MAX, 0.0f64), |a, v| (a.0.min(v), a.1.max(v)));
    let (lo, hi) = (lo / f, hi * f);
    let decade = 10f64.powf(lo.log10().floor());
    if decade * 10.0 > hi { decade..hi } else { lo..hi }
}

fn main() {
    // Errors as their messages (a `main` returning `Result` would print their Debug form).
    if let Err(e) = run_all() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run_all() -> Res<()> {
    let started = Instant::now();
    let mut out = std::path::PathBuf::from("out/speed_vs_error");
    // The short check is the default (about 40 s of CPU); the study is `--full` (about 15
    // CPU-minutes). `--quick` is still accepted: the default.
    let mut quick = true;
    let mut drum_only = false;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = it.next().ok_or("--out needs a directory")?.into(),
            "--quick" => quick = true,
            "--full" => quick = false,
            "--drum-only" => drum_only = true,
            "-h" | "--help" => cli::help(
                "Integrator and time-step study: cost against error (docs/speed-vs-error.md).",
                "speed_vs_error [--out DIR] [--quick | --full] [--drum-only]",
                &[
                    ("--out DIR", "where the CSV files and figures go (default out/speed_vs_error)"),
                    ("--quick", "the check of about 40 s (the default; the opposite of --full)"),
                    (
                        "--full",
                        "the study: 7 repeats and 0.25 s of stepping per timing, the drum at 4 time steps (about 15 CPU-minutes; default: a check of about 40 s, 3 repeats and 0.02 s)",
                    ),
                    ("--drum-only", "only the drum runs: the binary-collision sections run no case"),
                ],
            ),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    cli::out_dir("--out", &out)?;
    let law = LinearSpringDashpot::table1();
    let m = 2500.0 * std::f64::consts::PI / 6.0 * (2.0 * R).powi(3);
    let (tc_force, e0) = cutoff_collision(law.kn, law.eta_n, 0.5 * m);
    let t_col = law.collision_time(&drumdem::contact::CollisionScale::new(0.5 * m, 0.5 * R, 1.0));
    let peak0 = peak_overlap(&law, 0.5 * m, 0.5);
    println!(
        "closed form: e = {e0:.5}, F_n = 0 after {tc_force:.4e} s, peak overlap {peak0:.4e} m, t_col = {t_col:.4e} s"
    );

    // 1. Binary collisions. Each set of 8 phases is repeated at least `min_repeats` times and
    // until its stepping loops have taken `min_wall` seconds in all. The cost charted is their
    // CPU time per simulated second (the machine is shared: wall time also counts other
    // processes' turns); the fastest and the median set's wall time are recorded beside it.
    let (min_wall, min_repeats) = if quick { (0.02, 3) } else { (0.25, 7) };
    // (None with --drum-only: sections 1 and 2 run no case.)
    let divisors: &[f64] = if drum_only { &[] } else { &[200.0, 100.0, 50.0, 30.0, 20.0, 10.0, 5.0] };
    let phases = [0.0625, 0.1875, 0.3125, 0.4375, 0.5625, 0.6875, 0.8125, 0.9375];
    // Built in memory, then written atomically (complete or absent).
    let mut csv = String::new();
    writeln!(
        csv,
        "integrator,dt_s,steps_per_tcol,restitution_rel_err,contact_time_rel_err,peak_overlap_rel_err,repeats,wall_s_per_sim_s_fastest,wall_s_per_sim_s_median,cpu_s_per_sim_s"
    )?;
    // (scheme, [(divisor, cost, restitution error)])
    let mut series: Vec<(Scheme, CollisionPoints)> = Vec::new();
    println!(
        "\n| integrator | dt (s) | t_col/dt | restitution error | contact-time error | peak-overlap error | repeats | wall s / simulated s (fastest) | (median) | CPU s / simulated s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for s in SCHEMES {
        let mut pts = Vec::new();
        for &d in divisors {
            let dt = t_col / d;
            let once = || -> Option<Vec<Collision>> {
                phases.iter().map(|&ph| with_scheme!(s, SimulationBuilder::new(), |b| collision(b, dt, ph))).collect()
            };
            let Some(runs) = once() else {
                println!("| {} | {dt:.3e} | {d} | unstable | | | | | | |", s.name());
                writeln!(csv, "{},{dt:e},{d},nan,nan,nan,0,nan,nan,nan", s.name())?;
                continue;
            };
            let time =
                |rs: &[Collision]| (rs.iter().map(|r| r.wall).sum::<f64>(), rs.iter().map(|r| r.cpu).sum::<f64>());
            let mut sets = vec![time(&runs)];
            while sets.len() < min_repeats || sets.iter().map(|t| t.0).sum::<f64>() < min_wall {
                sets.push(time(&once().ok_or("a repeated collision run failed")?));
            }
            let repeats = sets.len();
            let per_sim_s = phases.len() as f64 * COLLISION_RUN;
            let cpu = sets.iter().map(|t| t.1).sum::<f64>() / (repeats as f64 * per_sim_s);
            let mut walls: Vec<f64> = sets.iter().map(|t| t.0).collect();
            walls.sort_by(f64::total_cmp);
            let (cost, cost_median) = (walls[0] / per_sim_s, walls[repeats / 2] / per_sim_s);
            let k = runs.len() as f64;
            let (mut ee, mut te, mut pe) = (0.0, 0.0, 0.0);
            for r in runs {
                ee += (r.restitution / e0 - 1.0).abs() / k;
                te += (r.contact / tc_force - 1.0).abs() / k;
                pe += (r.peak / peak0 - 1.0).abs() / k;
            }
            println!(
                "| {} | {dt:.3e} | {d} | {ee:.2e} | {te:.2e} | {pe:.2e} | {repeats} | {cost:.3} | {cost_median:.3} | {cpu:.3} |",
                s.name()
            );
            writeln!(csv, "{},{dt:e},{d},{ee:e},{te:e},{pe:e},{repeats},{cost:e},{cost_median:e},{cpu:e}", s.name())?;
            pts.push((d, if cpu.is_finite() { cpu } else { cost }, ee));
        }
        // Observed order: least-squares slope of log error vs log dt over dt <= t_col/20.
        let fit: Vec<(f64, f64)> =
            pts.iter().filter(|p| p.0 >= 20.0 * 0.9999).map(|p| ((t_col / p.0).ln(), p.2.ln())).collect();
        // Two points at least (none with --drum-only, fewer where a scheme is unstable).
        if fit.len() >= 2 {
            let nf = fit.len() as f64;
            let (mx, my) = (fit.iter().map(|p| p.0).sum::<f64>() / nf, fit.iter().map(|p| p.1).sum::<f64>() / nf);
            let slope = fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
                / fit.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
            println!(
                "| {} | observed order of the restitution error (dt ≤ t_col/20): {slope:.2} | | | | | | | |",
                s.name()
            );
        }
        series.push((s, pts));
    }
    if !drum_only {
        drumdem::fs::write_atomic(out.join("collisions.csv"), csv.as_bytes())?;
    }
    let cpu_axis_collisions = thread_times().is_some();
    // Velocity Verlet and symplectic Euler produce the same positions: their curves coincide.
    // Points paired by their t_col/dt (a scheme unstable at some dt has no point there).
    let pairs: Vec<f64> = series[1]
        .1
        .iter()
        .filter_map(|a| series[2].1.iter().find(|b| b.0 == a.0).map(|b| (a.2 / b.2 - 1.0).abs()))
        .collect();
    let coincide = pairs.iter().copied().fold(0.0, f64::max);
    let same =
        !pairs.is_empty() && pairs.len() == series[1].1.len() && pairs.len() == series[2].1.len() && coincide < 1e-3;
    if !pairs.is_empty() {
        println!(
            "velocity Verlet against symplectic Euler: largest relative difference of the restitution errors {coincide:.1e} ({} time steps)",
            pairs.len()
        );
    }

    // 2. Elastic case.
    // Built in memory, then written atomically (complete or absent).
    let mut csv = String::new();
    writeln!(csv, "integrator,dt_s,steps_per_tcol,ke_rel_err_after_50_collisions")?;
    println!("\n| integrator | dt (s) | t_col/dt | KE error after 50 wall collisions (η = 0) |");
    println!("|---|---|---|---|");
    for s in SCHEMES {
        let elastic_divisors: &[f64] = if drum_only { &[] } else { &[100.0, 50.0, 30.0, 20.0] };
        for &d in elastic_divisors {
            let dt = t_col / d;
            let err = with_scheme!(s, SimulationBuilder::new(), |b| elastic(b, dt));
            let txt = err.map_or("unstable".to_string(), |e| format!("{e:+.2e}"));
            println!("| {} | {dt:.3e} | {d} | {txt} |", s.name());
            writeln!(csv, "{},{dt:e},{d},{}", s.name(), err.unwrap_or(f64::NAN))?;
        }
    }
    if !drum_only {
        drumdem::fs::write_atomic(out.join("elastic.csv"), csv.as_bytes())?;
    }

    // 3. The drum: time averages over many blocks, one run (own seed) per scheme and dt.
    let plan = if quick {
        DrumPlan {
            radius: 0.025,
            length: 0.012,
            rpm: 10.0,
            count: DRUM_COUNT,
            warm: 0.5,
            block: 0.15,
            blocks: 4,
            samples: 10,
        }
    } else {
        DrumPlan {
            radius: 0.025,
            length: 0.012,
            rpm: 10.0,
            count: DRUM_COUNT,
            warm: DRUM_WARM,
            block: DRUM_BLOCK,
            blocks: DRUM_BLOCKS,
            samples: 25,
        }
    };
    let dts: Vec<f64> = if quick { vec![2e-5, 1e-5] } else { DRUM_DTS.to_vec() };
    let ref_dt = if quick { 5e-6 } else { 2.5e-6 };
    println!(
        "\ndrum: R = {} m, L = {} m (periodic), {} particles, {} rpm; warm-up {} s, then {} blocks of {} s ({} samples each): {} s = {:.1} rotations averaged per run",
        plan.radius,
        plan.length,
        plan.count,
        plan.rpm,
        plan.warm,
        plan.blocks,
        plan.block,
        plan.samples,
        plan.blocks as f64 * plan.block,
        plan.blocks as f64 * plan.block * plan.rpm / 60.0
    );
    let reference = drum(SimulationBuilder::new(), "reference", ref_dt, 1, &plan).ok_or("reference drum run failed")?;
    let mut runs: Vec<(Scheme, DrumRun)> = Vec::new();
    let mut seed = 1;
    for s in SCHEMES {
        for &dt in &dts {
            seed += 1;
            match with_scheme!(s, SimulationBuilder::new(), |b| drum(b, s.name(), dt, seed, &plan)) {
                Some(r) => runs.push((s, r)),
                None => println!("{} at dt = {dt:e} s: unstable", s.name()),
            }
        }
    }
    let (ra, rs, rm) = (mean_se_safe(&reference.angle), mean_se_safe(&reference.speed), mean_se_safe(&reference.msd));
    println!(
        "reference (AB3, dt = {ref_dt:e} s, seed 1): bed angle {:.3} ± {:.3} deg, surface speed {:.5} ± {:.5} m/s, axial MSD over {} s {:.3e} ± {:.1e} m², {:.2} s wall ({:.2} s on CPU) per simulated s",
        ra.0, ra.1, rs.0, rs.1, plan.block, rm.0, rm.1, reference.cost, reference.cpu_cost
    );
    // Are the blocks decorrelated? Lag-1 autocorrelation of the block means and the standard
    // error from blocks twice as long, pooled over all runs.
    let all: Vec<&DrumRun> = std::iter::once(&reference).chain(runs.iter().map(|r| &r.1)).collect();
    let pooled = |f: &dyn Fn(&DrumRun) -> &Vec<f64>| {
        let k = all.len() as f64;
        let r1 = all.iter().map(|r| lag1(f(r))).sum::<f64>() / k;
        let ratio = all.iter().map(|r| se_doubled(f(r)) / mean_se(f(r)).1).sum::<f64>() / k;
        (r1, ratio)
    };
    let (a1, a2) = pooled(&|r| &r.angle);
    let (s1, s2) = pooled(&|r| &r.speed);
    let (m1, m2) = pooled(&|r| &r.msd);
    println!(
        "block check (mean over {} runs): lag-1 autocorrelation of block means: angle {a1:+.2}, surface speed {s1:+.2}, MSD {m1:+.2}; SE(2 × block) / SE(block): angle {a2:.2}, surface speed {s2:.2}, MSD {m2:.2}",
        all.len()
    );

    // Built in memory, then written atomically (complete or absent).
    let mut csv = String::new();
    let mut blocks_csv = String::new();
    writeln!(blocks_csv, "integrator,dt_s,seed,block,t_end_s,bed_angle_deg,surface_speed_m_s,axial_msd_m2")?;
    for r in &all {
        for k in 0..r.angle.len() {
            let t_end = plan.warm + (k + 1) as f64 * plan.block;
            writeln!(
                blocks_csv,
                "{},{:e},{},{k},{t_end},{},{},{:e}",
                r.scheme, r.dt, r.seed, r.angle[k], r.speed[k], r.msd[k]
            )?;
        }
    }
    writeln!(
        csv,
        "integrator,dt_s,seed,blocks,block_s,bed_angle_deg,bed_angle_se_deg,angle_diff_deg,angle_diff_se_deg,angle_resolved,surface_speed_m_s,surface_speed_se_m_s,surface_speed_rel_diff,surface_speed_rel_diff_se,surface_speed_resolved,axial_msd_m2,axial_msd_se_m2,msd_rel_diff,msd_rel_diff_se,msd_resolved,wall_s_per_sim_s,cpu_s_per_sim_s"
    )?;
    writeln!(
        csv,
        "reference,{ref_dt:e},1,{},{},{},{},0,0,,{},{},0,0,,{:e},{:e},0,0,,{},{}",
        plan.blocks, plan.block, ra.0, ra.1, rs.0, rs.1, rm.0, rm.1, reference.cost, reference.cpu_cost
    )?;
    println!(
        "\n| integrator | dt (s) | bed angle (°) | − reference (°) | | surface speed (m/s) | rel. difference | | axial MSD (m²) | rel. difference | | wall s / simulated s | CPU s / simulated s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    // (scheme, [(cost, angle diff, speed diff)])
    let mut cost_err: Vec<(Scheme, DrumPoints)> = SCHEMES.iter().map(|&s| (s, vec![])).collect();
    for (s, r) in &runs {
        let (a, sp, ms) = (mean_se_safe(&r.angle), mean_se_safe(&r.speed), mean_se_safe(&r.msd));
        let da = Diff::absolute(&r.angle, &reference.angle);
        let ds = Diff::relative(&r.speed, &reference.speed);
        let dm = Diff::relative(&r.msd, &reference.msd);
        println!(
            "| {} | {:.2e} | {:.3} ± {:.3} | {:+.3} ± {:.3} | {} | {:.5} ± {:.5} | {:+.4} ± {:.4} | {} | {:.3e} ± {:.1e} | {:+.3} ± {:.3} | {} | {:.2} | {:.2} |",
            s.name(),
            r.dt,
            a.0,
            a.1,
            da.value,
            da.se,
            da.verdict(),
            sp.0,
            sp.1,
            ds.value,
            ds.se,
            ds.verdict(),
            ms.0,
            ms.1,
            dm.value,
            dm.se,
            dm.verdict(),
            r.cost,
            r.cpu_cost
        );
        writeln!(
            csv,
            "{},{:e},{},{},{},{},{},{},{},{},{},{},{},{},{},{:e},{:e},{},{},{},{},{}",
            s.name(),
            r.dt,
            r.seed,
            r.angle.len(),
            plan.block,
            a.0,
            a.1,
            da.value,
            da.se,
            da.resolved(),
            sp.0,
            sp.1,
            ds.value,
            ds.se,
            ds.resolved(),
            ms.0,
            ms.1,
            dm.value,
            dm.se,
            dm.resolved(),
            r.cost,
            r.cpu_cost
        )?;
        if let Some(e) = cost_err.iter_mut().find(|e| e.0.name() == s.name()) {
            // The chart's cost: CPU seconds where the OS reports them (on a shared machine the
            // wall time also counts other processes' turns), else wall seconds.
            e.1.push((if r.cpu_cost.is_finite() { r.cpu_cost } else { r.cost }, [da, ds, dm]));
        }
    }
    let cpu_axis = runs.iter().all(|r| r.1.cpu_cost.is_finite());
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
    };
    let res: Vec<f64> =
        (0..3).map(|k| 2.0 * median(cost_err.iter().flat_map(|e| e.1.iter().map(|p| p.1[k].se)).collect())).collect();
    let resolved = |k: usize| cost_err.iter().map(|e| e.1.iter().filter(|p| p.1[k].resolved()).count()).sum::<usize>();
    println!(
        "resolution (2 × median combined SE): bed angle {:.3} deg, surface speed {:.2} %, axial MSD {:.1} %; differences resolved: bed angle {} of {n}, surface speed {} of {n}, axial MSD {} of {n}",
        res[0],
        100.0 * res[1],
        100.0 * res[2],
        resolved(0),
        resolved(1),
        resolved(2),
        n = runs.len()
    );
    drumdem::fs::write_atomic(out.join("drum.csv"), csv.as_bytes())?;
    drumdem::fs::write_atomic(out.join("drum_blocks.csv"), blocks_csv.as_bytes())?;

    // Charts: the collisions' only when sections 1 and 2 ran.
    if !drum_only {
        let path = out.join("collisions.svg");
        let mut svg = String::new();
        // Rendered into memory, then written atomically.
        {
            let root = SVGBackend::with_string(&mut svg, (960, 540)).into_drawing_area();
            root.fill(&WHITE)?;
            let root = root.titled(
                "Binary collision: restitution error against cost (mean over 8 contact phases)",
                ("sans-serif", 18),
            )?;
            let (left, right) = root.split_horizontally(700);
            let x = span(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)), 1.5);
            let y = span(series.iter().flat_map(|s| s.1.iter().map(|p| p.2)), 2.0);
            let mut chart = ChartBuilder::on(&left)
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(65)
                .build_cartesian_2d(x.clone().log_scale(), y.clone().log_scale())?;
            let (fx, fy) = (ticks(&x), ticks(&y));
            chart
                .configure_mesh()
                .x_desc(if cpu_axis_collisions {
                    "CPU seconds per simulated second (2 spheres, 1 thread: wall seconds on an idle core)"
                } else {
                    "wall seconds per simulated second (2 spheres, 1 thread; fastest repeat)"
                })
                .y_desc("|e − e0| / e0")
                .x_labels(30)
                .y_labels(30)
                .bold_line_style(BLACK.mix(0.08))
                .light_line_style(TRANSPARENT)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .label_style(("sans-serif", 14))
                .draw()?;
            for (s, pts) in &series {
                let (c, mk, dashed) = s.style();
                let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.1, p.2)).collect();
                curve(&mut chart, &xy, c, dashed)?;
                for &p in &xy {
                    marker(&mut chart, p, mk, c, !dashed, 4)?;
                }
            }
            // t_col/dt beside the AB3 points (the other schemes use the same dt values).
            for &(d, cx, e) in &series[0].1 {
                chart.draw_series(std::iter::once(
                    EmptyElement::at((cx, e)) + Text::new(format!("{d}"), (-8, -22), ("sans-serif", 12).into_font()),
                ))?;
            }
            let mut entries: Vec<Entry> = series
                .iter()
                .map(|(s, _)| {
                    let (colour, mark, dashed) = s.style();
                    Entry { colour, line: true, mark: Some(mark), dashed, filled: !dashed, text: s.name().to_string() }
                })
                .collect();
            if same {
                entries[2].text = format!(
                    "symplectic-euler (dashed,\nhollow): coincides with\nvelocity Verlet (same\npositions; errors agree\nto {coincide:.0e} relative)"
                );
            }
            entries.push(Entry {
                colour: BLACK,
                line: false,
                mark: None,
                dashed: false,
                filled: false,
                text: format!(
                    "numbers above points: t_col/dt\n(t_col = {t_col:.3e} s)\n\ncost: stepping loops of the\n8 phase runs, {} ms of\nsimulated time each, ≥ {min_repeats}\nrepeats (≥ {min_wall} s of wall\ntime in all), per simulated s",
                    COLLISION_RUN * 1e3
                ),
            });
            legend(&right, &entries)?;
            root.present()?;
        }
        drumdem::fs::write_atomic(&path, svg.as_bytes())?;
    }
    {
        let path = out.join("speed_vs_error.svg");
        let mut svg = String::new();
        // Rendered into memory, then written atomically.
        {
            let root = SVGBackend::with_string(&mut svg, (960, 1040)).into_drawing_area();
            root.fill(&WHITE)?;
            let root = root.titled(
                &format!(
                    "Drum ({} particles, {} rpm): time-averaged read-outs against AB3 at dt = {ref_dt:e} s",
                    plan.count, plan.rpm
                ),
                ("sans-serif", 18),
            )?;
            let (left, right) = root.split_horizontally(700);
            let panels = left.split_evenly((3, 1));
            let x = span(cost_err.iter().flat_map(|s| s.1.iter().map(|p| p.0)), 1.3);
            for (k, panel) in panels.iter().enumerate() {
                let pick = |p: &(f64, [Diff; 3])| p.1[k];
                let scale = if k == 0 { 1.0 } else { 100.0 };
                let hi =
                    cost_err.iter().flat_map(|s| s.1.iter().map(|p| scale * (pick(p).value.abs() + 2.0 * pick(p).se)));
                let lo = cost_err
                    .iter()
                    .flat_map(|s| s.1.iter().flat_map(|p| [scale * pick(p).value.abs(), scale * pick(p).se]));
                let y = span(hi.chain(lo), 2.0);
                let y = (y.start.max(y.end * 1e-3))..y.end;
                let mut chart = ChartBuilder::on(panel)
                    .margin(12)
                    .x_label_area_size(42)
                    .y_label_area_size(65)
                    .build_cartesian_2d(x.clone().log_scale(), y.clone().log_scale())?;
                let (fx, fy) = (ticks(&x), ticks(&y));
                chart
                    .configure_mesh()
                    .x_desc(if cpu_axis {
                        "CPU seconds per simulated second (1 thread: wall seconds on an idle core)"
                    } else {
                        "wall seconds per simulated second (1 thread)"
                    })
                    .x_labels(30)
                    .y_labels(30)
                    .bold_line_style(BLACK.mix(0.08))
                    .light_line_style(TRANSPARENT)
                    .y_desc(match k {
                        0 => "|bed angle − reference| (°)",
                        1 => "|surface speed / reference − 1| (%)",
                        _ => "|axial MSD over a block / reference − 1| (%)",
                    })
                    .x_label_formatter(&fx)
                    .y_label_formatter(&fy)
                    .label_style(("sans-serif", 14))
                    .draw()?;
                let res = scale * res[k];
                chart.draw_series(DashedLineSeries::new(
                    [(x.start, res), (x.end, res)],
                    6,
                    4,
                    BLACK.stroke_width(1),
                ))?;
                for (s, pts) in &cost_err {
                    let (c, mk, dashed) = s.style();
                    let xy: Vec<(f64, f64)> =
                        pts.iter().map(|p| (p.0, (scale * pick(p).value.abs()).max(y.start))).collect();
                    curve(&mut chart, &xy, c, dashed)?;
                    for (p, &(cx, cy)) in pts.iter().zip(&xy) {
                        let d = pick(p);
                        let (lo, hi) = (scale * (d.value.abs() - 2.0 * d.se), scale * (d.value.abs() + 2.0 * d.se));
                        let lo = lo.max(y.start);
                        chart.draw_series(std::iter::once(PathElement::new(
                            vec![(cx, lo), (cx, hi)],
                            c.stroke_width(1),
                        )))?;
                        chart.draw_series(std::iter::once(
                            EmptyElement::at((cx, hi)) + PathElement::new(vec![(-4, 0), (4, 0)], c.stroke_width(1)),
                        ))?;
                        marker(&mut chart, (cx, cy), mk, c, d.resolved(), 4)?;
                    }
                }
            }
            let mut entries: Vec<Entry> = cost_err
                .iter()
                .map(|(s, _)| {
                    let (colour, mark, dashed) = s.style();
                    Entry { colour, line: true, mark: Some(mark), dashed, filled: true, text: s.name().to_string() }
                })
                .collect();
            entries.push(Entry {
                colour: BLACK,
                line: false,
                mark: Some(Mark::Circle),
                dashed: false,
                filled: false,
                text: "filled: resolved, |difference|\n> 2 SE; hollow: below the\nresolution (< 2 SE)".into(),
            });
            entries.push(Entry {
                colour: BLACK,
                line: true,
                mark: None,
                dashed: true,
                filled: false,
                text: "resolution: 2 × median\ncombined SE".into(),
            });
            entries.push(Entry {
                colour: BLACK,
                line: false,
                mark: None,
                dashed: false,
                filled: false,
                text: format!(
                    "bars: |difference| ± 2 SE\n(cut at the axis floor)\n\neach point: one run, mean\nof {} blocks of {} s\n({:.1} rotations) after {} s\nwarm-up; SE by batch means\n(the larger of 1- and 2-block\nbatches), combined with the\nreference's\n\ndt per scheme (s), left to right:\n{}",
                    plan.blocks,
                    plan.block,
                    plan.blocks as f64 * plan.block * plan.rpm / 60.0,
                    plan.warm,
                    dts.iter().map(|d| format!("{d:e}")).collect::<Vec<_>>().join(", ")
                ),
            });
            legend(&right, &entries)?;
            root.present()?;
        }
        drumdem::fs::write_atomic(&path, svg.as_bytes())?;
    }
    let what = if drum_only { " (drum only)" } else { "" };
    println!("\nwrote {}{what} in {:.0} s", out.display(), started.elapsed().as_secs_f64());
    Ok(())
}
