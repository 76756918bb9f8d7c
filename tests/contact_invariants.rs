//! Property tests of one contact's invariants, on random pair states:
//! Newton's third law, conservation of angular momentum about any point, no attraction,
//! the Coulomb bound |F_t| ≤ μ k_n δ_n (every law and option: its own cap, issue 36), zero
//! force when apart, objectivity under rotation and
//! translation, and the stored tangential spring lying in the tangent plane.

use drumdem::checkpoint::HistoryData;
use drumdem::contact::{
    Cdt, ConstantRollingTorque, ContactLaw, ElasticPlasticRolling, Epsd, FrictionLimit, HertzMindlin, Material,
    PairTable, evaluate_pair, evaluate_wall,
};
use drumdem::geometry::{WallContact, WallId};
use drumdem::prelude::*;
use nalgebra::{Rotation3, Unit};
use proptest::prelude::*;

fn v3(r: f64) -> impl Strategy<Value = Vec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| vec3(x, y, z))
}

/// Table 1's law with the drawn damping ratios, friction and tangential update.
fn drawn_law(eta_n: f64, eta_t: f64, mu: f64, explicit: bool) -> LinearSpringDashpot {
    let tangential = if explicit { TangentialUpdate::Explicit } else { TangentialUpdate::Midpoint };
    LinearSpringDashpot { eta_n, eta_t, mu, ..LinearSpringDashpot::table1() }.with_tangential(tangential)
}

/// Kinetic energy before and after 2 000 steps of `sim`.
fn energy_over_2000_steps<G: Geometry>(sim: &mut Simulation<LinearSpringDashpot, G>) -> (f64, f64) {
    let e0 = sim.particles().kinetic_energy();
    sim.run_steps(2000).unwrap();
    (e0, sim.particles().kinetic_energy())
}

/// Two touching (or nearly touching) spheres with random kinematics and history.
fn pair_state() -> impl Strategy<Value = (Body, Body, Vec3)> {
    (
        1.4e-3..1.6e-3f64,
        1.4e-3..1.6e-3f64,
        v3(1.0).prop_filter("direction", |d| d.norm() > 1e-3),
        -0.2e-3..0.1e-3f64,
        v3(0.5),
        v3(0.5),
        v3(300.0),
        v3(300.0),
        v3(2e-4),
        1.0e-5..6.0e-5f64,
        1.0e-5..6.0e-5f64,
    )
        .prop_map(|(ri, rj, dir, gap, vi, vj, wi, wj, hist, mi, mj)| {
            let n = dir.normalize();
            let xj = vec3(0.01, -0.02, 0.03);
            let xi = xj + n * (ri + rj + gap);
            (Body::new(xi, vi, wi, ri, mi), Body::new(xj, vj, wj, rj, mj), hist)
        })
}

fn law() -> LinearSpringDashpot {
    LinearSpringDashpot::table1()
}

/// What a law's Coulomb cap bounds, and by how much.
#[derive(Debug, Clone, Copy)]
enum Cap {
    /// The whole tangential force by μ k_n δ_n (the paper's cap).
    Elastic { mu: f64, kn: f64 },
    /// The whole tangential force by μ F_n.
    Total { mu: f64 },
    /// LIGGGHTS' spring-only test: the stored spring's force k_t |δ_t| by μ F_n, plus the
    /// half step k_t |v_t| dt/2 the midpoint update stores ahead (the dashpot is unlimited).
    SpringOnly { mu: f64 },
}

/// One pair contact of `law`, under `cap`: |F_t| (or the spring's force) within the cap.
fn obeys_cap<L: ContactLaw<History = Vec3>>(law: &L, cap: Cap, a: &Body, b: &Body, h: Vec3) -> Result<(), String> {
    obeys_cap_with(law, cap, a, b, h, |h| *h)
}

