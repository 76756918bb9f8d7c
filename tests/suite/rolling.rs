//! Rolling resistance: a solid sphere rolling on a flat wall decelerates at (5/7) μ_r g and
//! stops without creeping back or oscillating; the torques conserve angular momentum, obey
//! Newton's third law and never feed energy into the rolling (constant torque).

use crate::common_floor::Floor;

use drumdem::contact::{
    CollisionScale, ConstantRollingTorque, CoulombCap, ElasticPlasticRolling, HertzMindlin, Material, PairForces,
    PairTable, evaluate_pair,
};
use drumdem::geometry::Aabb;
use drumdem::prelude::*;
use proptest::prelude::*;

/// The floor y = 0 of this file's tests.
fn floor() -> Floor {
    Floor { bounds: Some(Aabb { min: vec3(-1.0, 0.0, -1.0), max: vec3(1.0, 1.0, 1.0) }) }
}

const R: f64 = 1.5e-3;
const G: f64 = 9.81;
const V0: f64 = 0.1;

/// Rolls a sphere along +x at V0 (without slip) on the floor under `law` and records
/// (t, x, v_x) every step for `seconds`.
fn roll<L: ContactLaw>(law: L, seconds: f64) -> Vec<(f64, f64, f64)> {
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    // Start at the static overlap, so that the normal force is m g from the first step.
    let overlap = m * G
        / law.normal_stiffness(
            &Kinematics::new(vec3(0.0, 1.0, 0.0), 1e-7, Vec3::zeros(), m)
                .with_radii(R, f64::INFINITY)
                .with_masses(m, f64::INFINITY),
        );
    let sphere = ParticleInit::at_rest(vec3(0.0, R - overlap, 0.0), R)
        .with_velocity(vec3(V0, 0.0, 0.0))
        .with_angular_velocity(vec3(0.0, 0.0, -V0 / R));
    on_the_floor(law, sphere, seconds, |p| (p.positions()[0].x, p.velocities()[0].x))
}

/// Runs one sphere `sphere` on the floor under `law` and gravity for `seconds`, recording
/// (t, `read`) every step.
fn on_the_floor<L: ContactLaw>(
    law: L,
    sphere: ParticleInit,
    seconds: f64,
    read: impl Fn(&Particles) -> (f64, f64),
) -> Vec<(f64, f64, f64)> {
    let mut sim = SimulationBuilder::new()
        .geometry(floor())
        .law(law)
        .gravity(vec3(0.0, -G, 0.0))
        .add_particle(sphere)
        .threads(1)
        .build()
        .unwrap();
    let mut out = Vec::new();
    while sim.time() < seconds {
        sim.step().unwrap();
        let (a, b) = read(sim.particles());
        out.push((sim.time(), a, b));
    }
    out
}

/// Least-squares slope of v against t over the samples with t in [a, b].
fn slope(samples: &[(f64, f64, f64)], a: f64, b: f64) -> f64 {
    let s: Vec<_> = samples.iter().filter(|s| s.0 >= a && s.0 <= b).collect();
    let n = s.len() as f64;
    let (mt, mv) = (s.iter().map(|s| s.0).sum::<f64>() / n, s.iter().map(|s| s.2).sum::<f64>() / n);
    let num: f64 = s.iter().map(|s| (s.0 - mt) * (s.2 - mv)).sum();
    let den: f64 = s.iter().map(|s| (s.0 - mt).powi(2)).sum();
    num / den
}

