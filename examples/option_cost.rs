//! The price of each option of a contact law or drum, side by side in one process: every
//! variant of the reference drum (Table 1's 11 220 spheres, periodic ends) is built once and
//! warmed up, then each round times `--steps` steps of every variant in turn, and each
//! option's cost is the ratio of its throughput to its plain twin's in the same round (the
//! median over rounds is printed with the range). Run niced machines quiet: the ratio of
//! neighbouring runs is what this host can resolve (±20 % run to run).
//!
//! ```text
//! cargo run --release --example option_cost -- [--rounds N] [--steps N] [--warm N]
//!     [--threads N] [--state FILE] [--poured-warm S] [--only NAME,NAME,...]
//! ```
//!
//! Variants and their plain twins (the option's price is variant / twin, in particle-steps/s):
//!
//! | variant | what it adds | twin |
//! |---|---|---|
//! | `hertz` | Hertz–Mindlin (soft glass of `peers/liggghts/props_hertz.in`) | `linear` |
//! | `hertz-cdt` | constant rolling torque (`cdt`, μ_r = 0.1), a composed law | `hertz` |
//! | `hertz-epsd2` | elastic–plastic rolling spring k_t R*² (`epsd2`, μ_r = 0.1), dt = 8e-6 s (its half period / 30) | `hertz` |
//! | `hertz-table2` | a pair table of Hertz laws, two species (every other particle) | `hertz` |
//! | `lifters` | six straight lifters 10 mm high, 5 mm thick (linear law) | `smooth` |
//! | `poured-bi` | a poured bed of 2.4 / 3.6 mm spheres, equal volumes | `poured-mono` |
//!
//! `linear`, `hertz` and its options start from `peers/data/state_spun_pbc.data`; `lifters`
//! and `smooth` from the same state less the particles a lifter would overlap (the same
//! particles in both); the poured beds settle and turn `--poured-warm` seconds first. The
//! table also gives each variant's touching pairs per particle at the end, since a variant
//! whose bed packs differently does different work per particle-step.

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use std::time::Instant;

use drumdem::contact::{Cdt, Epsd};
use drumdem::io::{DataAtom, read_lammps_data};
use drumdem::prelude::*;

struct Args {
    rounds: usize,
    steps: u64,
    warm: u64,
    threads: usize,
    state: String,
    poured_warm: f64,
    only: Option<Vec<String>>,
}

/// Every variant, with its twin (`None`: a reference only).
const VARIANTS: [(&str, Option<&str>); 9] = [
    ("linear", None),
    ("hertz", Some("linear")),
    ("hertz-cdt", Some("hertz")),
    ("hertz-epsd2", Some("hertz")),
    ("hertz-table2", Some("hertz")),
    ("smooth", None),
    ("lifters", Some("smooth")),
    ("poured-mono", None),
    ("poured-bi", Some("poured-mono")),
];

