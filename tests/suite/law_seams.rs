//! The extension seams of `ContactLaw`: what a law sees (radii, masses, spins, ids, the
//! wall) and the torque it may return, checked through the engine's batched kernels and
//! through single-contact evaluation.

use drumdem::contact::{CollisionScale, evaluate_pair};
use drumdem::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Calls seen by `Inspecting`: pairs, shell, end plates.
static SEEN: [AtomicUsize; 3] = [AtomicUsize::new(0), AtomicUsize::new(0), AtomicUsize::new(0)];

/// The Table 1 law, asserting on every call that the engine handed it consistent facts.
#[derive(Debug, Clone, Copy)]
struct Inspecting<const IDS: bool> {
    law: LinearSpringDashpot,
    radii: [f64; 2],
    density: f64,
}

impl<const IDS: bool> Inspecting<IDS> {
    fn check(&self, k: &Kinematics) {
        let ok_radius = |r: f64| self.radii.contains(&r);
        assert!(ok_radius(k.radii[0]), "radius of i {}", k.radii[0]);
        let mass = |r: f64| self.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        assert!((k.masses[0] / mass(k.radii[0]) - 1.0).abs() < 1e-12, "mass of i");
        let which = match k.wall {
            None => 0,
            Some(Drum::<Capped>::SHELL) => 1,
            Some(_) => 2,
        };
        SEEN[which].fetch_add(1, Ordering::Relaxed);
        match k.wall {
            None => {
                assert!(ok_radius(k.radii[1]), "radius of j {}", k.radii[1]);
                assert!((k.masses[1] / mass(k.radii[1]) - 1.0).abs() < 1e-12, "mass of j");
                let m_eff = k.masses[0] * k.masses[1] / (k.masses[0] + k.masses[1]);
                assert_eq!(k.effective_mass, m_eff);
                if IDS {
                    assert!(k.ids[0] < 2 && k.ids[1] < 2 && k.ids[0] != k.ids[1], "pair ids {:?}", k.ids);
                } else {
                    assert_eq!(k.ids, [Kinematics::NO_ID; 2]);
                }
            }
            Some(_) => {
                assert_eq!(k.radii[1], f64::INFINITY);
                assert_eq!(k.masses[1], f64::INFINITY);
                assert_eq!(k.effective_radius(), k.radii[0]);
                assert_eq!(k.ids[1], Kinematics::NO_ID);
                assert_eq!(k.ids[0] < 2, IDS, "wall contact id {:?}", k.ids);
            }
        }
    }
}

impl<const IDS: bool> ContactLaw for Inspecting<IDS> {
    type History = Vec3;
    const NEEDS_IDS: bool = IDS;
    fn force(&self, k: &Kinematics, h: &mut Vec3, dt: f64) -> Vec3 {
        self.check(k);
        self.law.force(k, h, dt)
    }
    fn normal_force(&self, k: &Kinematics) -> f64 {
        self.check(k);
        assert!(
            matches!(k.wall, Some(Drum::<Capped>::PLATE_LOW | Drum::<Capped>::PLATE_HIGH)),
            "frictionless wall {:?}",
            k.wall
        );
        self.law.normal_force(k)
    }
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        self.law.collision_time(c)
    }
    fn validate(&self) -> drumdem::Result<()> {
        self.law.validate()
    }
}

/// Two spheres of different size falling onto the shell of a capped drum, touching each
/// other, the shell and an end plate.
fn run<const IDS: bool>() {
    let (ra, rb) = (1.0e-3, 2.0e-3);
    let law = Inspecting::<IDS> { law: LinearSpringDashpot::table1(), radii: [ra, rb], density: 2500.0 };
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.01, 0.02, rpm(10.0)))
        .law(law)
        .dt(5e-6)
        .add_particle(ParticleInit::at_rest(vec3(0.0, -0.0085, 0.0012), ra))
        .add_particle(ParticleInit::at_rest(vec3(0.0, -0.0055, 0.0012), rb).with_velocity(vec3(0.0, -0.2, 0.0)))
        .threads(1)
        .build()
        .unwrap();
    let mut touched = false;
    for _ in 0..3000 {
        sim.step().unwrap();
        touched |= !sim.contacts().is_empty();
    }
    assert!(touched, "the two spheres must collide");
}