/// The sphere decelerates at (5/7) μ_r g, stops where the closed form says, and then stays:
/// its position never falls back from its furthest point by more than `back` (m), and from
/// `settle` (s) after the stop its speed is below 1e-5 m/s.
fn check_rolling_stop(samples: &[(f64, f64, f64)], mu_r: f64, back: f64, settle: f64, what: &str) {
    let a = 5.0 / 7.0 * mu_r * G;
    let t_stop = V0 / a;
    let got = -slope(samples, 0.1 * t_stop, 0.8 * t_stop);
    assert!((got / a - 1.0).abs() < 0.02, "{what}: deceleration {got} m/s², (5/7) μ_r g = {a}");
    let x_max = samples.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
    let x_expect = V0 * V0 / (2.0 * a);
    assert!((x_max / x_expect - 1.0).abs() < 0.03, "{what}: stopped at {x_max} m, closed form {x_expect} m");
    // No creeping back: the furthest point so far is never lost by more than `back`.
    let mut furthest = f64::NEG_INFINITY;
    for s in samples {
        furthest = furthest.max(s.1);
        assert!(furthest - s.1 <= back, "{what}: {} m back from the furthest point at t = {}", furthest - s.1, s.0);
    }
    // No oscillation once settled (and the run reaches past the settling time).
    if settle.is_finite() {
        let after = samples.iter().filter(|s| s.0 > t_stop + settle).count();
        assert!(after >= 1000, "{what}: only {after} samples after the settling time");
    }
    for s in samples.iter().filter(|s| s.0 > t_stop + settle) {
        assert!(s.2.abs() < 1e-5, "{what}: v = {} m/s at t = {}, {settle} s after the stop", s.2, s.0);
    }
}

#[test]
fn constant_torque_decelerates_at_five_sevenths_mu_r_g_and_stops() {
    for mu_r in [0.05, 0.2] {
        let a = 5.0 / 7.0 * mu_r * G;
        let samples = roll(ConstantRollingTorque::new(LinearSpringDashpot::table1(), mu_r), 1.6 * V0 / a);
        // At the stop the tangential spring, which held the rolling friction m a · 2/7,
        // relaxes: a damped contact vibration of amplitude (2/7) m a / k_t ≈ 3e-8 m that dies
        // out within milliseconds. Nothing rolls back.
        check_rolling_stop(&samples, mu_r, 1e-4 * R, 0.01, &format!("cdt, linear law, mu_r = {mu_r}"));
    }
    let glass = Material::new("glass", 1e7, 0.3, 0.8, 0.5);
    let hm = HertzMindlin::mixed(&glass, &glass).unwrap();
    let samples = roll(ConstantRollingTorque::new(hm, 0.1), 1.6 * V0 / (5.0 / 7.0 * 0.1 * G));
    check_rolling_stop(&samples, 0.1, 1e-4 * R, 0.01, "cdt, Hertz–Mindlin");
}

#[test]
fn elastic_plastic_rolling_decelerates_at_five_sevenths_mu_r_g_and_stops() {
    for mu_r in [0.05, 0.2] {
        let a = 5.0 / 7.0 * mu_r * G;
        // With rolling damping (epsd), the rolling spring, loaded to μ_r R m g at the stop,
        // unloads (the sphere turns back elastically, by less than the 2θ that would take the
        // spring from +θ to −θ, where it would yield and roll back) and the rocking dies out.
        let law = ElasticPlasticRolling::new(LinearSpringDashpot::table1(), mu_r).with_damping_ratio(0.5);
        // Long enough to see the rocking die out: 0.1 s after the stop, and 0.05 s more.
        let samples = roll(law, (1.6 * V0 / a).max(V0 / a + 0.15));
        let recoil = R * elastic_angle(mu_r);
        check_rolling_stop(&samples, mu_r, 2.0 * recoil, 0.1, &format!("epsd, linear law, mu_r = {mu_r}"));
    }
}

#[test]
fn undamped_elastic_plastic_rolling_stops_into_a_bounded_elastic_rocking() {
    // Without rolling damping (epsd without its dashpot): at the stop the rolling spring, loaded to
    // μ_r R F_n, rocks the sphere about its resting point with amplitude R θ, θ = μ_r R m g /
    // k_r, k_r = 2.25 k_n μ_r² R² (about 3e-6 m here): bounded, and it never rolls back
    // further.
    let mu_r = 0.05;
    let a = 5.0 / 7.0 * mu_r * G;
    let samples = roll(ElasticPlasticRolling::new(LinearSpringDashpot::table1(), mu_r), 1.6 * V0 / a);
    // Swinging from +θ to −θ about the unloaded position: at most 2 R θ back.
    check_rolling_stop(&samples, mu_r, 2.1 * R * elastic_angle(mu_r), f64::INFINITY, "epsd undamped, linear law");
}

/// The rolling spring's elastic angle at full mobilisation on the floor, θ = μ_r R m g / k_r
/// with k_r = 2.25 k_n μ_r² R² (Table 1's k_n), rad.
fn elastic_angle(mu_r: f64) -> f64 {
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    mu_r * R * m * G / (2.25 * 1000.0 * mu_r * mu_r * R * R)
}