/// [`obeys_cap`] for a law whose history holds the spring beside other parts' (a composed
/// law, `Contact`): `h` is its initial history, `spring` reads the spring out of it.
fn obeys_cap_with<L: ContactLaw>(
    law: &L,
    cap: Cap,
    a: &Body,
    b: &Body,
    h: L::History,
    spring: impl Fn(&L::History) -> Vec3,
) -> Result<(), String> {
    let mut hist = h;
    let dt = 1e-5;
    let f = evaluate_pair(law, a, b, &mut hist, dt);
    if f.overlap <= 0.0 {
        return Ok(());
    }
    let n = (a.position - b.position).normalize();
    let f_n = f.force_i.dot(&n);
    let ft = (f.force_i - n * f_n).norm();
    // The cap to 1e-12, and the round-off of taking the normal part off the force (a few ε
    // of |F|: with μ = 0 the cap is 0 and the law's tangential force exactly 0, but
    // F − n (F · n) is not).
    let tol = |limit: f64| limit * (1.0 + 1e-12) + 8.0 * f64::EPSILON * f.force_i.norm();
    let (what, value, limit) = match cap {
        Cap::Elastic { mu, kn } => ("|Ft|", ft, mu * kn * f.overlap),
        Cap::Total { mu } => ("|Ft|", ft, mu * f_n.max(0.0)),
        Cap::SpringOnly { mu } => {
            let (ai, aj) = (a.radius - 0.5 * f.overlap, b.radius - 0.5 * f.overlap);
            let v = (a.velocity - b.velocity) - (a.angular_velocity * ai + b.angular_velocity * aj).cross(&n);
            let vt = v - n * v.dot(&n);
            let m = a.mass * b.mass / (a.mass + b.mass);
            let k = drumdem::contact::Kinematics::new(n, f.overlap, v, m).with_radii(a.radius, b.radius);
            let kt = law.tangential_stiffness(&k).unwrap();
            ("k_t |spring|", kt * spring(&hist).norm(), mu * f_n.max(0.0) + kt * vt.norm() * 0.5 * dt)
        }
    };
    if value <= tol(limit) { Ok(()) } else { Err(format!("{cap:?}: {what} = {value:e} > {limit:e}")) }
}