fn parse() -> Result<Args, String> {
    let mut a = Args {
        rounds: 3,
        steps: 2000,
        warm: 500,
        threads: 1,
        state: "peers/data/state_spun_pbc.data".into(),
        poured_warm: 0.4,
        only: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--rounds" => a.rounds = cli::whole("--rounds", &value()?)?,
            "--steps" => a.steps = cli::step_count("--steps", &value()?)?,
            "--warm" => a.warm = cli::step_count("--warm", &value()?)?,
            "--threads" => a.threads = cli::whole("--threads", &value()?)?,
            "--state" => a.state = value()?,
            "--poured-warm" => {
                a.poured_warm = cli::number("--poured-warm", &value()?)?;
                if !(a.poured_warm.is_finite() && (0.0..=100.0).contains(&a.poured_warm)) {
                    return Err(format!("--poured-warm expects seconds in [0, 100], got {}", a.poured_warm));
                }
            }
            "--only" => {
                let names: Vec<String> = value()?.split(',').map(|s| s.trim().to_string()).collect();
                for n in &names {
                    if !VARIANTS.iter().any(|(v, _)| v == n) {
                        let all: Vec<&str> = VARIANTS.iter().map(|(v, _)| *v).collect();
                        return Err(format!("--only: unknown variant '{n}' (one of {})", all.join(", ")));
                    }
                }
                a.only = Some(names);
            }
            "-h" | "--help" => cli::help(
                "The price of each law and drum option against its plain twin, side by side in one process.",
                "option_cost [--rounds N] [--steps N] [--warm N] [--threads N] [--state FILE] [--poured-warm S] \
                 [--only NAME,...]",
                &[
                    ("--rounds N", "rounds of timed runs, every variant once per round (default 3)"),
                    ("--steps N", "timed steps per variant and round (default 2000)"),
                    ("--warm N", "untimed steps per variant before the first round (default 500)"),
                    ("--threads N", "threads (default 1)"),
                    ("--state FILE", "spun-up LAMMPS data file (default peers/data/state_spun_pbc.data)"),
                    ("--poured-warm S", "simulated seconds the poured beds settle and turn first (default 0.4)"),
                    ("--only NAME,...", "these variants (and their twins) only (default: every variant)"),
                ],
            ),
            other => return Err(format!("unknown flag {other} (see --help)")),
        }
    }
    if a.rounds == 0 || a.steps == 0 {
        return Err("--rounds and --steps must be at least 1".into());
    }
    if a.threads == 0 {
        return Err("--threads must be at least 1".into());
    }
    Ok(a)
}

type Built = Result<Box<dyn AnySimulation>, Box<dyn std::error::Error>>;

/// The soft glass of `peers/liggghts/props_hertz.in`, the Hertz variants' material.
fn glass() -> Material {
    Material::new("soft glass (peers/liggghts/props_hertz.in)", 5e6, 0.3, 0.6, 0.7)
}

/// The variant `name`, built from `atoms` (the spun-up state) and warmed up.
fn build(name: &str, a: &Args, atoms: &[DataAtom]) -> Built {
    let glass = glass();
    let stiff = Material::new("rougher glass", 5e6, 0.3, 0.5, 0.5);
    let explicit = TangentialUpdate::Explicit;
    let hertz = HertzMindlin::mixed(&glass, &glass)?.with_tangential(explicit);
    let inits: Vec<ParticleInit> =
        atoms.iter().enumerate().map(|(i, x)| x.init.with_density(x.density).with_species((i % 2) as u16)).collect();
    let mono: Vec<ParticleInit> = inits.iter().map(|p| p.with_species(0)).collect();
    let drum = Drum::<Periodic>::table1();
    let base = || SimulationBuilder::new().geometry(drum).threads(a.threads);
    let mut sim: Box<dyn AnySimulation> = match name {
        "linear" => Box::new(base().law(LinearSpringDashpot::table1_explicit()).add_particles(mono).build()?),
        "hertz" => Box::new(base().law(hertz).add_particles(mono).build()?),
        "hertz-cdt" => Box::new(base().law(hertz.composed().with_rolling(Cdt::new(0.1))).add_particles(mono).build()?),
        "hertz-epsd2" => {
            // The rolling spring's half period sets dt below the Hertz law's 1e-5 s.
            let law = hertz.composed().with_rolling(Epsd::epsd2(0.1));
            Box::new(base().law(law).dt(8e-6).add_particles(mono).build()?)
        }
        "hertz-table2" => {
            let law = PairTable::from_species(&[glass.clone(), stiff], &glass, |p, q| {
                Ok(HertzMindlin::mixed(p, q)?.with_tangential(explicit))
            })?;
            Box::new(base().law(law).add_particles(inits).build()?)
        }
        "smooth" | "lifters" => {
            let shell = LifterDrum::new(drum, Lifters::new(6, 0.010, 0.005));
            let clear: Vec<ParticleInit> =
                mono.into_iter().filter(|p| shell.lifter_contact(&p.position, p.radius, 0.0).is_none()).collect();
            let law = LinearSpringDashpot::table1_explicit();
            if name == "smooth" {
                Box::new(base().law(law).add_particles(clear).build()?)
            } else {
                Box::new(
                    SimulationBuilder::new()
                        .geometry(shell)
                        .threads(a.threads)
                        .law(law)
                        .add_particles(clear)
                        .build()?,
                )
            }
        }
        "poured-mono" | "poured-bi" => {
            let n = atoms.len();
            let b = base().law(LinearSpringDashpot::table1_explicit()).fill(Fill::poured(n)).seed(1);
            let b = if name == "poured-mono" {
                b.species(Species::new("3 mm", 2500.0, SizeDistribution::monodisperse(3e-3)))
            } else {
                b.species(Species::new("2.4 mm", 2500.0, SizeDistribution::monodisperse(2.4e-3)).volume_fraction(0.5))
                    .species(
                        Species::new("3.6 mm", 2500.0, SizeDistribution::monodisperse(3.6e-3)).volume_fraction(0.5),
                    )
            };
            let mut sim = b.build()?;
            sim.run_for(a.poured_warm)?;
            Box::new(sim)
        }
        other => return Err(format!("unknown variant {other}").into()),
    };
    sim.run_steps(a.warm)?;
    Ok(sim)
}