/// Launches a sphere sliding along +x at V0 without spin on the floor under `law` and
/// records (t, v_x, ω_z) every step for `seconds`.
fn slide<L: ContactLaw>(law: L, seconds: f64) -> Vec<(f64, f64, f64)> {
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    // The static overlap, where the law's normal force at rest is m g (bisection: Hertz's
    // stiffness depends on the overlap). A bouncing start would let the Coulomb limit run
    // ahead of the spring and lower the mean friction.
    let force = |overlap: f64| {
        law.normal_force(
            &Kinematics::new(vec3(0.0, 1.0, 0.0), overlap, Vec3::zeros(), m)
                .with_radii(R, f64::INFINITY)
                .with_masses(m, f64::INFINITY),
        )
    };
    let (mut lo, mut hi) = (0.0, 0.1 * R);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if force(mid) < m * G { lo = mid } else { hi = mid }
    }
    let overlap = 0.5 * (lo + hi);
    let sphere = ParticleInit::at_rest(vec3(0.0, R - overlap, 0.0), R).with_velocity(vec3(V0, 0.0, 0.0));
    on_the_floor(law, sphere, seconds, |p| (p.velocities()[0].x, p.angular_velocities()[0].z))
}

/// Sliding friction μ m g decelerates the sphere at μ g and spins it up at 5 μ g / (2 R)
/// until it rolls, at t = 2 V0 / (7 μ g), with v = 5/7 V0 (Coulomb sliding, then sticking;
/// the closed form of a sphere launched without spin on a rough plane), and it then rolls
/// on without slip.
fn check_slide_to_roll(samples: &[(f64, f64, f64)], mu: f64, what: &str) {
    let t_roll = 2.0 * V0 / (7.0 * mu * G);
    // `slope` fits the third column against the first.
    let v: Vec<(f64, f64, f64)> = samples.iter().map(|s| (s.0, 0.0, s.1)).collect();
    let decel = -slope(&v, 0.1 * t_roll, 0.8 * t_roll);
    assert!((decel / (mu * G) - 1.0).abs() < 0.02, "{what}: deceleration {decel} m/s², μ g = {}", mu * G);
    let w: Vec<(f64, f64, f64)> = samples.iter().map(|s| (s.0, 0.0, -s.2)).collect();
    let spin_up = slope(&w, 0.1 * t_roll, 0.8 * t_roll);
    assert!((spin_up / (2.5 * mu * G / R) - 1.0).abs() < 0.02, "{what}: spin-up {spin_up} rad/s²");
    // Still sliding just before t_roll, rolling after it.
    let at = |t: f64| samples.iter().find(|s| s.0 >= t).copied().unwrap();
    let before = at(0.9 * t_roll);
    assert!(before.1 + before.2 * R > 0.05 * V0, "{what}: no slip left at 0.9 t_roll: {before:?}");
    for s in samples.iter().filter(|s| s.0 > 3.0 * t_roll) {
        assert!((s.1 / (5.0 / 7.0 * V0) - 1.0).abs() < 0.005, "{what}: v = {} at t = {}", s.1, s.0);
        assert!((s.1 + s.2 * R).abs() < 2e-3 * V0, "{what}: slip {} m/s at t = {}", s.1 + s.2 * R, s.0);
    }
}

#[test]
fn a_sphere_launched_without_spin_slides_then_rolls_at_five_sevenths() {
    for cap in [CoulombCap::Elastic, CoulombCap::TotalNormal] {
        let law = LinearSpringDashpot { cap, ..LinearSpringDashpot::table1() };
        let t_roll = 2.0 * V0 / (7.0 * law.mu * G);
        check_slide_to_roll(&slide(law, 6.0 * t_roll), law.mu, &format!("linear law, {cap:?}"));
    }
    let glass = Material::new("glass", 1e7, 0.3, 0.8, 0.5);
    let hm = HertzMindlin::mixed(&glass, &glass).unwrap();
    let t_roll = 2.0 * V0 / (7.0 * 0.5 * G);
    check_slide_to_roll(&slide(hm, 6.0 * t_roll), 0.5, "Hertz–Mindlin");
}