/// Every law of the crate with every option that changes its Coulomb cap or spring update,
/// each with its cap, checked on one contact.
fn every_law_obeys_its_cap(a: &Body, b: &Body, h: Vec3, mu: f64) -> Result<(), String> {
    let glass = Material::new("glass", 5e6, 0.45, 0.8, mu);
    let hertz = HertzMindlin::mixed(&glass, &glass).unwrap();
    for update in [TangentialUpdate::Midpoint, TangentialUpdate::Explicit] {
        for cap in [CoulombCap::Elastic, CoulombCap::TotalNormal] {
            let l = LinearSpringDashpot { mu, cap, ..LinearSpringDashpot::table1() }.with_tangential(update);
            let c = match cap {
                CoulombCap::Elastic => Cap::Elastic { mu, kn: l.kn },
                _ => Cap::Total { mu },
            };
            obeys_cap(&l, c, a, b, h)?;
            obeys_cap(&PairTable::new(1, l), c, a, b, h)?;
            obeys_cap(&ConstantRollingTorque::new(l, 0.1), c, a, b, h)?;
            // The same law as parts, alone and with each rolling part.
            obeys_cap_with(&l.composed(), c, a, b, (h, (), ()), |h| h.0)?;
            obeys_cap_with(&l.composed().with_rolling(Cdt::new(0.1)), c, a, b, (h, (), ()), |h| h.0)?;
            obeys_cap_with(&l.composed().with_rolling(Epsd::new(0.1)), c, a, b, (h, Vec3::zeros(), ()), |h| h.0)?;
        }
        let total = hertz.with_tangential(update);
        obeys_cap(&total, Cap::Total { mu }, a, b, h)?;
        obeys_cap(&PairTable::new(1, total), Cap::Total { mu }, a, b, h)?;
        obeys_cap(&ConstantRollingTorque::new(total, 0.1), Cap::Total { mu }, a, b, h)?;
        obeys_cap_with(&total.composed().with_rolling(Cdt::new(0.1)), Cap::Total { mu }, a, b, (h, (), ()), |h| h.0)?;
        let epsd2 = total.composed().with_rolling(Epsd::epsd2(0.1));
        obeys_cap_with(&epsd2, Cap::Total { mu }, a, b, (h, Vec3::zeros(), ()), |h| h.0)?;
        let spring_only = total.with_friction_limit(FrictionLimit::SpringOnly);
        obeys_cap(&spring_only, Cap::SpringOnly { mu }, a, b, h)?;
        obeys_cap_with(&spring_only.composed(), Cap::SpringOnly { mu }, a, b, (h, (), ()), |h| h.0)?;
    }
    // ElasticPlasticRolling keeps a history of its own beside the law's.
    for cap in [CoulombCap::Elastic, CoulombCap::TotalNormal] {
        let l = LinearSpringDashpot { mu, cap, ..LinearSpringDashpot::table1() };
        let r = ElasticPlasticRolling::new(l, 0.1);
        let mut hist = (h, Vec3::zeros());
        let f = evaluate_pair(&r, a, b, &mut hist, 1e-5);
        let n = (a.position - b.position).normalize();
        let f_n = f.force_i.dot(&n);
        let ft = (f.force_i - n * f_n).norm();
        let limit = match cap {
            CoulombCap::Elastic => mu * l.kn * f.overlap.max(0.0),
            _ => mu * f_n.max(0.0),
        };
        if f.overlap > 0.0 && ft > limit * (1.0 + 1e-12) + 8.0 * f64::EPSILON * f.force_i.norm() {
            return Err(format!("epsd around {cap:?}: |Ft| = {ft:e} > {limit:e}"));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Newton's third law, from both sides: the same contact evaluated from j (the bodies
    /// swapped, the history reversed) gives the opposite force, the two torques exchanged and
    /// the reversed history. (`evaluate_pair`'s `force_j` is −`force_i` by construction; this
    /// checks the law.)
    #[test]
    fn newton_third_law((a, b, h) in pair_state()) {
        let (mut hi, mut hj) = (h, h.reversed());
        let f = evaluate_pair(&law(), &a, &b, &mut hi, 1e-5);
        let g = evaluate_pair(&law(), &b, &a, &mut hj, 1e-5);
        let tol = |x: f64| 1e-12 * x + 1e-30;
        prop_assert!((f.force_i + g.force_i).norm() <= tol(f.force_i.norm()), "{:?} against {:?}", f.force_i, g.force_i);
        let torques = f.torque_i.norm() + f.torque_j.norm();
        prop_assert!((g.torque_i - f.torque_j).norm() <= tol(torques), "{:?} against {:?}", g.torque_i, f.torque_j);
        prop_assert!((g.torque_j - f.torque_i).norm() <= tol(torques), "{:?} against {:?}", g.torque_j, f.torque_i);
        prop_assert!((hi + hj).norm() <= tol(hi.norm()), "histories {:?} and {:?}", hi, hj);
    }

    #[test]
    fn angular_momentum_about_any_point_is_conserved((a, b, h) in pair_state(), o in v3(0.1)) {
        let mut hist = h;
        let f = evaluate_pair(&law(), &a, &b, &mut hist, 1e-5);
        let dl = (a.position - o).cross(&f.force_i) + (b.position - o).cross(&f.force_j) + f.torque_i + f.torque_j;
        let scale = f.force_i.norm() * (a.position - o).norm().max(1e-3) + 1e-30;
        prop_assert!(dl.norm() <= 1e-12 * scale, "dL/dt = {:?} scale {}", dl, scale);
    }

    #[test]
    fn no_attraction((a, b, h) in pair_state()) {
        let mut hist = h;
        let f = evaluate_pair(&law(), &a, &b, &mut hist, 1e-5);
        let n = (a.position - b.position).normalize();
        prop_assert!(f.force_i.dot(&n) >= -1e-12 * f.force_i.norm(), "F.n = {:e}", f.force_i.dot(&n));
    }

    #[test]
    fn tangential_force_obeys_coulomb_limit((a, b, h) in pair_state()) {
        let l = law();
        let mut hist = h;
        let f = evaluate_pair(&l, &a, &b, &mut hist, 1e-5);
        let n = (a.position - b.position).normalize();
        let ft = f.force_i - n * f.force_i.dot(&n);
        let limit = l.mu * l.kn * f.overlap.max(0.0);
        prop_assert!(
            ft.norm() <= limit * (1.0 + 1e-12) + 8.0 * f64::EPSILON * f.force_i.norm(),
            "|Ft| = {} > {}",
            ft.norm(),
            limit
        );
    }

    /// Issue 36: the Coulomb cap of every law and option bounds what it says it bounds,
    /// the whole tangential force (spring plus dashpot) for all but LIGGGHTS' spring-only
    /// test, on random pair states and springs from zero (a fresh contact, where the dashpot
    /// alone may exceed the cap) to far past the cap.
    #[test]
    fn every_law_and_option_obeys_its_coulomb_cap(
        (a, b, h) in pair_state(),
        mu in 0.0..1.5f64,
        scale in prop_oneof![Just(0.0), (-5.0..2.0f64).prop_map(|e| 10f64.powf(e))],
    ) {
        let r = every_law_obeys_its_cap(&a, &b, h * scale, mu);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    #[test]
    fn zero_force_and_fresh_history_when_apart((a, b, h) in pair_state()) {
        let mut hist = h;
        let f = evaluate_pair(&law(), &a, &b, &mut hist, 1e-5);
        if f.overlap <= 0.0 {
            prop_assert_eq!(f.force_i, Vec3::zeros());
            prop_assert_eq!(f.torque_i, Vec3::zeros());
            prop_assert_eq!(f.torque_j, Vec3::zeros());
            prop_assert_eq!(hist, Vec3::zeros());
        }
    }

    #[test]
    fn spring_lies_in_tangent_plane((a, b, h) in pair_state()) {
        let mut hist = h;
        let f = evaluate_pair(&law(), &a, &b, &mut hist, 1e-5);
        let n = (a.position - b.position).normalize();
        prop_assert!(hist.dot(&n).abs() <= 1e-12 * hist.norm() + 1e-30, "f={:?}", f);
    }

    #[test]
    fn objective_under_rotation_and_translation(
        (a, b, h) in pair_state(),
        axis in v3(1.0).prop_filter("axis", |v| v.norm() > 1e-3),
        angle in -3.1..3.1f64,
        shift in v3(1.0),
    ) {
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        let tr = |q: &Body| {
            Body::new(rot * q.position + shift, rot * q.velocity, rot * q.angular_velocity, q.radius, q.mass)
                .with_species(q.species)
        };
        let (mut h1, mut h2) = (h, rot * h);
        let f1 = evaluate_pair(&law(), &a, &b, &mut h1, 1e-5);
        let f2 = evaluate_pair(&law(), &tr(&a), &tr(&b), &mut h2, 1e-5);
        // Rounding of positions at the shifted scale changes the overlap by ~1e-16 |x|, i.e.
        // the force by k_n times that: allow it on top of a relative tolerance.
        let position_rounding = 1e-15 * (shift.norm() + a.position.norm());
        let tol = 1e-9 * f1.force_i.norm() + law().kn * position_rounding + 1e-18;
        prop_assert!((rot * f1.force_i - f2.force_i).norm() <= tol);
        // Torques are compared against the scale |F| r: a pure normal force has zero torque
        // up to rounding of n x F.
        let ttol = tol * a.radius.max(b.radius);
        prop_assert!((rot * f1.torque_i - f2.torque_i).norm() <= ttol);
        prop_assert!((rot * f1.torque_j - f2.torque_j).norm() <= ttol);
        prop_assert!((rot * h1 - h2).norm() <= 1e-9 * h1.norm() + tol / law().kt);
    }

    #[test]
    fn dissipative_contact_never_creates_energy_in_a_collision(
        dir in v3(1.0).prop_filter("direction", |d| d.norm() > 1e-3),
        offset in -0.9..0.9f64,
        speed in 0.05..1.0f64,
        wi in v3(200.0),
        wj in v3(200.0),
        ri in 1.4e-3..1.6e-3f64,
        rj in 1.4e-3..1.6e-3f64,
        eta_n in 0.0..0.95f64,
        eta_t in 0.0..0.95f64,
        mu in 0.0..1.5f64,
        explicit in any::<bool>(),
    ) {
        // A full oblique collision with spin, integrated with the engine (no gravity), for any
        // damping, friction and either tangential update: total kinetic energy after the
        // contact is never above its value before. The spheres
        // start 20 µm apart along n and approach along n at `speed` while sliding past each
        // other along t at `offset` × 2 speed (up to 63° off the line of centres).
        let n = dir.normalize();
        let side = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        let t = n.cross(&side).normalize();
        let gap = 2e-5;
        let xi = n * (ri + rj + gap) * 0.5;
        let xj = -xi;
        let rel = -n * speed + t * (2.0 * offset * speed);
        let law = drawn_law(eta_n, eta_t, mu, explicit);
        let mut sim = SimulationBuilder::new()
            .law(law)
            .gravity(Vec3::zeros())
            .dt(1e-6)
            .threads(1)
            .add_particle(ParticleInit::at_rest(xi, ri).with_velocity(rel * 0.5).with_angular_velocity(wi))
            .add_particle(ParticleInit::at_rest(xj, rj).with_velocity(-rel * 0.5).with_angular_velocity(wj))
            .build()
            .unwrap();
        let (e0, e1) = energy_over_2000_steps(&mut sim);
        prop_assert!(e1 <= e0 * (1.0 + 1e-9), "KE grew from {} to {}", e0, e1);
        // The contact happened (a dashpot or friction took energy, unless the law has
        // neither) and is over.
        if eta_n > 0.0 {
            prop_assert!(e1 < e0, "no contact: KE {} before and after", e0);
        }
        let x = sim.particles().positions();
        prop_assert!((x[0] - x[1]).norm() > ri + rj, "still in contact after 2 ms");
    }

    #[test]
    fn a_sphere_hitting_the_shell_obliquely_with_spin_never_gains_energy(
        angle in -1.2..1.2f64,
        speed in 0.05..1.0f64,
        w in v3(300.0),
        eta_n in 0.0..0.95f64,
        eta_t in 0.0..0.95f64,
        mu in 0.0..1.5f64,
        explicit in any::<bool>(),
    ) {
        // A still capped drum, no gravity: a sphere 20 µm from the shell flies at it, up to
        // 69° off the radius (the tangential part along the axis and around), spinning. Its
        // kinetic energy after the contact is never above its value before.
        let r = 1.5e-3;
        let law = drawn_law(eta_n, eta_t, mu, explicit);
        let v = vec3(angle.cos(), 0.6 * angle.sin(), 0.8 * angle.sin()) * speed;
        let mut sim = SimulationBuilder::new()
            .geometry(Drum::capped(0.05, 0.152, 0.0))
            .law(law)
            .gravity(Vec3::zeros())
            .dt(1e-6)
            .threads(1)
            .add_particle(ParticleInit::at_rest(vec3(0.05 - r - 2e-5, 0.0, 0.076), r).with_velocity(v).with_angular_velocity(w))
            .build()
            .unwrap();
        let (e0, e1) = energy_over_2000_steps(&mut sim);
        prop_assert!(e1 <= e0 * (1.0 + 1e-9), "KE grew from {} to {}", e0, e1);
        let x = sim.particles().positions()[0];
        prop_assert!((x.x * x.x + x.y * x.y).sqrt() < 0.05 - r, "still touching the shell after 2 ms");
        if eta_n > 0.0 {
            prop_assert!(e1 < e0, "no contact: KE {} before and after", e0);
        }
    }

    #[test]
    fn wall_contact_bounds((a, _b, h) in pair_state(), overlap in 1e-7..1e-4f64, wv in v3(0.2)) {
        let l = law();
        let n = vec3(0.0, 1.0, 0.0);
        let wall = WallContact::new(WallId(0), n, overlap, vec3(wv.x, 0.0, wv.z), true);
        let mut hist = h;
        let (f, t) = evaluate_wall(&l, &a, &wall, &mut hist, 1e-5);
        prop_assert!(f.dot(&n) >= 0.0);
        let ft = f - n * f.dot(&n);
        prop_assert!(ft.norm() <= l.mu * l.kn * overlap * (1.0 + 1e-12));
        // Torque is the tangential force acting at the contact point, -a n x F.
        let arm = a.radius - 0.5 * overlap;
        prop_assert!((t + n.cross(&f) * arm).norm() <= 1e-12 * (t.norm() + 1e-20));
        prop_assert!(hist.dot(&n).abs() <= 1e-12 * hist.norm() + 1e-30);
    }
}

/// A cloud of 512 spheres in free space, pressed together and moving at random, on two
/// threads (so that pairs cross the force blocks): no gravity and no walls, so the total
/// momentum stays what it was, to rounding, through thousands of contacts.
#[test]
fn an_engine_run_conserves_linear_momentum() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut b = SimulationBuilder::new().gravity(Vec3::zeros()).threads(2);
    for i in 0..8 {
        for j in 0..8 {
            for k in 0..8 {
                let x = vec3(i as f64, j as f64, k as f64) * 2.9e-3;
                let v = vec3(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2));
                let w = vec3(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0), 0.0);
                b = b.add_particle(
                    ParticleInit::at_rest(x, rng.random_range(1.4e-3..1.6e-3))
                        .with_velocity(v)
                        .with_angular_velocity(w),
                );
            }
        }
    }
    let mut sim = b.build().unwrap();
    let p0 = sim.particles().momentum();
    let scale: f64 = sim.particles().masses().iter().zip(sim.particles().velocities()).map(|(m, v)| m * v.norm()).sum();
    sim.run_steps(50).unwrap();
    let touching = sim.pair_history().iter().filter(|h| h.norm() > 0.0).count();
    assert!(touching > 500, "only {touching} contacts with springs");
    sim.run_steps(2950).unwrap();
    let drift = (sim.particles().momentum() - p0).norm();
    println!("momentum change {drift:.3e} against sum m|v| {scale:.3e}");
    assert!(drift <= 1e-12 * scale, "momentum changed by {drift:e} (scale {scale:e})");
}