/// The plain twin of `variant` (the Hertz law for its options, the smooth drum for the
/// lifters), built from `p`, the variant's current state (velocities and spins included,
/// contact history not), at the variant's `dt`; `None` for a variant whose option is not a
/// law or a wall (the poured beds, Hertz against the linear law).
fn twin_on(variant: &str, a: &Args, p: &Particles, dt: f64) -> Option<Built> {
    let inits: Vec<ParticleInit> = (0..p.len())
        .map(|i| {
            let r = p.radii()[i];
            let mut init = ParticleInit::at_rest(p.positions()[i], r);
            init.velocity = p.velocities()[i];
            init.angular_velocity = p.angular_velocities()[i];
            init.with_density(p.masses()[i] / (4.0 / 3.0 * std::f64::consts::PI * r * r * r))
        })
        .collect();
    let glass = glass();
    let base = || SimulationBuilder::new().geometry(Drum::<Periodic>::table1()).threads(a.threads).dt(dt);
    let built = || -> Built {
        Ok(match variant {
            "hertz-cdt" | "hertz-epsd2" | "hertz-table2" => {
                let hertz = HertzMindlin::mixed(&glass, &glass)?.with_tangential(TangentialUpdate::Explicit);
                Box::new(base().law(hertz).add_particles(inits).build()?)
            }
            "lifters" => Box::new(base().law(LinearSpringDashpot::table1_explicit()).add_particles(inits).build()?),
            other => return Err(format!("no same-state twin for {other}").into()),
        })
    };
    matches!(variant, "hertz-cdt" | "hertz-epsd2" | "hertz-table2" | "lifters").then(built)
}

/// Touching pairs per particle in `p` (a cell grid; pairs across the periodic ends are left
/// out, a small and equal share in every variant): what the force pass works through.
fn contacts_per_particle(p: &Particles) -> f64 {
    let (x, r) = (p.positions(), p.radii());
    let cell = 2.0 * r.iter().copied().fold(0.0, f64::max);
    if x.is_empty() || cell.is_nan() || cell <= 0.0 {
        return 0.0;
    }
    let key = |v: &drumdem::math::Vec3| [0, 1, 2].map(|a| (v[a] / cell).floor() as i64);
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> = std::collections::HashMap::new();
    for (i, v) in x.iter().enumerate() {
        grid.entry(key(v)).or_default().push(i);
    }
    let mut pairs = 0usize;
    for (i, v) in x.iter().enumerate() {
        let k = key(v);
        for d in 0..27 {
            let c = [k[0] + d % 3 - 1, k[1] + (d / 3) % 3 - 1, k[2] + d / 9 - 1];
            for &j in grid.get(&c).map(Vec::as_slice).unwrap_or(&[]) {
                if j > i && (x[i] - x[j]).norm() < r[i] + r[j] {
                    pairs += 1;
                }
            }
        }
    }
    pairs as f64 / x.len() as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) }
}