#[test]
fn without_rolling_resistance_the_sphere_keeps_rolling() {
    let samples = roll(LinearSpringDashpot::table1(), 0.2);
    let v_end = samples.last().unwrap().2;
    assert!((v_end - V0).abs() < 1e-3 * V0, "v = {v_end}");
}

/// The contact evaluated from i and from j (the bodies swapped, the history reversed).
fn both_sides<L: ContactLaw>(law: &L, a: &Body, b: &Body, h: L::History, dt: f64) -> (PairForces, PairForces) {
    use drumdem::checkpoint::HistoryData;
    let (mut hi, mut hj) = (h, h.reversed());
    (evaluate_pair(law, a, b, &mut hi, dt), evaluate_pair(law, b, a, &mut hj, dt))
}

fn body(x: Vec3, v: Vec3, w: Vec3) -> Body {
    body_r(x, v, w, R)
}

/// A glass sphere of radius `r`.
fn body_r(x: Vec3, v: Vec3, w: Vec3, r: f64) -> Body {
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    Body::new(x, v, w, r, m)
}

fn v3(scale: f64) -> impl Strategy<Value = Vec3> {
    (-scale..scale, -scale..scale, -scale..scale).prop_map(|(a, b, c)| vec3(a, b, c))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Newton's third law and angular momentum, for spheres of unequal sizes: the forces are
    /// opposite and the total torque about the origin, r_i × F_i + τ_i + r_j × F_j + τ_j,
    /// vanishes, rolling torques included; and the constant torque never does positive work
    /// on the relative rolling.
    #[test]
    fn rolling_torques_conserve_momentum_and_dissipate(
        dir in v3(1.0), overlap in 1e-7..1e-4f64, vi in v3(0.5), vj in v3(0.5), wi in v3(300.0), wj in v3(300.0),
        mu_r in 0.0..0.5f64, epsd in any::<bool>(), epsd2 in any::<bool>(),
        ri in 1.0e-3..2.0e-3f64, rj in 1.0e-3..2.0e-3f64,
    ) {
        prop_assume!(dir.norm() > 1e-3);
        let n = dir.normalize();
        let xi = n * (ri - 0.5 * overlap);
        let xj = -n * (rj - 0.5 * overlap);
        let (a, b) = (body_r(xi, vi, wi, ri), body_r(xj, vj, wj, rj));
        let dt = 1e-5;
        let (p, q) = if epsd {
            let law = if epsd2 {
                ElasticPlasticRolling::epsd2(LinearSpringDashpot::table1(), mu_r)
            } else {
                ElasticPlasticRolling::new(LinearSpringDashpot::table1(), mu_r)
            };
            both_sides(&law, &a, &b, (vec3(1e-6, -2e-6, 0.5e-6), vec3(1e-7, 0.0, -1e-7)), dt)
        } else {
            let law = ConstantRollingTorque::new(LinearSpringDashpot::table1(), mu_r);
            let (p, q) = both_sides(&law, &a, &b, vec3(1e-6, -2e-6, 0.5e-6), dt);
            // Power of the rolling torque alone: the total torque minus that of the force.
            let plain = evaluate_pair(&LinearSpringDashpot::table1(), &a, &b, &mut vec3(1e-6, -2e-6, 0.5e-6), dt);
            let (tr_i, tr_j) = (p.torque_i - plain.torque_i, p.torque_j - plain.torque_j);
            // To rounding: tr_i and tr_j are differences of torques of the size of the plain
            // law's, so their rounding error scales with those (with F_n = 0 the rolling
            // torque is zero and tr_i, tr_j are that rounding alone).
            let noise = tr_i.norm() + plain.torque_i.norm() + plain.torque_j.norm();
            prop_assert!(tr_i.dot(&wi) + tr_j.dot(&wj) <= 1e-12 * (noise * (wi.norm() + wj.norm()) + 1e-30));
            // |τ_r| ≤ μ_r R* F_n, to the rounding of F_n recomputed from the force.
            let bound = mu_r * ri * rj / (ri + rj) * (p.force_i.dot(&n).max(0.0) + 1e-12 * p.force_i.norm());
            prop_assert!(tr_i.norm() <= bound * (1.0 + 1e-12) + 1e-12 * noise + 1e-30);
            (p, q)
        };
        // Newton's third law from j's side (evaluate_pair's force_j is −force_i by
        // construction): the opposite force and the torques exchanged, rolling ones included.
        let torques = p.torque_i.norm() + p.torque_j.norm() + 1e-30;
        prop_assert!((p.force_i + q.force_i).norm() <= 1e-12 * p.force_i.norm() + 1e-30);
        prop_assert!((q.torque_i - p.torque_j).norm() <= 1e-12 * torques, "{} against {}", q.torque_i, p.torque_j);
        prop_assert!((q.torque_j - p.torque_i).norm() <= 1e-12 * torques, "{} against {}", q.torque_j, p.torque_i);
        let l = xi.cross(&p.force_i) + p.torque_i + xj.cross(&p.force_j) + p.torque_j;
        let scale = p.force_i.norm() * ri.max(rj) + p.torque_i.norm() + p.torque_j.norm() + 1e-30;
        prop_assert!(l.norm() <= 1e-12 * scale, "angular momentum not conserved: {}", l);
    }
}