/// An off-centre, frictional impact of unequal spinning spheres in free space: the angular
/// momentum about an arbitrary point, Σ m (x − p) × v + I ω, is what it was, while the
/// friction moves a large share of it between spin and orbit (a wrong lever arm in the
/// contact torque would break the balance by δ/(2r) of that share, about 1e-3).
#[test]
fn an_engine_run_conserves_angular_momentum_through_a_frictional_impact() {
    let (ri, rj) = (1.5e-3, 1.1e-3);
    let mut sim = SimulationBuilder::new()
        .gravity(Vec3::zeros())
        .dt(1e-7)
        .threads(1)
        .add_particle(
            ParticleInit::at_rest(vec3(-1.4e-3, 0.0, 0.0), ri)
                .with_velocity(vec3(0.3, 0.05, -0.02))
                .with_angular_velocity(vec3(40.0, -120.0, 300.0)),
        )
        .add_particle(
            ParticleInit::at_rest(vec3(1.3e-3, 1.2e-3, 0.3e-3), rj)
                .with_velocity(vec3(-0.2, 0.0, 0.01))
                .with_angular_velocity(vec3(-90.0, 60.0, -200.0)),
        )
        .build()
        .unwrap();
    let point = vec3(0.01, -0.02, 0.03);
    let angular = |sim: &Simulation<LinearSpringDashpot, FreeSpace>| {
        let p = sim.particles();
        let (mut orbit, mut spin) = (Vec3::zeros(), Vec3::zeros());
        for i in 0..p.len() {
            orbit += p.masses()[i] * (p.positions()[i] - point).cross(&p.velocities()[i]);
            spin += p.inertia(i) * p.angular_velocities()[i];
        }
        (orbit, spin)
    };
    let (o0, s0) = angular(&sim);
    // 2 ms at 1e-7 s: the spheres meet, slide while in contact and separate.
    let mut touched = false;
    for _ in 0..200 {
        sim.run_steps(100).unwrap();
        touched |= sim.pair_history().iter().any(|h| h.norm() > 0.0);
    }
    let x = sim.particles().positions();
    assert!(touched && (x[0] - x[1]).norm() > ri + rj, "the impact happened and ended");
    let (o1, s1) = angular(&sim);
    let moved = (s1 - s0).norm();
    let error = ((o1 + s1) - (o0 + s0)).norm();
    println!("spin changed by {moved:.3e}, total by {error:.3e} kg m²/s");
    assert!(moved > 0.01 * s0.norm(), "friction barely acted: {moved:e} of {:e}", s0.norm());
    assert!(error < 1e-6 * moved, "angular momentum changed by {error:e} (spin moved {moved:e})");
}