fn main() {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    // The variants asked for, with their twins.
    let asked = |v: &str| a.only.as_ref().is_none_or(|o| o.iter().any(|n| n == v));
    let names: Vec<&str> = VARIANTS
        .iter()
        .filter(|(v, _)| asked(v) || VARIANTS.iter().any(|(w, t)| *t == Some(*v) && asked(w)))
        .map(|(v, _)| *v)
        .collect();
    let atoms = match read_lammps_data(&a.state) {
        Ok(atoms) => atoms,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let mut sims = Vec::new();
    for &name in &names {
        match build(name, &a, &atoms) {
            Ok(s) => {
                println!("{name}: {} particles, {}", s.particles().len(), s.describe().lines().next().unwrap_or(""));
                sims.push(s);
            }
            Err(e) => {
                eprintln!("error: {name}: {e}");
                std::process::exit(1);
            }
        }
    }
    let mut rates = vec![Vec::new(); names.len()];
    // Per variant with a same-state twin: the twin's rate from the variant's state, per round.
    let mut same = vec![Vec::new(); names.len()];
    let mut contacts = vec![Vec::new(); names.len()];
    let before: Vec<_> = sims.iter().map(|s| s.stage_times()).collect();
    let timed = |sim: &mut dyn AnySimulation, name: &str| -> f64 {
        let n = sim.particles().len() as f64;
        let t = Instant::now();
        if let Err(e) = sim.run_steps(a.steps) {
            eprintln!("error: {name}: {e}");
            std::process::exit(1);
        }
        n * a.steps as f64 / t.elapsed().as_secs_f64()
    };
    for round in 0..a.rounds {
        for (k, sim) in sims.iter_mut().enumerate() {
            // The same-state twin first, from the state the variant is about to run from.
            match twin_on(names[k], &a, sim.particles(), sim.dt()) {
                Some(Ok(mut twin)) => {
                    if let Err(e) = twin.run_steps(a.warm.min(200)) {
                        eprintln!("error: twin of {}: {e}", names[k]);
                        std::process::exit(1);
                    }
                    same[k].push(timed(twin.as_mut(), names[k]));
                }
                Some(Err(e)) => {
                    eprintln!("error: twin of {}: {e}", names[k]);
                    std::process::exit(1);
                }
                None => {}
            }
            rates[k].push(timed(sim.as_mut(), names[k]));
            contacts[k].push(contacts_per_particle(sim.particles()));
        }
        let line: Vec<String> = names.iter().zip(&rates).map(|(n, r)| format!("{n} {:.3e}", r[round])).collect();
        println!("round {}: {}", round + 1, line.join(", "));
    }
    println!(
        "\n| variant | particle-steps/s (median) | contacts per particle (mean of rounds) | rebuild share | twin | \
         variant / twin, per round | median | variant / twin from the variant's state, per round | median |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (k, name) in names.iter().enumerate() {
        let twin = VARIANTS.iter().find(|(v, _)| v == name).and_then(|(_, t)| *t);
        let med = median(rates[k].clone());
        let z = contacts[k].iter().sum::<f64>() / contacts[k].len() as f64;
        // The share of the timed steps' wall time spent rebuilding the neighbour list.
        let (t0, t1) = (before[k], sims[k].stage_times());
        let share = (t1.rebuild - t0.rebuild) / (t1.total() - t0.total());
        let shown = |v: &[f64]| v.iter().map(|r| format!("{r:.3}")).collect::<Vec<_>>().join(", ");
        let same_state = if same[k].is_empty() {
            " | ".to_string()
        } else {
            let ratios: Vec<f64> = rates[k].iter().zip(&same[k]).map(|(x, y)| x / y).collect();
            format!("{} | **{:.3}**", shown(&ratios), median(ratios.clone()))
        };
        match twin.and_then(|t| names.iter().position(|n| *n == t)) {
            Some(j) => {
                let ratios: Vec<f64> = rates[k].iter().zip(&rates[j]).map(|(x, y)| x / y).collect();
                println!(
                    "| {name} | {med:.3e} | {z:.3} | {:.1} % | {} | {} | **{:.3}** | {same_state} |",
                    100.0 * share,
                    names[j],
                    shown(&ratios),
                    median(ratios.clone())
                );
            }
            None => println!("| {name} | {med:.3e} | {z:.3} | {:.1} % | | | | | |", 100.0 * share),
        }
    }
}