/// The rolling dashpot of `epsd` (Ai et al. 2011, LIGGGHTS' rolling_model_epsd.h):
/// C_r = 2 η_r √(I_r k_r) with I_r from each sphere's moment of inertia about the contact
/// point, 7/5 m r² (it took 2/5 m r², the centre's, a dashpot √(2/7) as strong).
#[test]
fn the_rolling_dashpot_uses_the_inertia_about_the_contact_point() {
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let (eta_r, mu_r, w) = (0.5, 0.1, 10.0);
    let base = LinearSpringDashpot::table1();
    let law = ElasticPlasticRolling::new(base, mu_r).with_damping_ratio(eta_r);
    let overlap = 1e-5;
    // Equal spheres spinning oppositely about an axis in the tangent plane: no slip at the
    // contact (no tangential force), relative rolling velocity 2w.
    let axis = vec3(0.0, 0.0, 1.0);
    let a = body(vec3(R - 0.5 * overlap, 0.0, 0.0), Vec3::zeros(), axis * w);
    let b = body(vec3(-R + 0.5 * overlap, 0.0, 0.0), Vec3::zeros(), -axis * w);
    let dt = 1e-12; // the spring's part, k_r 2w dt, is 1e-9 of the dashpot's
    let f = evaluate_pair(&law, &a, &b, &mut Default::default(), dt);
    let r_eff = 0.5 * R;
    let kr = 2.25 * base.kn * mu_r * mu_r * r_eff * r_eff;
    let i_r = 1.0 / (2.0 / (1.4 * m * R * R));
    let expect = -2.0 * eta_r * (i_r * kr).sqrt() * 2.0 * w;
    println!("rolling torque on i {:e} N m, expected {expect:e}", f.torque_i.z);
    assert!((f.torque_i.z / expect - 1.0).abs() < 1e-6, "torque {:?}, expected {expect:e} about z", f.torque_i);
    assert!(f.force_i.y.abs() < 1e-12 && f.force_i.z.abs() < 1e-12, "no tangential force: {:?}", f.force_i);
}