/// Objectivity over many steps: a pressed pair with a loaded tangential spring turned
/// rigidly (v = Ω × (x − c), ω = Ω, Ω perpendicular to the normal) by a quarter turn, one
/// contact evaluation per step: nothing slides, so the force must keep its size exactly
/// (the spring is rescaled to its length after each turn into the new tangent plane) and
/// turn with the pair up to the update's first-order error (projecting a spring that has a
/// part along Ω into the turned plane tilts it by O((Ω dt)²) per step), which falls in
/// proportion to dt. A twist about the normal is not covered: like LAMMPS' and LIGGGHTS'
/// history update, the law does not turn the spring with the spin about n.
#[test]
fn a_rigidly_turning_pressed_pair_carries_its_force_with_it() {
    let law = LinearSpringDashpot::table1();
    let (ri, rj, m) = (1.5e-3, 1.3e-3, 3.0e-5);
    let overlap = 2e-5;
    let n0 = vec3(1.0, 0.0, 0.0);
    let omega = vec3(0.0, 60.0, 80.0); // 100 rad/s, perpendicular to n0
    let xi0 = n0 * (0.5 * (ri + rj - overlap));
    let xj0 = -xi0;
    let axis = Unit::new_normalize(omega);
    // Returns the largest departure from the rigidly turned first force, relative to it.
    let turn = |dt: f64| {
        // A spring below the Coulomb limit, with parts along Ω and along Ω × n.
        let mut spring = vec3(0.0, 1.0e-5, -0.6e-5);
        let steps = (std::f64::consts::FRAC_PI_2 / (omega.norm() * dt)).round() as usize;
        let mut first = None;
        let mut worst: f64 = 0.0;
        for k in 0..=steps {
            let rot = Rotation3::from_axis_angle(&axis, omega.norm() * dt * k as f64);
            let (xi, xj) = (rot * xi0, rot * xj0);
            let a = Body::new(xi, omega.cross(&xi), omega, ri, m);
            let b = Body::new(xj, omega.cross(&xj), omega, rj, m);
            let f = evaluate_pair(&law, &a, &b, &mut spring, dt).force_i;
            let f0 = *first.get_or_insert(f);
            assert!(
                (f.norm() / f0.norm() - 1.0).abs() < 1e-12,
                "dt {dt}, step {k}: |F| {} against {}",
                f.norm(),
                f0.norm()
            );
            worst = worst.max((f - rot * f0).norm() / f0.norm());
        }
        let f0: Vec3 = first.unwrap();
        let tangential = (f0 - n0 * f0.dot(&n0)).norm();
        assert!(tangential > 0.2 * f0.norm(), "the spring loads the contact: {tangential} N of {} N", f0.norm());
        worst
    };
    let (coarse, fine) = (turn(1e-5), turn(2.5e-6));
    println!("quarter turn: largest departure {coarse:.2e} at dt = 1e-5 s, {fine:.2e} at 2.5e-6 s");
    assert!(coarse < 1e-4, "departure {coarse:e} (2.3e-5 measured)");
    assert!((3.0..5.0).contains(&(coarse / fine)), "first order in dt: {coarse:e} and {fine:e}");
}
