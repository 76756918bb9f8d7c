//! Whole-drum behaviour: a bed at rest settles and stays inside; a drum at 10 rpm lifts the
//! bed and a free-surface angle appears.

use drumdem::measure::bed_angle_degrees;
use drumdem::prelude::*;

/// Number of particles that fill 26 % of a drum of radius `r` and length `l` at a bulk solid
/// fraction of 0.51 (as the Table 1 scene does).
fn table1_count(r: f64, l: f64) -> usize {
    let vp = std::f64::consts::PI / 6.0 * 3e-3f64.powi(3);
    (0.26 * 0.51 * std::f64::consts::PI * r * r * l / vp) as usize
}

fn assert_inside<G: Geometry>(sim: &Simulation<LinearSpringDashpot, G>, r: f64, l: Option<f64>) {
    let p = sim.particles();
    for i in 0..p.len() {
        let x = p.positions()[i];
        let rho = (x.x * x.x + x.y * x.y).sqrt();
        assert!(rho + p.radii()[i] < r + 0.1 * p.radii()[i], "particle {} left through the shell", p.ids()[i]);
        if let Some(l) = l {
            assert!(x.z > -0.1 * p.radii()[i] && x.z < l + 0.1 * p.radii()[i], "particle {} left axially", p.ids()[i]);
        }
    }
}

/// Settled means: kinetic energy per particle below 1e-10 J, i.e. 1e-4 of m g d for a 3 mm
/// sphere (1.0e-6 J).
const SETTLED_KE_PER_PARTICLE: f64 = 1e-10;

#[test]
fn bed_at_rest_settles_and_stays_inside() {
    let (r, l) = (0.02, 0.03);
    let n = table1_count(r, l);
    let mut sim =
        SimulationBuilder::new().geometry(Drum::capped(r, l, 0.0)).fill(Fill::lattice(n)).seed(1).build().unwrap();
    let pe0: f64 = sim.particles().positions().iter().zip(sim.particles().masses()).map(|(x, m)| m * 9.81 * x.y).sum();
    sim.run_for(1.0).unwrap();
    let ke = sim.particles().kinetic_energy();
    let pe1: f64 = sim.particles().positions().iter().zip(sim.particles().masses()).map(|(x, m)| m * 9.81 * x.y).sum();
    println!(
        "{n} particles, KE after 1 s at rest: {ke:.3e} J ({:.3e} J/particle), PE drop {:.3e} J",
        ke / n as f64,
        pe0 - pe1
    );
    assert!(ke / (n as f64) < SETTLED_KE_PER_PARTICLE, "KE {ke} J has not settled");
    assert!(pe1 < pe0, "the bed must fall, not rise");
    assert_inside(&sim, r, Some(l));
    // A settled bed stays settled: no creep, and its kinetic energy stays at the settled
    // level (it may trade with the springs and gravity; the energy balance itself is
    // checked by hard_cases' deep_static_bed_does_not_creep_or_gain_energy).
    let y0: Vec<f64> = sim.particles().positions().iter().map(|x| x.y).collect();
    sim.run_for(0.5).unwrap();
    let ke2 = sim.particles().kinetic_energy();
    let creep = sim.particles().positions().iter().zip(&y0).map(|(x, y)| (x.y - y).abs()).fold(0.0, f64::max);
    println!("after another 0.5 s: KE {ke2:.3e} J, largest vertical creep {creep:.3e} m");
    assert!(ke2 <= ke * 1.5 + 1e-12, "energy grew in a static bed");
    assert!(creep < 1e-5, "static bed crept by {creep} m");
}

#[test]
fn rotating_drum_lifts_the_bed() {
    let (r, l) = (0.025, 0.03);
    let n = table1_count(r, l);
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(r, l, rpm(10.0)))
        .fill(Fill::lattice(n))
        .seed(2)
        .build()
        .unwrap();
    let start = sim.particles().center_of_mass();
    sim.run_for(0.5).unwrap();
    let mut angles = Vec::new();
    for _ in 0..10 {
        sim.run_for(0.25).unwrap();
        angles.push(bed_angle_degrees(sim.particles()));
    }
    let late = &angles[4..];
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    let c = sim.particles().center_of_mass();
    println!(
        "{n} particles, 10 rpm: centre of mass moved from ({:.4}, {:.4}) to ({:.4}, {:.4}) m",
        start.x, start.y, c.x, c.y
    );
    println!("bed angle every 0.25 s: {angles:.1?} deg; mean over the last 1.5 s {mean:.1} deg");
    // Counter-clockwise rotation drags the bed towards +x.
    assert!(c.x > 2e-3, "centre of mass did not shift with the rotation");
    assert!(mean > 15.0 && mean < 45.0, "bed angle {mean} deg");
    assert_inside(&sim, r, None);
}