/// LIGGGHTS' `epsd2`: the rolling spring is k_r = k_t R*² (the law's tangential stiffness;
/// 8 G* √(R* δ) under Hertz–Mindlin) and there is no dashpot. Two equal spheres spinning
/// oppositely: the first step loads the spring by k_r · 2w · dt.
#[test]
fn the_epsd2_spring_is_the_tangential_stiffness_times_r_squared() {
    let (mu_r, w, overlap, dt) = (0.1, 10.0, 1e-5, 1e-5);
    let axis = vec3(0.0, 0.0, 1.0);
    let a = body(vec3(R - 0.5 * overlap, 0.0, 0.0), Vec3::zeros(), axis * w);
    let b = body(vec3(-R + 0.5 * overlap, 0.0, 0.0), Vec3::zeros(), -axis * w);
    let r_eff = 0.5 * R;
    let glass = Material::new("glass", 5e6, 0.45, 0.9, 0.5);
    let hertz = HertzMindlin::mixed(&glass, &glass).unwrap();
    // G* of like materials from their inputs: E / (4 (2 − ν)(1 + ν)).
    let g_star = 5e6 / (4.0 * (2.0 - 0.45) * (1.0 + 0.45));
    for (what, torque, kt) in [
        (
            "linear",
            evaluate_pair(
                &ElasticPlasticRolling::epsd2(LinearSpringDashpot::table1(), mu_r),
                &a,
                &b,
                &mut Default::default(),
                dt,
            )
            .torque_i,
            LinearSpringDashpot::table1().kt,
        ),
        (
            "Hertz",
            evaluate_pair(&ElasticPlasticRolling::epsd2(hertz, mu_r), &a, &b, &mut Default::default(), dt).torque_i,
            8.0 * g_star * (r_eff * overlap).sqrt(),
        ),
    ] {
        let expect = -kt * r_eff * r_eff * 2.0 * w * dt;
        println!("{what}: epsd2 torque {:e} N m, k_t R*² 2w dt = {expect:e}", torque.z);
        assert!((torque.z / expect - 1.0).abs() < 1e-9, "{what}: {torque:?} against {expect:e} about z");
    }
    // The epsd spring of the same contact (linear law): 2.25 k_n μ_r² / k_t = 1/22 of it.
    let epsd = evaluate_pair(
        &ElasticPlasticRolling::new(LinearSpringDashpot::table1(), mu_r),
        &a,
        &b,
        &mut Default::default(),
        dt,
    )
    .torque_i;
    let expect = -2.25 * 1000.0 * mu_r * mu_r * r_eff * r_eff * 2.0 * w * dt;
    assert!((epsd.z / expect - 1.0).abs() < 1e-9, "epsd: {epsd:?} against {expect:e}");
}

#[test]
fn epsd2_rolling_decelerates_at_five_sevenths_mu_r_g_and_stops_rocking_within_its_angle() {
    // Against the floor R* = R: k_r = k_t R², 89 times the epsd spring at μ_r = 0.05, so the
    // rocking after the stop (undamped, as in LIGGGHTS) is 89 times smaller: R θ, θ =
    // μ_r R m g / k_r.
    let mu_r = 0.05;
    let a = 5.0 / 7.0 * mu_r * G;
    let samples = roll(ElasticPlasticRolling::epsd2(LinearSpringDashpot::table1(), mu_r), 1.6 * V0 / a);
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let kt = LinearSpringDashpot::table1().kt;
    let theta = mu_r * R * m * G / (kt * R * R);
    // The stiffer rolling spring makes the tangential one's unloading count too: while
    // decelerating, friction m a stretches it by m a / k_t (2.5e-8 m, against R θ = 3.5e-8 m).
    let stretch = m * a / kt;
    check_rolling_stop(&samples, mu_r, 2.1 * (R * theta + stretch), f64::INFINITY, "epsd2, linear law");
}

#[test]
fn epsd2_needs_a_law_with_a_tangential_spring() {
    use drumdem::contact::RollingStiffness;
    // A frictionless law (no tangential spring) cannot carry epsd2; epsd3's coefficient
    // must be positive.
    let err = SimulationBuilder::new()
        .geometry(floor())
        .law(ElasticPlasticRolling::epsd2(FrictionlessOnly, 0.1))
        .add_particle(ParticleInit::at_rest(vec3(0.0, R, 0.0), R))
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(err.to_string().contains("tangential stiffness"), "{err}");
    let bad =
        ElasticPlasticRolling::new(LinearSpringDashpot::table1(), 0.1).with_stiffness(RollingStiffness::Normal(-1.0));
    assert!(bad.validate().is_err());
    let epsd3 =
        ElasticPlasticRolling::new(LinearSpringDashpot::table1(), 0.1).with_stiffness(RollingStiffness::Normal(1.0));
    assert!(epsd3.validate().is_ok());
}

/// A normal spring only: no tangential stiffness.
#[derive(Debug, Clone, Copy)]
struct FrictionlessOnly;

