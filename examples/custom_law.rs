//! Embedding drumdem from another crate: a contact law defined outside the library
//! (frictionless Hooke with a linear dashpot, no history, its stiffness scaled by the
//! contact's effective radius so that big and small spheres see the same strain), plugged
//! in through the public [`ContactLaw`] trait, with the loop driven step by step and an
//! observer of our own; the bed angle it ends with is compared with the same scene under
//! Table 1's frictional law.
//!
//! ```text
//! cargo run --release --example custom_law
//! ```

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use drumdem::prelude::*;

/// Frictionless Hooke: F = max(0, k δ − c v_n) n with k = k_r R*/R_ref, R* the contact's
/// effective radius (r_i r_j/(r_i + r_j); r_i against a wall), and a fixed damping
/// coefficient c (N s/m).
#[derive(Debug, Clone, Copy)]
struct FrictionlessHooke {
    /// Stiffness of a contact of effective radius `r_ref`, N/m.
    k: f64,
    /// Reference effective radius, m.
    r_ref: f64,
    /// Damping coefficient, N s/m.
    c: f64,
}

impl ContactLaw for FrictionlessHooke {
    // No tangential spring, so no per-contact history at all.
    type History = ();

    fn force(&self, kin: &Kinematics, _history: &mut (), _dt: f64) -> Vec3 {
        kin.normal * self.normal_force(kin)
    }

    fn normal_force(&self, kin: &Kinematics) -> f64 {
        let k = self.k * kin.effective_radius() / self.r_ref;
        (k * kin.overlap - self.c * kin.velocity.dot(&kin.normal)).max(0.0)
    }

    fn collision_time(&self, c: &CollisionScale) -> f64 {
        // The undamped half period, for the effective radius the time-step check asks about.
        let k = self.k * c.effective_radius / self.r_ref;
        std::f64::consts::PI / (k / c.effective_mass).sqrt()
    }

    fn validate(&self) -> drumdem::Result<()> {
        let finite = self.k.is_finite() && self.c.is_finite() && self.r_ref.is_finite();
        if self.k > 0.0 && self.c >= 0.0 && self.r_ref > 0.0 && finite {
            Ok(())
        } else {
            Err(drumdem::Error::OutOfRange {
                name: "FrictionlessHooke",
                value: self.k,
                range: "k > 0, c >= 0, r_ref > 0",
            })
        }
    }
}

/// Our own observer: records the height of the bed's centre of mass.
#[derive(Default)]
struct Heights(Vec<(f64, f64)>);

impl drumdem::Observer for Heights {
    fn observe(&mut self, frame: &Frame<'_>) {
        self.0.push((frame.time, frame.particles.center_of_mass().y));
    }
}

fn main() -> drumdem::Result<()> {
    // A fixed scene: any argument is a mistake, not something to ignore.
    if let Some(a) = std::env::args().nth(1) {
        if a == "-h" || a == "--help" {
            cli::help(
                "A contact law written outside the crate (frictionless Hooke), driven step by step with an observer.",
                "custom_law",
                &[],
            );
        }
        eprintln!("error: custom_law takes no arguments, got {a}");
        std::process::exit(2);
    }
    // 1000 N/m between two Table 1 spheres (R* = 0.75 mm), 2000 N/m against a wall.
    let law = FrictionlessHooke { k: 1000.0, r_ref: 0.75e-3, c: 2e-3 };
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.03, rpm(10.0)))
        .law(law)
        .fill(Fill::lattice(300))
        .seed(3)
        .threads(1)
        .build()?;
    let id = sim.attach(5_000, Heights::default())?;
    // Drive the loop ourselves: a frictionless bed is not lifted by the turning shell.
    while sim.time() < 0.5 {
        sim.run_steps(1_000)?;
    }
    let heights = sim.observer::<Heights>(id).expect("our observer");
    for (t, y) in &heights.0 {
        println!("t = {t:.3} s   centre of mass height y = {y:.5} m");
    }
    // The same scene under Table 1's frictional law, for comparison.
    let mut frictional = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.03, rpm(10.0)))
        .law(LinearSpringDashpot::table1())
        .fill(Fill::lattice(300))
        .seed(3)
        .threads(1)
        .build()?;
    frictional.run_for(sim.time())?;
    println!(
        "after {:.2} s: bed angle {:.1} deg frictionless, {:.1} deg under Table 1's frictional law (same drum and fill)",
        sim.time(),
        bed_angle_degrees(sim.particles()),
        bed_angle_degrees(frictional.particles())
    );
    Ok(())
}
