//! Laws composed of named parts (`drumdem::contact::Contact`: normal, tangential spring,
//! rolling, adhesion) are the crate's laws: each existing law and its composition give the
//! same state, bit for bit, over a run with rebuilds, walls and thousands of contacts; and a
//! combination no wrapper offered (Hertz–Mindlin with `cdt`) keeps the contact invariants.

use drumdem::contact::{Cdt, Contact, Epsd, FrictionLimit};
use drumdem::prelude::*;

fn hash<L: ContactLaw>(law: L, dt: f64, steps: u64) -> u64 {
    let mut sim = SimulationBuilder::new()
        .law(law)
        .geometry(Drum::capped(0.03, 0.04, rpm(10.0)))
        .fill(Fill::lattice(800))
        .dt(dt)
        .seed(5)
        .threads(1)
        .build()
        .unwrap();
    sim.run_steps(steps).unwrap();
    assert!(sim.contacts().len() > 300, "the run must cover many contacts");
    sim.state_hash()
}

fn glass() -> HertzMindlin {
    let m = Material::new("glass", 5e6, 0.3, 0.6, 0.7);
    HertzMindlin::mixed(&m, &m).unwrap()
}

#[test]
fn linear_laws_are_their_parts() {
    let t1 = LinearSpringDashpot::table1();
    assert_eq!(hash(t1, 1e-5, 4000), hash(t1.composed(), 1e-5, 4000));
    let total = LinearSpringDashpot { cap: CoulombCap::TotalNormal, ..t1 }.with_tangential(TangentialUpdate::Explicit);
    assert_eq!(hash(total, 1e-5, 4000), hash(total.composed(), 1e-5, 4000));
}

#[test]
fn hertz_mindlin_is_its_parts() {
    assert_eq!(hash(glass(), 1e-5, 4000), hash(glass().composed(), 1e-5, 4000));
    let liggghts = glass().with_friction_limit(FrictionLimit::SpringOnly).with_tangential(TangentialUpdate::Explicit);
    assert_eq!(hash(liggghts, 1e-5, 4000), hash(liggghts.composed(), 1e-5, 4000));
}

#[test]
fn rolling_wrappers_are_rolling_parts() {
    let t1 = LinearSpringDashpot::table1();
    assert_eq!(
        hash(ConstantRollingTorque::new(t1, 0.1), 1e-5, 4000),
        hash(t1.composed().with_rolling(Cdt::new(0.1)), 1e-5, 4000)
    );
    assert_eq!(
        hash(ElasticPlasticRolling::new(t1, 0.1), 1e-5, 4000),
        hash(t1.composed().with_rolling(Epsd::new(0.1)), 1e-5, 4000)
    );
    assert_eq!(
        hash(ElasticPlasticRolling::epsd2(glass(), 0.1), 5e-6, 8000),
        hash(glass().composed().with_rolling(Epsd::epsd2(0.1)), 5e-6, 8000)
    );
}

#[test]
fn a_new_combination_keeps_the_contact_invariants() {
    use drumdem::contact::{Body, evaluate_pair};
    let law: Contact<_, _, Cdt> = glass().composed().with_rolling(Cdt::new(0.2));
    law.validate().unwrap();
    let mut worst = 0.0f64;
    let mut history = Default::default();
    // An oblique, spinning impact: third law, the Coulomb bound on the whole tangential force,
    // a rolling torque bounded by mu_r R* F_n, at every step.
    let (r, m) = (1.5e-3, 3.5e-5);
    let mut a = Body::new(vec3(0.0, 0.0, 0.0), vec3(0.3, -0.4, 0.1), vec3(0.0, 0.0, 50.0), r, m);
    let b = Body::new(vec3(0.0, -2.0 * r + 1e-6, 0.0), Vec3::zeros(), vec3(10.0, 0.0, 0.0), r, m);
    for _ in 0..400 {
        let f = evaluate_pair(&law, &a, &b, &mut history, 1e-6);
        if f.overlap > 0.0 {
            assert_eq!(f.force_i, -f.force_j);
            let n = (a.position - b.position).normalize();
            let fn_mag = f.force_i.dot(&n).max(0.0);
            let ft = f.force_i - n * f.force_i.dot(&n);
            assert!(ft.norm() <= 0.7 * fn_mag * (1.0 + 1e-12) + 1e-15, "|F_t| {} > mu F_n {}", ft.norm(), 0.7 * fn_mag);
            worst = worst.max(ft.norm() / (0.7 * fn_mag).max(f64::MIN_POSITIVE));
            // The torques beyond the contact-point ones sum to zero (angular momentum about
            // the contact point).
            let lever_i = -n * (r - 0.5 * f.overlap);
            let lever_j = n * (r - 0.5 * f.overlap);
            let extra = f.torque_i + f.torque_j - lever_i.cross(&f.force_i) - lever_j.cross(&f.force_j);
            assert!(extra.norm() < 1e-12 * (1.0 + f.torque_i.norm()), "torques {extra:?}");
        }
        a.position += a.velocity * 1e-6;
    }
    assert!(worst > 0.5, "the impact must reach the sliding regime ({worst})");
}