impl ContactLaw for FrictionlessOnly {
    type History = ();
    fn force(&self, k: &Kinematics, _: &mut (), _: f64) -> Vec3 {
        k.normal * (1000.0 * k.overlap)
    }
    fn normal_force(&self, k: &Kinematics) -> f64 {
        1000.0 * k.overlap
    }
    fn collision_time(&self, c: &CollisionScale) -> f64 {
        std::f64::consts::PI * (c.effective_mass / 1000.0).sqrt()
    }
    fn validate(&self) -> drumdem::Result<()> {
        Ok(())
    }
}

#[test]
fn the_epsd_description_is_the_one_older_checkpoints_hold() {
    // A checkpoint's scene fingerprint holds the law's Debug text: `epsd` must print as it
    // did before the stiffness could be chosen, so that its checkpoints still restore.
    let base = LinearSpringDashpot::table1_explicit();
    let law = ElasticPlasticRolling::new(base, 0.1).with_damping_ratio(0.3);
    assert_eq!(
        format!("{law:?}"),
        format!("ElasticPlasticRolling {{ law: {base:?}, mu_r: {:?}, damping_ratio: {:?} }}", 0.1, 0.3)
    );
    let e2 = format!("{:?}", ElasticPlasticRolling::epsd2(base, 0.1));
    assert!(e2.ends_with("damping_ratio: 0.0, stiffness: Tangential }"), "{e2}");
}

/// A stiff rolling spring (LIGGGHTS' `epsd3` with a large `coeffRollingStiffness`) is faster
/// than any collision: the time-step check refuses a step that cannot resolve its half period
/// π √(I / k_r), I = 2/5 m r² (a sphere on a wall; damping lengthens the law's times by
/// 1/√(1 − η_n²), and so this one), and the step it allows keeps a slowly spinning sphere on
/// the floor from gaining energy, while the refused one (forced with `allow_large_dt`) feeds
/// the spin.
#[test]
fn a_stiff_rolling_spring_sets_the_time_step() {
    use drumdem::contact::RollingStiffness;
    let (c, mu_r) = (1e4, 0.2);
    let table1 = LinearSpringDashpot::table1();
    let law = ElasticPlasticRolling::new(table1, mu_r).with_stiffness(RollingStiffness::Normal(c));
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let (kn, eta_n) = (1000.0, 0.22);
    let k_r = c * kn * mu_r * mu_r * R * R;
    let half_period = std::f64::consts::PI * (0.4 * m * R * R / k_r).sqrt() / (1.0f64 - eta_n * eta_n).sqrt();
    let overlap = m * G / kn;
    // A slow spin about z: the rolling spring stays far below its plastic limit μ_r R m g.
    let w0 = 1e-4;
    let sphere = ParticleInit::at_rest(vec3(0.0, R - overlap, 0.0), R).with_angular_velocity(vec3(0.0, 0.0, w0));
    let builder = |dt: f64| {
        SimulationBuilder::new()
            .geometry(floor())
            .law(law)
            .gravity(vec3(0.0, -G, 0.0))
            .add_particle(sphere)
            .dt(dt)
            .threads(1)
    };
    let limit = match builder(1e-5).build().map(|_| ()).unwrap_err() {
        Error::TimeStepTooLarge { t_col, limit, .. } => {
            assert!((t_col / half_period - 1.0).abs() < 1e-12, "t_col {t_col} against {half_period}");
            limit
        }
        e => panic!("expected TimeStepTooLarge, got {e}"),
    };
    // With the default c = 2.25, Table 1's limit stays that of its collisions up to
    // mu_r = 0.60: the wall's spring, t_wall / √(2.5 × 2.25 μ_r²), is longer than the twins'
    // collision, t_wall / √2.
    let t_col = |law: ElasticPlasticRolling<LinearSpringDashpot>| {
        let b = SimulationBuilder::new().geometry(floor()).law(law).add_particle(sphere).dt(1.0);
        match b.build().map(|_| ()).unwrap_err() {
            Error::TimeStepTooLarge { t_col, .. } => t_col,
            e => panic!("expected TimeStepTooLarge, got {e}"),
        }
    };
    let plain = t_col(ElasticPlasticRolling::new(table1, 0.0));
    assert_eq!(t_col(ElasticPlasticRolling::new(table1, 0.59)), plain);
    assert!(t_col(ElasticPlasticRolling::new(table1, 0.61)) < 0.99 * plain);
    assert_eq!(t_col(ElasticPlasticRolling::epsd2(table1, 1.0)), plain);
    // Two twins turn at √(k_r Σ 1/I), Σ 1/I = 2 / I: seen when the walls carry no spring.
    let twins = SimulationBuilder::new()
        .geometry(floor())
        .law(law)
        .wall_law(ElasticPlasticRolling::new(table1, 0.0))
        .add_particle(sphere)
        .dt(1.0);
    let k_r_twins = c * kn * mu_r * mu_r * (0.5 * R).powi(2);
    let half_twins =
        std::f64::consts::PI * (0.5 * 0.4 * m * R * R / k_r_twins).sqrt() / (1.0f64 - eta_n * eta_n).sqrt();
    match twins.build().map(|_| ()).unwrap_err() {
        Error::TimeStepTooLarge { t_col, .. } => {
            assert!((t_col / half_twins - 1.0).abs() < 1e-12, "{t_col} against {half_twins}")
        }
        e => panic!("expected TimeStepTooLarge, got {e}"),
    }
    // epsd2 on a law with k_t = 2 k_n: the wall's spring k_t R² is the fastest contact.
    let mut stiff_t = table1;
    stiff_t.kt = 2.0 * kn;
    let half_epsd2 = std::f64::consts::PI * (0.4 * m / stiff_t.kt).sqrt() / (1.0f64 - eta_n * eta_n).sqrt();
    let t = t_col(ElasticPlasticRolling::epsd2(stiff_t, 0.1));
    assert!((t / half_epsd2 - 1.0).abs() < 1e-12, "{t} against {half_epsd2}");
    // Peak kinetic energy over 2 ms against the initial one.
    let peak = |dt: f64, allow: bool| {
        let b = builder(dt);
        let mut sim = if allow { b.allow_large_dt() } else { b }.build().unwrap();
        let e0 = sim.particles().kinetic_energy();
        let mut peak = 0.0f64;
        while sim.time() < 2e-3 {
            sim.step().unwrap();
            peak = peak.max(sim.particles().kinetic_energy());
        }
        peak / e0
    };
    let allowed = peak(limit, false);
    let refused = peak(1e-5, true);
    assert!(allowed <= 1.0 + 1e-9, "the allowed step gains energy: peak/initial = {allowed}");
    assert!(refused > 100.0, "the refused step should feed the spin: peak/initial = {refused}");
}

