//! Embedding drumdem from another crate: a contact law defined outside the library
//! (frictionless Hooke with a linear dashpot, no history), plugged in through the public
//! [`ContactLaw`] trait, with the loop driven step by step and an observer of our own.
//!
//! ```text
//! cargo run --release --example custom_law
//! ```

use drumdem::prelude::*;

/// Frictionless Hooke: F = max(0, k δ − c v_n) n with a fixed damping coefficient c (N s/m).
#[derive(Debug, Clone, Copy)]
struct FrictionlessHooke {
    /// Stiffness, N/m.
    k: f64,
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
        (self.k * kin.overlap - self.c * kin.velocity.dot(&kin.normal)).max(0.0)
    }

    fn collision_time(&self, m_eff: f64) -> f64 {
        std::f64::consts::PI / (self.k / m_eff).sqrt()
    }

    fn validate(&self) -> drumdem::Result<()> {
        if self.k > 0.0 && self.c >= 0.0 && self.k.is_finite() && self.c.is_finite() {
            Ok(())
        } else {
            Err(drumdem::Error::OutOfRange { name: "FrictionlessHooke", value: self.k, range: "k > 0, c >= 0" })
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
    let law = FrictionlessHooke { k: 1000.0, c: 2e-3 };
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.03, rpm(10.0)))
        .law(law)
        .fill(Fill::lattice(300))
        .seed(3)
        .threads(1)
        .build()?;
    let id = sim.attach(5_000, Heights::default());
    // Drive the loop ourselves: a frictionless bed is not lifted by the turning shell.
    while sim.time() < 0.5 {
        sim.run_steps(1_000)?;
    }
    let heights = sim.observer::<Heights>(id).expect("our observer");
    for (t, y) in &heights.0 {
        println!("t = {t:.3} s   centre of mass height y = {y:.5} m");
    }
    println!(
        "frictionless bed after {:.2} s: bed angle {:.1} deg (a frictional bed would be lifted by ~25 deg)",
        sim.time(),
        bed_angle_degrees(sim.particles())
    );
    Ok(())
}