#[test]
fn a_law_sees_radii_masses_and_walls_and_ids_only_when_it_asks() {
    run::<true>();
    run::<false>();
    let seen: Vec<usize> = SEEN.iter().map(|c| c.load(Ordering::Relaxed)).collect();
    assert!(seen.iter().all(|&n| n > 0), "pair, shell and plate calls: {seen:?}");
}

/// A law with a torque of its own: a constant couple against the relative spin, on top of
/// the Table 1 force.
#[derive(Debug, Clone, Copy)]
struct Couple(f64);

impl ContactLaw for Couple {
    type History = Vec3;
    const HAS_TORQUE: bool = true;
    fn force(&self, k: &Kinematics, h: &mut Vec3, dt: f64) -> Vec3 {
        LinearSpringDashpot::table1().force(k, h, dt)
    }
    fn force_and_torque(&self, k: &Kinematics, h: &mut Vec3, dt: f64) -> (Vec3, Vec3) {
        let w = k.angular_velocities[0] - k.angular_velocities[1];
        let t = if w.norm() > 0.0 { -w.normalize() * self.0 } else { Vec3::zeros() };
        (self.force(k, h, dt), t)
    }
    fn normal_force(&self, k: &Kinematics) -> f64 {
        LinearSpringDashpot::table1().normal_force(k)
    }
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        LinearSpringDashpot::table1().collision_time(c)
    }
    fn validate(&self) -> drumdem::Result<()> {
        Ok(())
    }
}

#[test]
fn a_law_torque_acts_on_both_bodies_oppositely() {
    let body = |x: f64, w: f64| Body::new(vec3(x, 0.0, 0.0), Vec3::zeros(), vec3(0.0, 0.0, w), 1.5e-3, 3.5e-5);
    let (a, b) = (body(0.0, 5.0), body(2.9e-3, -1.0));
    let plain = evaluate_pair(&LinearSpringDashpot::table1(), &a, &b, &mut Vec3::zeros(), 1e-5);
    let with = evaluate_pair(&Couple(1e-6), &a, &b, &mut Vec3::zeros(), 1e-5);
    assert_eq!(with.force_i, plain.force_i);
    assert!((with.torque_i - plain.torque_i - vec3(0.0, 0.0, -1e-6)).norm() < 1e-18);
    assert!((with.torque_j - plain.torque_j - vec3(0.0, 0.0, 1e-6)).norm() < 1e-18);
}

#[test]
fn a_law_torque_conserves_angular_momentum_in_the_engine() {
    // Two pressed, counter-spinning spheres in free space: the couple slows the relative
    // spin, and the total angular momentum (orbital + spin) stays what it was.
    let mut sim = SimulationBuilder::new()
        .law(Couple(2e-7))
        .gravity(Vec3::zeros())
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0), 1.5e-3).with_angular_velocity(vec3(0.0, 0.0, 20.0)))
        .add_particle(
            ParticleInit::at_rest(vec3(2.99e-3, 0.0, 0.0), 1.5e-3).with_angular_velocity(vec3(0.0, 0.0, -20.0)),
        )
        .threads(1)
        .build()
        .unwrap();
    let origin = vec3(1.5e-3, 0.0, 0.0);
    let l0 = sim.particles().angular_momentum(&origin);
    let spin0 = (sim.particles().angular_velocities()[0] - sim.particles().angular_velocities()[1]).norm();
    sim.step().unwrap();
    let mut turns = 1;
    while sim.contacts().len() == 1 && turns < 200 {
        sim.step().unwrap();
        turns += 1;
    }
    assert!(turns > 10, "the spheres stayed in contact for {turns} steps");
    let l1 = sim.particles().angular_momentum(&origin);
    let spin1 = (sim.particles().angular_velocities()[0] - sim.particles().angular_velocities()[1]).norm();
    assert!((l1 - l0).norm() <= 1e-12 * (l0.norm() + 1e-12), "angular momentum {l0} -> {l1}");
    assert!(spin1 < spin0, "relative spin {spin0} -> {spin1}");
}