#[test]
fn rolling_friction_per_species_pair_from_a_pair_table() {
    // The user guide's recipe: a table of rolling-wrapped laws, one mu_r per pair.
    let base = LinearSpringDashpot::table1();
    let table =
        PairTable::new(2, ConstantRollingTorque::new(base, 0.05)).pair(0, 1, ConstantRollingTorque::new(base, 0.2));
    let (r, m) = (1.5e-3, 3.5e-5);
    // Two spheres overlapping by 1 % of a radius, the first spinning fast about x (a rolling
    // velocity well past the near-rest limiter): the torque is mu_r R* F_n of the pair.
    let torque = |si: u16, sj: u16| {
        let a = Body::new(vec3(0.0, 0.0, 0.0), Vec3::zeros(), vec3(50.0, 0.0, 0.0), r, m).with_species(si);
        let b = Body::new(vec3(0.0, 1.98 * r, 0.0), Vec3::zeros(), Vec3::zeros(), r, m).with_species(sj);
        let f = evaluate_pair(&table, &a, &b, &mut Vec3::zeros(), 1e-5);
        // The rolling torque: the table's torque less the plain law's (the tangential force's).
        let plain = evaluate_pair(&base, &a, &b, &mut Vec3::zeros(), 1e-5);
        ((f.torque_i - plain.torque_i).norm(), f.force_i.y.abs())
    };
    let (t00, f00) = torque(0, 0);
    let (t01, f01) = torque(0, 1);
    let (t10, _) = torque(1, 0);
    let r_star = r / 2.0;
    assert!((t00 - 0.05 * r_star * f00).abs() < 1e-3 * t00, "{t00} against {}", 0.05 * r_star * f00);
    assert!((t01 - 0.2 * r_star * f01).abs() < 1e-3 * t01, "{t01} against {}", 0.2 * r_star * f01);
    assert_eq!(t01.to_bits(), t10.to_bits(), "the table is symmetric");
}
